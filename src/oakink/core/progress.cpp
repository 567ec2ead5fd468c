#include "oakink/core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace oakink {

namespace {

using Clock = std::chrono::steady_clock;

// Shared by every bar of the process: when a log line was last written, and the interval.
std::mutex log_mutex;
Clock::time_point last_log_line{};
double log_interval = 5.0;

// Whether a log line may be written now; `force`: it will be (a final line). Either way a
// line written is marked, so the next one waits a whole interval.
bool take_log_slot(Clock::time_point now, bool force = false) {
  std::lock_guard<std::mutex> lock(log_mutex);
  if (!force && last_log_line != Clock::time_point{} &&
      std::chrono::duration<double>(now - last_log_line).count() < log_interval)
    return false;
  last_log_line = now;
  return true;
}

}  // namespace

void Progress::set_log_interval_s(double seconds) {
  std::lock_guard<std::mutex> lock(log_mutex);
  log_interval = seconds;
  last_log_line = Clock::time_point{};
}

double Progress::log_interval_s() {
  std::lock_guard<std::mutex> lock(log_mutex);
  return log_interval;
}

Progress::Progress(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled),
      tty_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::advance(std::size_t n, const std::string& status) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  if (!status.empty()) status_ = status;
  auto now = std::chrono::steady_clock::now();
  if (tty_) {
    if (now - last_draw_ > std::chrono::milliseconds(100) || done_ == total_) {
      last_draw_ = now;
      draw(false);
    }
  } else if (enabled_ && done_ < total_ && take_log_slot(now)) {
    wrote_line_ = true;
    draw(false);
  }
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (!tty_ && !wrote_line_) {
    // A bar that wrote nothing yet: its final line only when it ran a log interval itself.
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - start_).count() < log_interval_s()) return;
    take_log_slot(now, true);
  }
  draw(true);
}

void Progress::draw(bool final_line) {
  if (!enabled_) return;
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double left = (done_ > 0 && total_ > done_) ? elapsed / double(done_) * double(total_ - done_) : 0.0;
  constexpr int kWidth = 28;
  int filled = total_ ? int(double(done_) / double(total_) * kWidth) : kWidth;
  std::string bar(std::size_t(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "%s%s [%s] %zu/%zu  %.1fs elapsed  %.1fs left  %s%s", tty_ ? "\r" : "",
               label_.c_str(), bar.c_str(), done_, total_, elapsed, left, status_.c_str(),
               (final_line || !tty_) ? "\n" : "\x1b[K");
  std::fflush(stderr);
}

}  // namespace oakink
