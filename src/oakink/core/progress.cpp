#include "oakink/core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace oakink {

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
  } else if (total_ > 0) {
    std::size_t pct = done_ * 100 / total_;
    if (pct >= last_reported_pct_ + 5 && done_ < total_) {
      last_reported_pct_ = pct;
      draw(false);
    }
  }
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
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
