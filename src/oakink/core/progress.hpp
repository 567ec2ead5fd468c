#pragma once
// A progress bar for long work, on stderr: count, rate, time left.
// Prints nothing when stderr is not a terminal except a line every ~5% (CI logs stay short).
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace oakink {

class Progress {
 public:
  Progress(std::string label, std::size_t total, bool enabled = true);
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
  std::string status_;
  std::size_t last_reported_pct_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

}  // namespace oakink
