// `oakink serve` as a user meets it: refusals in one sentence, and a start that says where it
// listens, that it is read-only and bound to loopback, and a clean stop on SIGTERM.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

using oakink::testing::CliRun;
using oakink::testing::run_oakink;

TEST(CliServe, RefusalsAreOneSentence) {
  const std::string t = oakink::testing::temp_dir();
  auto one_sentence = [](const CliRun& r, const std::string& says) {
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  std::filesystem::create_directories(t + "/not-a-repo");
  std::ofstream(t + "/not-a-repo/notes.txt") << "mine";
  one_sentence(run_oakink("serve --repo " + t + "/not-a-repo --port 0"), "not an oakink repository");
  one_sentence(run_oakink("serve --repo " + t + "/absent --port 0"), t + "/absent");
  oakink::repo::Repository::open(t + "/r", oakink::repo::OpenMode::Create);
  one_sentence(run_oakink("serve --repo " + t + "/r --port 0 --web " + t + "/no-web"), "the web app folder");
  EXPECT_EQ(run_oakink("serve --repo " + t + "/r --port 70000").code, 2);
  EXPECT_FALSE(std::filesystem::exists(t + "/absent"));  // nothing was created
}

TEST(CliServe, StartsReadOnlyOnLoopbackAndStopsOnSigterm) {
  const std::string t = oakink::testing::temp_dir();
  oakink::repo::Repository::open(t + "/r", oakink::repo::OpenMode::Create);
  const std::string cmd = "(" + oakink::testing::oakink_exe() + " serve --repo " + t + "/r --port 0 > " + t +
                          "/out.txt 2> " + t + "/err.txt & pid=$!; sleep 2; kill -TERM $pid; wait $pid; echo $? > " + t +
                          "/code.txt)";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string out = oakink::testing::read_text(t + "/out.txt");
  EXPECT_EQ(oakink::testing::read_text(t + "/code.txt"), "0\n") << oakink::testing::read_text(t + "/err.txt");
  EXPECT_NE(out.find("oakink serve: http://127.0.0.1:"), std::string::npos) << out;
  EXPECT_NE(out.find("read-only (--review NAME to vote and rate)"), std::string::npos) << out;
  EXPECT_NE(out.find("bound to 127.0.0.1 only"), std::string::npos) << out;
  EXPECT_NE(out.find("oakink serve: stopped after 0 requests"), std::string::npos) << out;
}
