// Slurm submission (issue 19) against a stand-in sbatch that records its arguments: the job
// chain (an array and a merge per stage, each after the one before), the scripts' directives,
// refusals (a second submission, a bad time, a failing sbatch) and the dry run. The real
// cluster runs in tests/cluster/slurm_cluster.sh.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "oakink/cluster/slurm.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/pipeline/build_repo.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using namespace oakink;
using namespace oakink::cluster;

namespace {

std::string fake_sbatch(const std::string& dir, int fail_after = -1) {
  const std::string path = dir + "/sbatch";
  std::ofstream f(path);
  f << "#!/bin/bash\n"
    << "n=$(cat " << dir << "/count 2>/dev/null || echo 100)\n"
    << "if [ " << fail_after << " -ge 0 ] && [ $n -ge $((100 + " << fail_after << ")) ]; then echo 'sbatch: error: "
    << "invalid partition specified: nope' >&2; exit 1; fi\n"
    << "n=$((n + 1)); echo $n > " << dir << "/count\n"
    << "echo \"$@\" >> " << dir << "/calls\n"
    << "echo \"$n;oakinktest\"\n";
  f.close();
  ::chmod(path.c_str(), 0755);
  return path;
}

std::string oak_only(const std::string& dir) {
  pipeline::BuildOptions o;
  o.repo_dir = dir;
  o.size = pipeline::BuildSize::Quick;
  o.categories = {"mug"};
  o.objects_per_category = 2;
  o.last_stage = "oak";
  o.progress = false;
  pipeline::run_build(o);
  return dir;
}

}  // namespace

TEST(Slurm, SubmitsAnArrayAndAMergePerStageEachAfterTheOneBefore) {
  const std::string t = oakink::testing::temp_dir();
  const std::string repo = oak_only(t + "/repo");
  SlurmOptions o;
  o.repo_dir = repo;
  o.shards = 2;
  o.cpus_per_task = 3;
  o.time = "01:30:00";
  o.partition = "batch";
  o.oakink = "/opt/oakink/bin/oakink";
  o.sbatch = fake_sbatch(t);
  const SubmitReport r = slurm_submit(o);
  ASSERT_EQ(r.jobs.size(), 8u);  // ink, tink-train, tink, metrics: array + merge each
  const std::vector<std::string> stages{"ink", "ink", "tink-train", "tink-train", "tink", "tink", "metrics", "metrics"};
  for (std::size_t i = 0; i < r.jobs.size(); ++i) {
    EXPECT_EQ(r.jobs[i].stage, stages[i]);
    EXPECT_EQ(r.jobs[i].kind, i % 2 ? "merge" : "array");
    EXPECT_EQ(r.jobs[i].job_id, std::to_string(101 + i));
    EXPECT_EQ(r.jobs[i].depends_on, i ? std::to_string(100 + i) : "");
  }
  const std::string calls = oakink::testing::read_text(t + "/calls");
  EXPECT_NE(calls.find("--parsable --dependency=afterok:101 "), std::string::npos) << calls;
  // The array script: every directive before the first command, the shard from the task id.
  const std::string array = oakink::testing::read_text(r.jobs[0].script);
  for (const char* want : {"#SBATCH --array=0-1", "#SBATCH --cpus-per-task=3", "#SBATCH --time=01:30:00",
                           "#SBATCH --partition=batch", "'/opt/oakink/bin/oakink' shard run",
                           "--shard \"$SLURM_ARRAY_TASK_ID\""})
    EXPECT_NE(array.find(want), std::string::npos) << want << " in\n" << array;
  EXPECT_LT(array.rfind("#SBATCH"), array.find("set -euo pipefail"));
  // The merge of a stage plans the next one.
  const std::string merge = oakink::testing::read_text(r.jobs[1].script);
  EXPECT_NE(merge.find("shard merge --repo"), std::string::npos);
  EXPECT_NE(merge.find("shard plan --repo"), std::string::npos);
  EXPECT_NE(merge.find("--stage tink-train --shards 2"), std::string::npos) << merge;
  EXPECT_TRUE(fs::exists(repo + "/cluster/ink/plan.json"));
  EXPECT_TRUE(fs::exists(repo + "/cluster/jobs.json"));

  // Submitting again while it is unfinished is refused; --resume submits what is missing.
  EXPECT_THROW(slurm_submit(o), ConsistencyError);
  o.resume = true;
  const SubmitReport again = slurm_submit(o);
  ASSERT_EQ(again.jobs.size(), 8u);
  EXPECT_EQ(again.jobs[0].array, "0-1");
  EXPECT_EQ(again.jobs[0].job_id, "109");
}

TEST(Slurm, RefusalsAndTheDryRun) {
  const std::string t = oakink::testing::temp_dir();
  const std::string repo = oak_only(t + "/repo");
  SlurmOptions o;
  o.repo_dir = repo;
  o.sbatch = fake_sbatch(t, 1);  // the second call fails
  o.time = "1h";
  EXPECT_THROW(slurm_submit(o), InvalidInputError);
  o.time = "";
  o.stages = {"ink", "gen"};
  EXPECT_THROW(slurm_submit(o), InvalidInputError);
  o.stages = {"metrics"};
  o.dry_run = true;
  const SubmitReport dry = slurm_submit(o);
  EXPECT_EQ(dry.jobs.size(), 2u);
  EXPECT_NE(dry.scripts.find("#SBATCH --array=0-3"), std::string::npos) << dry.scripts;
  EXPECT_FALSE(fs::exists(repo + "/cluster"));
  o.dry_run = false;
  try {
    slurm_submit(o);
    ADD_FAILURE() << "a failing sbatch was not reported";
  } catch (const IOError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("invalid partition"), std::string::npos) << m;
    EXPECT_NE(m.find("submitted before it: 101"), std::string::npos) << m;
  }
}
