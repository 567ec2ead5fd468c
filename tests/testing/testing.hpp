#pragma once
// Helpers for tests: where fixtures and the shared real data live.
#include <optional>
#include <string>

namespace oakink::testing {

// Project root (the source tree).
std::string source_dir();
// A fresh empty temporary directory unique to the calling test.
std::string temp_dir();
// ../shared/data next to the project root (or $OAKINK_SHARED_DATA); nullopt when absent.
std::optional<std::string> shared_data_dir();
// Path of a YCB scan in shared data, e.g. "011_banana.obj"; nullopt when absent.
std::optional<std::string> ycb_scan(const std::string& file);

}  // namespace oakink::testing

// Skips the current test with a message when the YCB scan is absent; else sets `var`.
#define OAKINK_REQUIRE_YCB(var, file)                                                   \
  auto var##_opt = ::oakink::testing::ycb_scan(file);                                  \
  if (!var##_opt) GTEST_SKIP() << "shared data absent: ../shared/data/ycb/" << file;   \
  const std::string var = *var##_opt
