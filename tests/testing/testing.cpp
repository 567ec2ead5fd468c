#include "testing/testing.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;

namespace oakink::testing {

std::string source_dir() { return OAKINK_SOURCE_DIR; }

std::string temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "oakink";
  for (char& c : name)
    if (c == '/') c = '_';
  fs::path dir = fs::temp_directory_path() / ("oakink_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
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
