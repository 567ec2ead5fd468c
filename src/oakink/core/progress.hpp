#pragma once
// A progress bar for long work, on stderr: count, rate, time left.
// Prints nothing when stderr is not a terminal except a line every ~5% (CI logs stay short).
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace oakink {

// A progress bar on stderr. On a terminal it redraws in place (at most every 0.1 s). In a log
// (stderr not a terminal) it writes whole lines, at most one every log_interval_s() seconds
// for all bars of the process together, and a bar's final line only when the bar wrote a line
// before or ran that long itself: a log of a long build has a line every few seconds, not one
// per item or per bar.
class Progress {
 public:
  Progress(std::string label, std::size_t total, bool enabled = true);
  // The seconds between lines in a log (default 5); for tests.
  static void set_log_interval_s(double seconds);
  static double log_interval_s();
  ~Progress();
  // Thread-safe: adds n finished items and redraws when due.
  void advance(std::size_t n = 1, const std::string& status = {});
  void finish();
  std::size_t done() const { return done_; }

 private:
  void draw(bool final_line);
  std::string label_;
  std::size_t total_;
  std::size_t done_ = 0;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  bool wrote_line_ = false;  // in a log: this bar has written a line
  std::string status_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

}  // namespace oakink
