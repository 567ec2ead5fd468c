// `oakink shard` and `oakink slurm` as a user meets them: what is refused, in one sentence.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "testing/testing.hpp"

using oakink::testing::CliRun;
using oakink::testing::run_oakink;

TEST(CliCluster, RefusalsAreOneSentence) {
  const std::string t = oakink::testing::temp_dir();
  const CliRun oak = run_oakink("build-repo --quick --categories mug --repo " + t + "/r --until oak --no-progress");
  ASSERT_EQ(oak.code, 0) << oak.err;
  EXPECT_FALSE(std::filesystem::exists(t + "/r/report")) << "--until oak stops before the report";
  auto one_sentence = [](const CliRun& r, const std::string& says) {
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  one_sentence(run_oakink("shard merge --repo " + t + "/r " + t + "/nowhere"), "no plan was made on it");
  one_sentence(run_oakink("shard plan --repo " + t + "/r --stage gen"), "unknown shard stage 'gen'");
  one_sentence(run_oakink("shard run --plan " + t + "/missing.json --shard 0 --out " + t + "/s"), "missing.json");
  one_sentence(run_oakink("slurm status --repo " + t + "/r"), "nothing was submitted");
  one_sentence(run_oakink("build-repo --quick --repo " + t + "/q --until nothing"), "unknown build stage 'nothing'");
  // A plan, printed with its balance, and a dry run of the Slurm chain.
  const CliRun plan = run_oakink("shard plan --repo " + t + "/r --stage ink --shards 3 --out " + t + "/plan.json");
  ASSERT_EQ(plan.code, 0) << plan.err;
  EXPECT_NE(plan.out.find("stage ink, 4 units in 3 shards"), std::string::npos) << plan.out;
  one_sentence(run_oakink("shard merge --repo " + t + "/r " + t + "/nowhere"), "not a shard folder");
  const CliRun dry = run_oakink("slurm submit --repo " + t + "/r --stages ink --shards 2 --dry-run");
  ASSERT_EQ(dry.code, 0) << dry.err;
  EXPECT_NE(dry.out.find("#SBATCH --array=0-1"), std::string::npos) << dry.out;
  EXPECT_NE(dry.out.find("not submitted (dry run)"), std::string::npos) << dry.out;
}
