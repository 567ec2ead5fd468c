#pragma once
// Helpers shared by the annotate tests: fixture paths, writing a text file, the message of
// an expected exception.
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "testing/testing.hpp"

namespace annotate_testing {

inline std::string fixture(const std::string& name) {
  return oakink::testing::source_dir() + "/tests/annotate/fixtures/" + name;
}

inline void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// what() of the exception of type E that f throws; a note when it throws nothing or another type.
template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("[another exception type] ") + e.what();
  }
  return "[no exception]";
}

}  // namespace annotate_testing
