// Progress in a log (stderr not a terminal): a line every log interval at most, over all bars.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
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

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

TEST(Progress, ALogGetsALineEveryIntervalNotOnePerItemOrBar) {
  Progress::set_log_interval_s(0.2);
  const std::string out = capture_stderr([] {
    // Fifty quick bars of ten items, together under the interval: only the first bar writes
    // (its first line, then its final line, since it wrote one).
    for (int b = 0; b < 50; ++b) {
      Progress p("quick", 10);
      for (int i = 0; i < 10; ++i) p.advance();
    }
    // One bar of 1.2 s: about one line per 0.2 s, and its final line.
    Progress slow("slow", 12);
    for (int i = 0; i < 12; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      slow.advance(1, "item " + std::to_string(i));
    }
  });
  Progress::set_log_interval_s(5);
  EXPECT_LE(lines(out), 10) << out;  // 1.2 s / 0.2 s = 6 lines, the final one, the first quick bar's 2
  EXPECT_GE(lines(out), 4) << out;  // but it does report
  EXPECT_NE(out.find("slow [############################] 12/12"), std::string::npos) << out;
  std::size_t quick = 0;
  for (std::size_t at = out.find("quick ["); at != std::string::npos; at = out.find("quick [", at + 1)) ++quick;
  EXPECT_LE(quick, 2u) << "a line per quick bar:\n" << out;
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
