#pragma once
// Helpers shared by test_pickle.cpp and test_model_io.cpp: fixture paths, the expected
// values the generator (fixtures/make_fixtures.py) wrote, and a python3 with numpy to
// generate the MANO-sized fixtures at test time.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <memory>
#include <optional>
#include <string>
#include <unistd.h>
#include <vector>

#include "testing/testing.hpp"

namespace oakink::hand::test {

inline std::string fixture_dir() { return oakink::testing::source_dir() + "/tests/hand/fixtures"; }
inline std::string fixture(const std::string& name) { return fixture_dir() + "/" + name; }

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  return nlohmann::json::parse(in);
}

// expected.json of the checked-in fixtures.
inline const nlohmann::json& small_expected() {
  static const nlohmann::json j = read_json(fixture("expected.json"));
  return j;
}

// An expected array: shape and values in C order (from "values" or a raw "bin" file).
struct Expected {
  std::vector<int64_t> shape;
  std::vector<double> f;   // when dtype is f8
  std::vector<int64_t> i;  // when dtype is i8
  bool is_float = true;
};

inline Expected expected_array(const nlohmann::json& e, const std::string& dir = "") {
  Expected x;
  x.shape = e.at("shape").get<std::vector<int64_t>>();
  x.is_float = e.at("dtype").get<std::string>() == "f8";
  if (e.contains("values")) {
    if (x.is_float) x.f = e["values"].get<std::vector<double>>();
    else x.i = e["values"].get<std::vector<int64_t>>();
  } else {
    std::ifstream in(dir + "/" + e.at("bin").get<std::string>(), std::ios::binary);
    in.seekg(0, std::ios::end);
    size_t n = size_t(in.tellg()) / 8;
    in.seekg(0);
    if (x.is_float) {
      x.f.resize(n);
      in.read(reinterpret_cast<char*>(x.f.data()), std::streamsize(n * 8));
    } else {
      x.i.resize(n);
      in.read(reinterpret_cast<char*>(x.i.data()), std::streamsize(n * 8));
    }
  }
  return x;
}

// Bit-exact comparison of doubles (distinguishes -0.0 and +0.0).
inline bool same_bits(const double* a, const double* b, size_t n) {
  return n == 0 || std::memcmp(a, b, n * sizeof(double)) == 0;
}

// A python3 that imports numpy (env OAKINK_PYTHON, python3, /usr/bin/python3), or nullopt.
inline std::optional<std::string> python_with_numpy() {
  static const std::optional<std::string> found = []() -> std::optional<std::string> {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("OAKINK_PYTHON")) candidates.push_back(env);
    candidates.push_back("python3");
    candidates.push_back("/usr/bin/python3");
    for (const auto& c : candidates)
      if (std::system(("'" + c + "' -c 'import numpy' >/dev/null 2>&1").c_str()) == 0) return c;
    return std::nullopt;
  }();
  return found;
}

// Runs the generator; returns its exit status (output to `log`).
inline int run_generator(const std::string& python, const std::string& args, const std::string& log) {
  std::string cmd = "'" + python + "' '" + fixture("make_fixtures.py") + "' " + args + " >'" + log + "' 2>&1";
  return std::system(cmd.c_str());
}

// Runs `make_fixtures.py MODE --out DIR` once per test process into a temporary folder that
// is removed at exit (testing::process_temp_dir); nullopt when python3/numpy is missing.
inline std::optional<std::string> generate_fixtures(const std::string& mode) {
  auto py = python_with_numpy();
  if (!py) return std::nullopt;
  namespace fs = std::filesystem;
  const fs::path d = oakink::testing::process_temp_dir(mode + "_fixtures");
  if (run_generator(*py, mode + " --out '" + d.string() + "'", (d / "log.txt").string()) != 0) {
    ADD_FAILURE() << "make_fixtures.py " << mode << " failed; see " << (d / "log.txt").string();
    return std::nullopt;
  }
  return d.string();
}

// The full-size MANO-structured fixtures (MANO_RIGHT.pkl, MANO_LEFT.pkl, ...).
inline std::optional<std::string> mano_fixture_dir() {
  static const std::optional<std::string> dir = generate_fixtures("mano");
  return dir;
}

// The 8-vertex MANO-structured models (mini_mano_right.pkl, ...) and their expected.json.
inline std::optional<std::string> mini_fixture_dir() {
  static const std::optional<std::string> dir = generate_fixtures("mini");
  return dir;
}
// Path of a mini model; only call after OAKINK_REQUIRE_MINI_FIXTURES.
inline std::string mini_fixture(const std::string& name) { return *mini_fixture_dir() + "/" + name; }
inline const nlohmann::json& mini_expected() {
  static const nlohmann::json j = read_json(*mini_fixture_dir() + "/expected.json");
  return j;
}

}  // namespace oakink::hand::test

#define OAKINK_REQUIRE_MANO_FIXTURES(var)                                                              \
  auto var##_opt = ::oakink::hand::test::mano_fixture_dir();                                          \
  if (!var##_opt) GTEST_SKIP() << "python3 with numpy not found: the MANO-sized fixtures are made at " \
                                  "test time by tests/hand/fixtures/make_fixtures.py";                \
  const std::string var = *var##_opt

#define OAKINK_REQUIRE_MINI_FIXTURES()                                                                  \
  if (!::oakink::hand::test::mini_fixture_dir())                                                        \
  GTEST_SKIP() << "python3 with numpy not found: the mini MANO-structured fixtures are made at test " \
                  "time by tests/hand/fixtures/make_fixtures.py"
