// Shards (issue 19): a stage planned, run in shards and merged equals the single-machine stage
// interaction by interaction; merging again changes nothing; a killed shard resumes; shards of
// another repository, of another state of it or of an edited plan are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "oakink/cluster/shard.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/pipeline/build_repo.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using namespace oakink;
using namespace oakink::cluster;

namespace {

// A small build that runs every sharded stage: one category, a source and two targets (two
// transfer pairs), one grasp for two intents (a handover pair among them).
pipeline::BuildOptions small(const std::string& dir) {
  pipeline::BuildOptions o;
  o.repo_dir = dir;
  o.size = pipeline::BuildSize::Quick;
  o.categories = {"mug"};
  o.objects_per_category = 3;
  o.grasps_per_intent = 1;
  o.intents = {"hold", "hand-out"};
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

std::vector<std::string> shard_dirs(const std::string& root, const std::string& stage, int n) {
  std::vector<std::string> d;
  for (int i = 0; i < n; ++i) d.push_back(root + "/" + stage + "-" + std::to_string(i));
  return d;
}

// Copies of the repository's first three source grasps without metrics, under new ids: work
// for the metrics stage (synthesis and Tink measure what they make).
void add_unmeasured(const std::string& dir) {
  repo::Repository r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  repo::InteractionQuery q;
  q.provenance = "synthesised";
  std::vector<ink::Interaction> xs = r.find_interactions(q);  // by id: insertion orders differ
  std::sort(xs.begin(), xs.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  xs.resize(3);
  int k = 0;
  for (ink::Interaction x : xs) {
    x.id = "unmeasured-" + std::to_string(k++);
    x.quality.reset();
    x.review = {};
    r.add_interaction(x);
  }
}

ShardRunOptions quiet() {
  ShardRunOptions o;
  o.progress = false;
  return o;
}

}  // namespace

TEST(Shard, StagesRunInShardsEqualTheSingleMachineBuild) {
  const std::string t = oakink::testing::temp_dir();
  pipeline::BuildOptions single = small(t + "/single");
  single.last_stage = "tink";
  pipeline::run_build(single);
  add_unmeasured(t + "/single");
  single.last_stage = "quality";
  pipeline::run_build(single);

  pipeline::BuildOptions oak = small(t + "/sharded");
  oak.last_stage = "oak";
  pipeline::run_build(oak);
  const int n = 3;
  for (const std::string& stage : shard_stages()) {
    SCOPED_TRACE(stage);
    if (stage == "metrics") add_unmeasured(t + "/sharded");
    const ShardPlan plan = make_plan(t + "/sharded", stage, n);
    if (stage == "metrics") {
      std::size_t items = 0;
      for (const ShardUnit& u : plan.units) items += u.work.at("interactions").size();
      EXPECT_EQ(items, 3u) << "the three interactions without metrics";
    }
    // Planning is deterministic.
    EXPECT_EQ(make_plan(t + "/sharded", stage, n).id, plan.id);
    write_plan(plan, t + "/" + stage + ".json");
    const ShardPlan read = read_plan(t + "/" + stage + ".json");
    ASSERT_EQ(read.id, plan.id);
    const auto dirs = shard_dirs(t, stage, n);
    for (int i = 0; i < n; ++i) {
      if (stage == "tink" && i == 0 && !plan.units_of(0).empty()) {
        // Shard 0 killed after its first unit: it is not finished, the merge refuses it, a
        // rerun finishes it.
        ShardRunOptions kill = quiet();
        kill.after_unit = [](const std::string&) { throw IOError("killed"); };
        EXPECT_THROW(run_shard(read, 0, dirs[0], kill), IOError);
        EXPECT_EQ(shard_state(dirs[0]).state, "unfinished");
        try {
          merge_shards(t + "/sharded", {dirs[0]});
          ADD_FAILURE() << "an unfinished shard was merged";
        } catch (const ConsistencyError& e) {
          EXPECT_NE(std::string(e.what()).find("not finished"), std::string::npos) << e.what();
        }
      }
      const ShardRunReport r = run_shard(read, i, dirs[i], quiet());
      EXPECT_EQ(r.units_done, r.units);
      EXPECT_EQ(shard_state(dirs[i]).state, "finished");
    }
    const MergeReport m = merge_shards(t + "/sharded", dirs);
    EXPECT_EQ(m.shards_merged, n);
    if (stage == "metrics") {
      EXPECT_EQ(m.interactions_completed, 3) << "their metrics came back";
    }
    ASSERT_EQ(m.stages_completed.size(), 1u);
    // Merging again changes nothing.
    const std::size_t count = repo::Repository::open(t + "/sharded").count_interactions();
    const MergeReport again = merge_shards(t + "/sharded", dirs);
    EXPECT_EQ(again.shards_merged, 0);
    EXPECT_EQ(again.shards_already_merged, n);
    EXPECT_EQ(repo::Repository::open(t + "/sharded").count_interactions(), count);
  }
  const repo::Repository a = repo::Repository::open(t + "/single"), b = repo::Repository::open(t + "/sharded");
  EXPECT_GT(a.count_interactions(), 6u);
  EXPECT_EQ(a.count_interactions(), b.count_interactions());
  const std::vector<std::string> diff = compare_repositories(a, b);
  for (const auto& d : diff) ADD_FAILURE() << d;
  // A changed hand is a difference the comparison sees.
  {
    repo::Repository c = repo::Repository::open(t + "/sharded", repo::OpenMode::ReadWrite);
    ink::Interaction x = c.find_interactions().front();
    x.id = "extra";
    x.hand.pose[3] += 1e-12;
    c.add_interaction(x);
    EXPECT_FALSE(compare_repositories(a, c).empty());
  }
  // The merges recorded the build stages: the same build skips them.
  pipeline::BuildOptions again = small(t + "/sharded");
  again.last_stage = "quality";
  const pipeline::BuildReport rep = pipeline::run_build(again);
  for (const auto& s : rep.stages) EXPECT_TRUE(s.skipped) << s.name;
}

TEST(Shard, RefusesShardsOfAnotherRepositoryStateOrPlan) {
  const std::string t = oakink::testing::temp_dir();
  for (const std::string name : {"one", "two"}) {
    pipeline::BuildOptions o = small(t + "/" + name);
    o.last_stage = "oak";
    pipeline::run_build(o);
  }
  const ShardPlan plan = make_plan(t + "/one", "tink-train", 2);
  EXPECT_EQ(plan.units.size(), 1u);
  EXPECT_EQ(plan.units_of(0).size() + plan.units_of(1).size(), 1u);
  // No build options recorded: nothing to plan.
  repo::Repository::open(t + "/bare", repo::OpenMode::Create);
  EXPECT_THROW(make_plan(t + "/bare", "ink", 2), ConsistencyError);
  EXPECT_THROW(make_plan(t + "/one", "link", 2), InvalidInputError);
  EXPECT_TRUE(make_plan(t + "/one", "tink", 2).units.empty()) << "no source grasps yet: nothing to transfer";

  // An edited plan is refused.
  write_plan(plan, t + "/plan.json");
  {
    std::string text = oakink::testing::read_text(t + "/plan.json");
    const auto at = text.find("\"shards\": 2");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 11, "\"shards\": 3");
    std::ofstream(t + "/plan.json") << text;
  }
  EXPECT_THROW(read_plan(t + "/plan.json"), ConsistencyError);

  // A shard of "one" merged into "two": refused, "two" unchanged.
  const int shard = plan.units_of(0).empty() ? 1 : 0;
  run_shard(plan, shard, t + "/s", quiet());
  {
    const MergeReport m = merge_shards(t + "/one", {t + "/s"});
    EXPECT_EQ(m.models_added, 1);
  }
  make_plan(t + "/two", "ink", 1);  // gives "two" its identity
  try {
    merge_shards(t + "/two", {t + "/s"});
    ADD_FAILURE() << "a shard of another repository was merged";
  } catch (const ConsistencyError& e) {
    EXPECT_NE(std::string(e.what()).find("not of"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(t + "/two/models"));
  // The shard folder is this shard's: another plan's shard there is refused.
  const ShardPlan ink = make_plan(t + "/one", "ink", 1);
  EXPECT_THROW(run_shard(ink, 0, t + "/s", quiet()), ConsistencyError);
  EXPECT_THROW(run_shard(ink, 1, t + "/s1", quiet()), InvalidInputError);

  // The repository changed after the plan (another mug joined the category the model trains
  // on): its shards are refused.
  const ShardPlan train2 = make_plan(t + "/two", "tink-train", 1);
  run_shard(train2, 0, t + "/s2", quiet());
  {
    repo::Repository two = repo::Repository::open(t + "/two", repo::OpenMode::ReadWrite);
    repo::ProceduralImport p;
    p.per_category = 1;
    p.seed = 99;
    p.categories = {"mug"};
    p.progress = false;
    repo::import_procedural(two, p);
  }
  try {
    merge_shards(t + "/two", {t + "/s2"});
    ADD_FAILURE() << "a shard of an older state was merged";
  } catch (const ConsistencyError& e) {
    EXPECT_NE(std::string(e.what()).find("another state"), std::string::npos) << e.what();
  }
}
