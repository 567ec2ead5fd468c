#include "testing/testing.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;

namespace oakink::testing {

std::string source_dir() { return OAKINK_SOURCE_DIR; }

namespace {

// Every folder the helpers made lies under temp_root(); a listener removes a test's folder when
// the test ends without failing and the process folders when the program ends with every test
// passed. A failure keeps its folders, and says where they are. (The suite's runs used to leave
// ~370 MB per generation test behind: a full run filled a small disk.)
fs::path temp_root() { return fs::temp_directory_path() / ("oakink_test_" + std::to_string(::getpid())); }

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

class TempCleanup : public ::testing::EmptyTestEventListener {
 public:
  std::vector<fs::path> test_dirs, process_dirs;

  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (info.result()->Failed()) {
      for (const auto& d : test_dirs) std::printf("[   KEPT   ] %s (the test failed)\n", d.c_str());
    } else {
      for (const auto& d : test_dirs) remove_quietly(d);
    }
    test_dirs.clear();
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    if (!unit.Failed()) {
      for (const auto& d : process_dirs) remove_quietly(d);
    } else {
      for (const auto& d : process_dirs) std::printf("[   KEPT   ] %s (a test failed)\n", d.c_str());
    }
    std::error_code ec;
    if (fs::is_empty(temp_root(), ec)) fs::remove(temp_root(), ec);
  }
};

TempCleanup& cleanup() {
  // Owned by gtest's listener list once appended (gtest deletes it at exit).
  static TempCleanup* const listener = [] {
    auto* l = new TempCleanup;
    ::testing::UnitTest::GetInstance()->listeners().Append(l);
    return l;
  }();
  return *listener;
}

// Registered before main runs, so a folder made in a static initialiser is cleaned up too.
[[maybe_unused]] const bool cleanup_registered = (cleanup(), true);

// `dir`, emptied, recorded in `owners` (once) for the listener to remove.
std::string fresh_dir(const fs::path& dir, std::vector<fs::path>& owners) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (std::find(owners.begin(), owners.end(), dir) == owners.end()) owners.push_back(dir);
  return dir.string();
}

}  // namespace

std::string temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (!info) return process_temp_dir("outside-a-test");  // a static initialiser, a suite set-up
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  return fresh_dir(temp_root() / name, cleanup().test_dirs);
}

std::string process_temp_dir(const std::string& name) {
  return fresh_dir(temp_root() / ("process." + name), cleanup().process_dirs);
}

std::optional<std::string> shared_data_dir() {
  if (const char* env = std::getenv("OAKINK_SHARED_DATA"); env && fs::is_directory(env)) return std::string(env);
  fs::path p = fs::path(OAKINK_SOURCE_DIR) / ".." / "shared" / "data";
  if (fs::is_directory(p)) return fs::canonical(p).string();
  return std::nullopt;
}

std::optional<std::string> ycb_scan(const std::string& file) {
  auto dir = shared_data_dir();
  if (!dir) return std::nullopt;
  fs::path p = fs::path(*dir) / "ycb" / file;
  if (!fs::exists(p)) return std::nullopt;
  return p.string();
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string oakink_exe() { return OAKINK_EXE; }

CliRun run_oakink(const std::string& args, const std::string& cwd, const std::string& env) {
  static int counter = 0;
  const fs::path capture = fs::temp_directory_path() /
                           ("oakink_run_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::create_directories(capture);
  const std::string out = (capture / "out.txt").string(), err = (capture / "err.txt").string();
  std::string cmd;
  if (!cwd.empty()) cmd += "cd '" + cwd + "' && ";
  cmd += env + (env.empty() ? "" : " ") + "'" + oakink_exe() + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  fs::remove_all(capture);
  return r;
}

}  // namespace oakink::testing

namespace oakink::testing {

std::optional<std::string> find_python(const std::string& check) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("OAKINK_PYTHON")) candidates.push_back(env);
  candidates.push_back("/usr/bin/python3");
  candidates.push_back("python3");
  for (const auto& c : candidates) {
    const std::string cmd = "'" + c + "' -c '" + check + "' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return c;
  }
  return std::nullopt;
}

}  // namespace oakink::testing
