#include "testing/testing.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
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

}  // namespace oakink::testing
