// The `oakink tink` commands, run as a subprocess on the tiny repository of tink_testing.hpp:
// train, run (partial, killed with SIGKILL, resumed: equal to one full run), review votes
// and pending pictures, transfer, path, render; errors exit non-zero with one line.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "oakink/render/image.hpp"
#include "tink_testing.hpp"

namespace fs = std::filesystem;
namespace ink = oakink::ink;
namespace pipeline = oakink::pipeline;
namespace repo = oakink::repo;
using nlohmann::json;
using oakink::testing::CliRun;
using oakink::testing::run_oakink;

namespace {

const std::string kCheap = " --count 3 --resolution 24 --iterations 15";

// Hand parameters and mapped contact of every transferred interaction, by id.
std::map<std::string, json> transferred(const std::string& dir) {
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
  repo::InteractionQuery q;
  q.provenance = "transferred";
  std::map<std::string, json> out;
  for (const auto& x : r.find_interactions(q)) {
    json j = {{"hand", x.hand}, {"review", ink::review_status_name(x.review.status)}, {"has_metrics", bool(x.quality)}};
    if (const auto mc = r.find_mapped_contact(x.id))
      j["mapped"] = {std::vector<double>(mc->points.data(), mc->points.data() + mc->points.size()), mc->region};
    out[x.id] = j;
  }
  return out;
}

}  // namespace

TEST(TinkCli, TrainsAndReusesTheModel) {
  const std::string dir = oakink::testing::temp_dir();
  tink_testing::build_untrained(dir + "/repo");
  const std::string args = "tink train --repo repo --category can --steps 20 --width 32 --depth 3 --code 4 "
                           "--samples 4000 --batch-samples 256 --json";
  CliRun t = run_oakink(args, dir);
  ASSERT_EQ(t.code, 0) << t.err;
  const json j = json::parse(t.out);
  EXPECT_EQ(j["shapes"], 3);
  EXPECT_EQ(j["steps"], 20);
  EXPECT_EQ(j["finished"], true);
  EXPECT_EQ(j["already_trained"], false);
  EXPECT_TRUE(fs::exists(dir + "/repo/models/can.deepsdf"));

  CliRun unknown = run_oakink("tink train --repo repo --category spaceship", dir);
  EXPECT_EQ(unknown.code, 1);
  EXPECT_NE(unknown.err.find("spaceship"), std::string::npos) << unknown.err;
}

TEST(TinkCli, KilledRunResumesToTheFullResultThenReview) {
  const std::string tmp = oakink::testing::temp_dir();
  const std::string dir = tink_testing::copy_of_base(tmp + "/repo");
  // The review below needs results the filter leaves pending: the tiny model's transfers of
  // a can hold grip badly (2-3 cm in the simulation), so the displacement bound is loosened
  // here (and in the reference run), which also tests the option.
  const std::string run = "tink run --repo " + dir + " --category can --threads 2 --max-displacement-cm 4" + kCheap;

  // Reference: one uninterrupted run in process on another copy.
  const std::string ref_dir = tink_testing::copy_of_base(tmp + "/reference");
  {
    auto r = repo::Repository::open(ref_dir, repo::OpenMode::ReadWrite);
    pipeline::TinkRunOptions o = tink_testing::tiny_run();
    o.metrics = pipeline::repository_metrics_options();  // the command's defaults
    o.filter.max_sim_displacement_cm = 4;
    o.transfer = {};
    o.transfer.path.count = 3;
    o.transfer.path.reconstruct.resolution = 24;
    o.transfer.refine.max_iterations = 15;
    const auto rep = pipeline::run_tink(r, o);
    ASSERT_EQ(rep.pairs_done, 4) << rep.summary();
  }

  CliRun one = run_oakink(run + " --max-pairs 1 --json");
  ASSERT_EQ(one.code, 0) << one.err;
  const json j1 = json::parse(one.out);
  EXPECT_EQ(j1["pairs_total"], 4);
  EXPECT_EQ(j1["pairs_done"], 1);
  EXPECT_EQ(j1["metrics_computed"], 1);
  // SIGKILL part way (wherever it lands, the store must stay consistent), then rerun.
  CliRun killed = run_oakink(run, "", "timeout -s KILL 4");
  EXPECT_NE(killed.code, 1) << killed.err;
  CliRun rest = run_oakink(run);
  ASSERT_EQ(rest.code, 0) << rest.err;
  EXPECT_NE(rest.out.find("4 pairs"), std::string::npos) << rest.out;
  const auto got = transferred(dir), want = transferred(ref_dir);
  ASSERT_EQ(got.size(), 4u);
  for (const auto& [id, value] : want) {
    ASSERT_TRUE(got.count(id)) << id;
    EXPECT_EQ(got.at(id), value) << id;
  }

  // Review: two reviewers needed here; the second accept decides, a reject overrides. Two of
  // the results the filter left pending (the others it rejected already).
  std::vector<std::string> waiting;
  for (const auto& [id, value] : got)
    if (value["review"] == "pending") waiting.push_back(id);
  ASSERT_GE(waiting.size(), 2u) << "the filter passed fewer than 2 of the 4 transfers";
  const std::string a = waiting[0], b = waiting[1];
  CliRun v1 = run_oakink("tink review --repo " + dir + " --reviewer ann --accept " + a + " " + b + " --required 2 --json");
  ASSERT_EQ(v1.code, 0) << v1.err;
  EXPECT_EQ(json::parse(v1.out)[0]["status"], "pending");
  CliRun v2 = run_oakink("tink review --repo " + dir + " --reviewer bob --accept " + a + " --required 2");
  ASSERT_EQ(v2.code, 0) << v2.err;
  EXPECT_NE(v2.out.find("-> accepted"), std::string::npos) << v2.out;
  CliRun v3 = run_oakink("tink review --repo " + dir + " --reviewer cat --reject " + b + " --comment 'thumb floats'");
  ASSERT_EQ(v3.code, 0) << v3.err;
  EXPECT_NE(v3.out.find("-> rejected"), std::string::npos) << v3.out;
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
    EXPECT_EQ(r.load_interaction(a).review.status, ink::ReviewStatus::Accepted);
    EXPECT_EQ(r.load_interaction(b).review.comment, "thumb floats");
  }
  CliRun pending = run_oakink("tink review --repo " + dir + " --pending --pictures pics --size 96 --json", dir);
  ASSERT_EQ(pending.code, 0) << pending.err;
  const json p = json::parse(pending.out);
  ASSERT_EQ(p.size(), waiting.size() - 2);  // the pending ones but the accepted and the rejected
  for (const json& e : p) {
    EXPECT_NE(e["id"], a);
    EXPECT_NE(e["id"], b);
    const oakink::render::Image img = oakink::render::read_png(dir + "/" + e["picture"].get<std::string>());
    EXPECT_GE(img.width, 2 * 96) << e;  // source | target (wider when the caption is)
    EXPECT_GT(img.height, 96) << e;
  }
  CliRun anonymous = run_oakink("tink review --repo " + dir + " --accept " + a);
  EXPECT_EQ(anonymous.code, 1);
  EXPECT_NE(anonymous.err.find("--reviewer"), std::string::npos) << anonymous.err;
}

TEST(TinkCli, TransferPathAndRender) {
  const std::string dir = tink_testing::copy_of_base(oakink::testing::temp_dir() + "/repo");
  CliRun t = run_oakink("tink transfer src/e1/hold e3 --repo " + dir + kCheap + " --store --json");
  ASSERT_EQ(t.code, 0) << t.err;
  const json j = json::parse(t.out);
  EXPECT_EQ(j["id"], "tink/src/e1/hold/e3");
  EXPECT_EQ(j["stored"], true);
  EXPECT_GT(j["mapped_points"].get<int>(), 0);
  EXPECT_TRUE(j["metrics"].contains("penetration_depth_cm")) << j.dump();
  // Stored, it was measured by the selection (as tink run measures), and those metrics are
  // the stored ones: a squeeze only when the refined hand failed the filter.
  const int measured = j["select"]["candidates_measured"].get<int>();
  EXPECT_EQ(j["select"]["passes_filter"], j["filter"] == "passed") << j.dump();
  if (j["select"]["squeeze_deg"].get<double>() == 0 && measured == 1) {
    EXPECT_EQ(j["filter"], "passed") << j.dump();
  }
  CliRun unstored = run_oakink("tink transfer src/e1/hold e2 --repo " + dir + kCheap + " --json");
  ASSERT_EQ(unstored.code, 0) << unstored.err;
  EXPECT_EQ(json::parse(unstored.out)["select"], "off");
  CliRun bad_squeeze = run_oakink("tink transfer src/e1/hold e2 --repo " + dir + kCheap + " --squeeze-deg 1,x");
  EXPECT_EQ(bad_squeeze.code, 1);
  EXPECT_NE(bad_squeeze.err.find("--squeeze-deg"), std::string::npos) << bad_squeeze.err;
  CliRun none = run_oakink("tink transfer src/e1/hold e2 --repo " + dir + kCheap + " --squeeze-deg none --store --json");
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_EQ(json::parse(none.out)["select"]["candidates_measured"], 1) << none.out;
  CliRun dup = run_oakink("tink transfer src/e1/hold e3 --repo " + dir + kCheap + " --store");
  EXPECT_EQ(dup.code, 1);
  EXPECT_NE(dup.err.find("already stored"), std::string::npos) << dup.err;
  CliRun bad_mapping = run_oakink("tink transfer src/e1/hold e2 --repo " + dir + " --mapping closest");
  EXPECT_EQ(bad_mapping.code, 1);
  EXPECT_NE(bad_mapping.err.find("closest"), std::string::npos) << bad_mapping.err;

  CliRun path = run_oakink("tink path e1 e3 --repo " + dir + " -o path --count 3 --resolution 24 --size 64 --json", dir);
  ASSERT_EQ(path.code, 0) << path.err;
  const json pj = json::parse(path.out);
  EXPECT_EQ(pj["from_cache"], true);  // the transfer above decoded and cached it
  EXPECT_EQ(pj["meshes"].size(), 3u);
  for (const auto& f : pj["meshes"]) EXPECT_TRUE(fs::exists(dir + "/" + f.get<std::string>())) << f;
  EXPECT_TRUE(fs::exists(dir + "/path/path.png"));

  CliRun ren = run_oakink("tink render tink/src/e1/hold/e3 --repo " + dir + " -o out/t.png --size 64 --shapes 2", dir);
  ASSERT_EQ(ren.code, 0) << ren.err;
  const oakink::render::Image img = oakink::render::read_png(dir + "/out/t.png");
  EXPECT_GE(img.width, 4 * 64);  // source | 2 path shapes | target
}
