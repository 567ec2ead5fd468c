// Progress in a log (stderr not a terminal): a line every log interval at most, over all bars.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "oakink/core/progress.hpp"
#include "testing/testing.hpp"

namespace oakink {
namespace {

// Runs `body` with stderr sent to a file; returns what was written.
template <class F>
std::string capture_stderr(F body) {
  const std::string path = oakink::testing::temp_dir() + "/stderr.txt";
  std::fflush(stderr);
  const int saved = dup(fileno(stderr));
  FILE* f = std::fopen(path.c_str(), "w");
  dup2(fileno(f), fileno(stderr));
  body();
  std::fflush(stderr);
  dup2(saved, fileno(stderr));
  close(saved);
  std::fclose(f);
  return oakink::testing::read_text(path);
}

TEST(Progress, ALogGetsALineEveryIntervalNotOnePerItemOrBar) {
  const double interval = 0.2;
  Progress::set_log_interval_s(interval);
  double quick_s = 0, slow_s = 0;  // how long each part took here (a busy machine may stretch it)
  const std::string out = capture_stderr([&] {
    // Fifty quick bars of ten items, together well under the interval: only the first bar
    // writes (its first line, then its final line, since it wrote one).
    auto t = std::chrono::steady_clock::now();
    for (int b = 0; b < 50; ++b) {
      Progress p("quick", 10);
      for (int i = 0; i < 10; ++i) p.advance();
    }
    quick_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    // One bar of 12 items 0.1 s apart: a line per interval, and its final line.
    t = std::chrono::steady_clock::now();
    Progress slow("slow", 12);
    for (int i = 0; i < 12; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      slow.advance(1, "item " + std::to_string(i));
    }
    slow.finish();
    slow_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  });
  Progress::set_log_interval_s(5);
  // At most one line per interval that passed (plus the bars' final lines), never one per item.
  std::size_t quick = 0, slow = 0;
  for (std::size_t at = out.find("quick ["); at != std::string::npos; at = out.find("quick [", at + 1)) ++quick;
  for (std::size_t at = out.find("slow ["); at != std::string::npos; at = out.find("slow [", at + 1)) ++slow;
  EXPECT_LE(quick, 2 + 2 * std::size_t(quick_s / interval)) << "a line per quick bar:\n" << out;
  EXPECT_LE(slow, 2 + std::size_t(slow_s / interval)) << out;
  EXPECT_GE(slow, 3u) << "a bar of 1.2 s in a log said nothing:\n" << out;
  EXPECT_NE(out.find("slow [############################] 12/12"), std::string::npos) << out;
  EXPECT_EQ(out.find('\r'), std::string::npos) << "terminal redraws in a log";
}

TEST(Progress, ABarThatRanAnIntervalEndsWithItsFinalLine) {
  Progress::set_log_interval_s(0.05);
  const std::string out = capture_stderr([] {
    Progress p("one", 2);
    p.advance();  // the process's first line
    std::this_thread::sleep_for(std::chrono::milliseconds(80));
    p.advance();
  });
  Progress::set_log_interval_s(5);
  EXPECT_NE(out.find("one [############################] 2/2"), std::string::npos) << out;
}

}  // namespace
}  // namespace oakink
