#pragma once
// Helpers for tests: where fixtures and the shared real data live, and running the program.
#include <optional>
#include <string>

namespace oakink::testing {

// Project root (the source tree).
std::string source_dir();
// A fresh empty temporary directory unique to the calling test; removed when the test ends
// unless it failed (then kept, and its path printed).
std::string temp_dir();
// A fresh empty temporary directory `name` for the whole test process (fixtures made once and
// shared by its tests); removed when the program ends unless a test failed.
std::string process_temp_dir(const std::string& name);
// ../shared/data next to the project root (or $OAKINK_SHARED_DATA); nullopt when absent.
std::optional<std::string> shared_data_dir();
// Path of a YCB scan in shared data, e.g. "011_banana.obj"; nullopt when absent.
std::optional<std::string> ycb_scan(const std::string& file);
// The whole content of a file ("" when it cannot be read).
std::string read_text(const std::string& path);

// A python3 for which `python -c CHECK` succeeds ($OAKINK_PYTHON, /usr/bin/python3 (Debian's,
// with python3-numpy and python3-torch), then python3 on the PATH); nullopt when none does.
std::optional<std::string> find_python(const std::string& check);

// What one run of the `oakink` program gave.
struct CliRun {
  int code = -1;  // exit status; -1 when it did not exit normally
  std::string out, err;
};
// The `oakink` program built with these tests.
std::string oakink_exe();
// Runs `oakink ARGS` through the shell (ARGS is shell text) in `cwd` (default: the current
// directory) with `env` ("NAME=value ...") before it. stdout and stderr are captured in a
// folder of their own, so nothing is written into `cwd` but what the program writes.
CliRun run_oakink(const std::string& args, const std::string& cwd = "", const std::string& env = "");

}  // namespace oakink::testing

// Skips the current test with a message when the YCB scan is absent; else sets `var`.
#define OAKINK_REQUIRE_YCB(var, file)                                                   \
  auto var##_opt = ::oakink::testing::ycb_scan(file);                                  \
  if (!var##_opt) GTEST_SKIP() << "shared data absent: ../shared/data/ycb/" << file;   \
  const std::string var = *var##_opt
