// build-repo: options, the lock, foreign and corrupt folders left untouched, and an interrupted
// build finishing with the same result as an uninterrupted one.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "oakink/core/errors.hpp"
#include "oakink/pipeline/build_repo.hpp"
#include "oakink/repo/store.hpp"
#include "repo/repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using namespace oakink;
using namespace oakink::pipeline;

namespace {

// The smallest build that runs every stage: one category, a source and one target, one grasp
// for two intents, a coarse synthesis grid, a small network trained a few steps, a short
// coarse path.
BuildOptions tiny(const std::string& dir) {
  BuildOptions o;
  o.repo_dir = dir;
  o.size = BuildSize::Quick;
  o.categories = {"mug"};
  o.objects_per_category = 2;
  o.grasps_per_intent = 1;
  o.intents = {"hold", "hand-out"};  // a plain grasp and a handover pair
  o.synthesis_pitch_mm = 4;
  o.deepsdf_steps = 60;
  o.deepsdf_width = 64;
  o.deepsdf_depth = 4;
  o.deepsdf_code = 16;
  o.sdf_samples = 5000;
  o.path_count = 2;
  o.path_resolution = 24;
  o.progress = false;
  return o;
}

struct Snapshot {
  std::vector<std::string> ids;
  std::vector<ink::HandParams> hands;
  std::vector<std::string> sources;
};
Snapshot interactions_of(const std::string& dir) {
  const repo::Repository r = repo::Repository::open(dir);
  Snapshot s;
  auto xs = r.find_interactions();
  std::sort(xs.begin(), xs.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  for (const auto& x : xs) {
    s.ids.push_back(x.id);
    s.hands.push_back(x.hand);
    s.sources.push_back(x.provenance.source_interaction);
  }
  return s;
}

}  // namespace

TEST(BuildRepo, PresetsFillTheOptions) {
  BuildOptions o;
  o.repo_dir = "x";
  o.size = BuildSize::Quick;
  const BuildOptions q = resolve_build_options(o);
  EXPECT_EQ(q.categories.size(), 2u);
  EXPECT_GE(q.objects_per_category, 2);
  o.size = BuildSize::Default;
  const BuildOptions d = resolve_build_options(o);
  EXPECT_GT(d.categories.size(), q.categories.size());
  o.size = BuildSize::Full;
  EXPECT_GT(resolve_build_options(o).categories.size(), d.categories.size());
  o.objects_per_category = 7;
  EXPECT_EQ(resolve_build_options(o).objects_per_category, 7);  // given values are kept
  o.objects_per_category = 1;
  EXPECT_THROW(resolve_build_options(o), InvalidInputError);
  o.objects_per_category = 0;
  o.force_stages = {"bake"};
  EXPECT_THROW(resolve_build_options(o), InvalidInputError);
  o.force_stages = {};
  o.repo_dir = "";
  EXPECT_THROW(resolve_build_options(o), InvalidInputError);
  EXPECT_EQ(build_stages(), (std::vector<std::string>{"oak", "ink", "tink", "quality", "gen", "report"}));
}

TEST(BuildRepo, SecondBuildOnTheSameFolderIsRefused) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  { repo::Repository::open(dir, repo::OpenMode::Create); }
  {
    const BuildLock held(dir);
    try {
      BuildLock second(dir);
      FAIL() << "second lock taken";
    } catch (const ConsistencyError& e) {
      EXPECT_NE(
          std::string(e.what()).find("another build is running on " + dir + " (pid " + std::to_string(getpid()) + ")"),
          std::string::npos)
          << e.what();
    }
    // The program, a process of its own, is refused too and changes nothing.
    const auto before = repo_testing::snapshot(dir);
    const auto run = oakink::testing::run_oakink("build-repo --quick --no-progress --repo " + dir);
    EXPECT_EQ(run.code, 1) << run.err;
    EXPECT_NE(run.err.find("another build is running on"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("(pid " + std::to_string(getpid()) + ")"), std::string::npos) << run.err;
    EXPECT_EQ(repo_testing::differences(before, repo_testing::snapshot(dir)), "");
  }
  EXPECT_NO_THROW(BuildLock again(dir));  // released with its holder
}

TEST(BuildRepo, ForeignFolderIsLeftUntouched) {
  const std::string dir = oakink::testing::temp_dir() + "/photos";
  fs::create_directories(dir + "/sub");
  std::ofstream(dir + "/holiday.txt") << "not a repository\n";
  std::ofstream(dir + "/sub/a.bin") << "xyz";
  const auto before = repo_testing::snapshot(dir);
  EXPECT_THROW(run_build(tiny(dir)), ConsistencyError);
  EXPECT_EQ(repo_testing::differences(before, repo_testing::snapshot(dir)), "");
  const auto run = oakink::testing::run_oakink("build-repo --quick --no-progress --repo " + dir);
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find(dir), std::string::npos) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_EQ(repo_testing::differences(before, repo_testing::snapshot(dir)), "");
}

TEST(BuildRepo, CorruptDatabaseIsLeftUntouched) {
  const std::string dir = oakink::testing::temp_dir() + "/broken";
  fs::create_directories(dir);
  std::ofstream(dir + "/" + repo::kDatabaseFile, std::ios::binary) << std::string(3000, '\x5a') << "garbage";
  const auto before = repo_testing::snapshot(dir);
  EXPECT_THROW(run_build(tiny(dir)), Error);
  EXPECT_EQ(repo_testing::differences(before, repo_testing::snapshot(dir)), "");
  const auto run = oakink::testing::run_oakink("build-repo --quick --no-progress --repo " + dir);
  EXPECT_EQ(run.code, 1);
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_EQ(repo_testing::differences(before, repo_testing::snapshot(dir)), "");
}

TEST(BuildRepo, CommandLineRefusesBadOptions) {
  const std::string dir = oakink::testing::temp_dir() + "/r";
  auto run = oakink::testing::run_oakink("build-repo --quick --full --repo " + dir);
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("--quick and --full"), std::string::npos) << run.err;
  run = oakink::testing::run_oakink("build-repo --quick --categories teacup --repo " + dir);
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("teacup"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir));  // refused before anything was created
  run = oakink::testing::run_oakink("report --repo " + dir + "/absent");
  EXPECT_EQ(run.code, 1);
  EXPECT_FALSE(fs::exists(dir + "/absent"));
  // A bad hand model is found before the repository is created (it failed in the ink stage,
  // after the folder and the objects were written: issue 17).
  const std::string bad = fs::path(dir).parent_path().string() + "/bad.pkl";
  std::ofstream(bad) << "garbage";
  for (const std::string& model : {bad, dir + "/none.pkl"}) {
    run = oakink::testing::run_oakink("build-repo --quick --no-progress --model " + model + " --repo " + dir);
    EXPECT_EQ(run.code, 1);
    EXPECT_NE(run.err.find("the hand model"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("nothing was written"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(dir)) << model;
  }
}

// Every stage, twice interrupted (in the middle of Tink, then in the report) and resumed, gives
// the interactions of an uninterrupted build; a finished build run again does nothing.
TEST(BuildRepoEndToEnd, InterruptedBuildResumesToTheSameResult) {
  const std::string tmp = oakink::testing::temp_dir();
  const std::string ref = tmp + "/ref", cut = tmp + "/cut";
  BuildOptions ro = tiny(ref);
  ro.gen_epochs = 1;  // a generator (both mugs are in the train split: trained, not evaluated)
  const BuildReport a = run_build(ro);
  ASSERT_EQ(a.stages.size(), 6u);
  for (const auto& s : a.stages) EXPECT_FALSE(s.skipped) << s.name;
  EXPECT_TRUE(fs::exists(a.report_html));
  const Snapshot expected = interactions_of(ref);
  int transferred = 0;
  for (const auto& s : expected.sources) transferred += s.empty() ? 0 : 1;
  ASSERT_GE(transferred, 2) << "the tiny build should transfer a few grasps: " << a.stages[2].counts.dump();
  ASSERT_EQ(a.stages[4].name, "gen");
  EXPECT_EQ(a.stages[4].counts.value("trained", -1), 1) << a.stages[4].counts.dump();
  EXPECT_EQ(a.stages[4].counts.value("evaluated", -1), 0) << a.stages[4].counts.dump();
  EXPECT_NE(a.stages[4].counts.value("note", std::string()).find("train split"), std::string::npos);
  EXPECT_TRUE(fs::exists(ref + "/models/gen/all-graspgen/model.json"));
  EXPECT_FALSE(fs::exists(ref + "/models/gen/all-graspgen.ckpt"));  // removed once the model is written

  // Again: every stage recorded with the same options is skipped.
  const BuildReport again = run_build(ro);
  for (const auto& s : again.stages) EXPECT_TRUE(s.skipped) << s.name;

  BuildOptions o = tiny(cut);
  int pairs = 0;
  o.after_step = [&](const std::string& stage) {
    if (stage == "tink" && ++pairs == 1) throw IOError("interrupted in tink");
  };
  EXPECT_THROW(run_build(o), IOError);
  {
    const repo::Repository r = repo::Repository::open(cut);
    EXPECT_TRUE(r.info("build.stage.ink").has_value());
    EXPECT_FALSE(r.info("build.stage.tink").has_value());
  }
  o.after_step = [](const std::string& stage) {
    if (stage == "report") throw IOError("interrupted in report");
  };
  EXPECT_THROW(run_build(o), IOError);
  o.after_step = nullptr;
  const BuildReport b = run_build(o);
  EXPECT_TRUE(b.stages[0].skipped);
  EXPECT_TRUE(b.stages[2].skipped);   // tink finished in the second run
  EXPECT_TRUE(b.stages[4].skipped);   // gen (none at the quick size) too
  EXPECT_EQ(b.stages[4].counts.value("trained", -1), 0);
  EXPECT_FALSE(b.stages[5].skipped);  // the report did not
  const Snapshot got = interactions_of(cut);
  EXPECT_EQ(got.ids, expected.ids);
  EXPECT_EQ(got.sources, expected.sources);
  ASSERT_EQ(got.hands.size(), expected.hands.size());
  for (std::size_t i = 0; i < got.hands.size(); ++i) EXPECT_TRUE(got.hands[i] == expected.hands[i]) << got.ids[i];

  // Forcing a stage reruns it and the ones after it.
  o.force_stages = {"quality"};
  const BuildReport c = run_build(o);
  EXPECT_TRUE(c.stages[2].skipped);
  EXPECT_FALSE(c.stages[3].skipped);
  EXPECT_FALSE(c.stages[4].skipped);
  EXPECT_FALSE(c.stages[5].skipped);
}
