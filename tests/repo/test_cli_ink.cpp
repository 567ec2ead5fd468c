// The `oakink ink` commands, run as a subprocess: import OakInk-Shape onto stored objects,
// list with filters, compute and store contact, render; errors exit non-zero with one line.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "oakink/hand/layer.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/render/image.hpp"
#include "oakink/repo/store.hpp"
#include "repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
namespace oak = oakink::oak;
namespace repo = oakink::repo;
namespace ink = oakink::ink;
namespace hand = oakink::hand;
using nlohmann::json;
using oakink::testing::CliRun;
using oakink::testing::run_oakink;

namespace {

oak::Object object_with_mesh(const std::string& id, const std::string& category, oakink::geom::Mesh mesh) {
  oak::Object o;
  o.id = id;
  o.name = "test " + id;
  o.category = category;
  o.source = oak::Source::User;
  mesh.labels.assign(std::size_t(mesh.num_vertices()), 0);
  o.mesh = std::move(mesh);
  o.parts = {{"body", {}, {"held_by_hand"}, 0}};
  return o;
}

std::string fixture() { return oakink::testing::source_dir() + "/tests/ink/fixtures/oakink_shape_v2"; }

}  // namespace

TEST(InkCli, ImportsListsAndRefusesUnknownIds) {
  const std::string dir = oakink::testing::temp_dir();
  {
    auto r = repo::Repository::open(dir + "/repo", repo::OpenMode::Create);
    r.add_object(object_with_mesh("A16013", "mug", repo_testing::labelled_box()));
  }
  CliRun imp = run_oakink("ink import-oakink-shape " + fixture() + " --repo repo", dir);
  ASSERT_EQ(imp.code, 0) << imp.err;
  EXPECT_NE(imp.out.find("added 4 interactions and 1 handover pairs"), std::string::npos) << imp.out;
  EXPECT_NE(imp.out.find("C50001 (1), S10001 (2), S10002 (1)"), std::string::npos) << imp.out;

  CliRun all = run_oakink("ink list --repo repo --json", dir);
  ASSERT_EQ(all.code, 0) << all.err;
  const json j = json::parse(all.out);
  ASSERT_EQ(j.size(), 4u);
  EXPECT_EQ(j[0]["id"], "mug/A16013/0ab3c5f6d1");
  EXPECT_EQ(j[0]["category"], "mug");
  EXPECT_EQ(j[0]["intent"], "use");
  CliRun give = run_oakink("ink list --repo repo --intent handout --json", dir);
  ASSERT_EQ(give.code, 0) << give.err;
  ASSERT_EQ(json::parse(give.out).size(), 1u);
  EXPECT_EQ(json::parse(give.out)[0]["id"], "mug/A16013/2b3c4d5e6f");
  CliRun none = run_oakink("ink list --repo repo --category pen --provenance imported", dir);
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_NE(none.out.find("0 interactions"), std::string::npos) << none.out;

  CliRun pairs = run_oakink("ink list --repo repo --pairs --json", dir);
  ASSERT_EQ(pairs.code, 0) << pairs.err;
  EXPECT_EQ(json::parse(pairs.out),
            json::parse(R"([{"giver": "mug/A16013/2b3c4d5e6f", "receiver": "mug/A16013/3c4d5e6f7a"}])"));
  CliRun no_pairs = run_oakink("ink list --repo repo --pairs --object S10001", dir);
  ASSERT_EQ(no_pairs.code, 0) << no_pairs.err;
  EXPECT_NE(no_pairs.out.find("0 handover pairs"), std::string::npos) << no_pairs.out;

  CliRun bad = run_oakink("ink list --repo repo --intent grab", dir);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("grab"), std::string::npos) << bad.err;
  CliRun unknown = run_oakink("ink contact nope --repo repo", dir);
  EXPECT_EQ(unknown.code, 1);
  EXPECT_NE(unknown.err.find("unknown interaction id 'nope'"), std::string::npos) << unknown.err;
  EXPECT_EQ(std::count(unknown.err.begin(), unknown.err.end(), '\n'), 1) << unknown.err;
  CliRun norepo = run_oakink("ink list --repo absent", dir);
  EXPECT_EQ(norepo.code, 1);
}

// An object whose vertices lie exactly on the 32 anchors of the posed open hand (plus three
// far away): with the paper definition each anchor point is in contact with its own region
// at contactness 1, the far ones are not, so the per-region counts are the anchor counts.
TEST(InkCli, ContactStoresAndCountsRegionsAndRenders) {
  const std::string dir = oakink::testing::temp_dir();
  ink::Interaction x;
  x.id = "g1";
  x.object_id = "anchors";
  x.intent = ink::Intent::Hold;
  for (int i = 3; i < 48; ++i) x.hand.pose[i] = 0.2;  // a curled hand
  const hand::HandLayer layer(hand::model_from_spec("open"));
  const hand::RowMatXd anchors = hand::anchor_positions(layer.model(), ink::pose_hand(layer, x.hand).verts);
  oakink::geom::Mesh mesh;
  mesh.V.resize(35, 3);
  for (int i = 0; i < 32; ++i) mesh.V.row(i) = anchors.row(i);
  mesh.V.row(32) << 1, 0, 0;
  mesh.V.row(33) << 1, 0.1, 0;
  mesh.V.row(34) << 1, 0, 0.1;
  mesh.F.resize(33, 3);
  for (int i = 0; i < 33; ++i) mesh.F.row(i) << 32, i, i + 1;
  {
    auto r = repo::Repository::open(dir + "/repo", repo::OpenMode::Create);
    r.add_object(object_with_mesh("anchors", "box", mesh));
    r.add_interaction(x);
  }
  CliRun c = run_oakink("ink contact g1 --repo repo --json", dir);
  ASSERT_EQ(c.code, 0) << c.err;
  const json j = json::parse(c.out);
  EXPECT_EQ(j["num_points"], 35);
  EXPECT_EQ(j["num_in_contact"], 32);
  for (int k = 0; k < hand::kNumRegions; ++k) {
    const std::size_t n = hand::region_anchors()[std::size_t(k)].size();
    if (n == 0)
      EXPECT_FALSE(j["regions"].contains(hand::region_name(k)));
    else
      EXPECT_EQ(j["regions"].value(hand::region_name(k), 0), int(n)) << hand::region_name(k);
  }
  {
    auto r = repo::Repository::open(dir + "/repo", repo::OpenMode::ReadOnly);
    auto stored = r.find_contact("g1");
    ASSERT_TRUE(stored.has_value());
    EXPECT_EQ(stored->method, "paper");
    for (int i = 0; i < 32; ++i) {
      EXPECT_EQ(stored->map.region[std::size_t(i)], hand::anchor_region(i)) << "anchor " << i;
      EXPECT_DOUBLE_EQ(stored->map.contactness[std::size_t(i)], 1.0) << "anchor " << i;
    }
    for (int i = 32; i < 35; ++i) EXPECT_EQ(stored->map.region[std::size_t(i)], -1);
  }
  CliRun text = run_oakink("ink contact g1 --repo repo", dir);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("32 of 35 object vertices in contact (paper), stored"), std::string::npos) << text.out;

  CliRun ren = run_oakink("ink render g1 --repo repo -o out/g1.png --size 64 --views 2", dir);
  ASSERT_EQ(ren.code, 0) << ren.err;
  const oakink::render::Image img = oakink::render::read_png(dir + "/out/g1.png");
  EXPECT_GE(img.width, 2 * 64 + 2);  // two views side by side (the caption may widen it)
  EXPECT_GT(img.height, 64);
  // Something besides the white background was drawn.
  int non_white = 0;
  for (std::uint8_t v : img.data) non_white += v < 250;
  EXPECT_GT(non_white, 100);
}

TEST(InkCli, SynthMetricsAndHeatmapOnATinyLibrary) {
  const std::string dir = oakink::testing::temp_dir();
  CliRun build = run_oakink("oak build --repo repo --per-category 1 --categories can,mug --no-progress", dir);
  ASSERT_EQ(build.code, 0) << build.err;

  CliRun syn = run_oakink(
      "ink synth --repo repo --category can --intent hold --intent hand-out --per-object 1 --seed 2 --json "
      "--no-progress --sdf-pitch-mm 4 --no-metrics --candidates 1",
      dir);
  ASSERT_EQ(syn.code, 0) << syn.err;
  // A category of the taxonomy without objects here is a refusal, not "0 grasps" and exit 0.
  const CliRun none = run_oakink("ink synth --repo repo --category scissors --no-progress", dir);
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.err.find("'scissors' has no objects"), std::string::npos) << none.err;
  const json rep = json::parse(syn.out);
  EXPECT_EQ(rep["objects"], 1);
  EXPECT_EQ(rep["requested"], 3);  // one hold grasp and one handover pair
  EXPECT_EQ(rep["stored"], 3);
  EXPECT_EQ(rep["handover_pairs"], 1);
  EXPECT_EQ(rep["metrics"]["computed"], 0);
  EXPECT_EQ(rep["measured_by_synthesis"], 0);
  EXPECT_GT(rep["synthesis_ms_per_grasp"].get<double>(), 0.0);
  const std::string object_id = "proc-can-s0-0000";
  EXPECT_EQ(rep["ids"], json::parse(R"(["synth/)" + object_id + R"(/hold/2-0", "synth/)" + object_id +
                                    R"(/hand-out/2-0", "synth/)" + object_id + R"(/receive/2-0"])"));
  {
    auto r = repo::Repository::open(dir + "/repo");
    EXPECT_FALSE(r.load_interaction("synth/" + object_id + "/hold/2-0").quality.has_value());
    EXPECT_EQ(r.handover_pairs().size(), 1u);
  }
  // Metrics measures what has none (the skip and recompute paths: tests/pipeline).
  CliRun met = run_oakink("ink metrics --repo repo --json --no-progress --no-simulation", dir);
  ASSERT_EQ(met.code, 0) << met.err;
  EXPECT_EQ(json::parse(met.out)["computed"], 3);
  EXPECT_NE(json::parse(met.out)["method"].get<std::string>().find("simulate=off"), std::string::npos);
  {
    auto r = repo::Repository::open(dir + "/repo");
    const auto x = r.load_interaction("synth/" + object_id + "/hold/2-0");
    ASSERT_TRUE(x.quality.has_value());
    EXPECT_NE(x.quality->find("penetration_depth"), nullptr);
    EXPECT_EQ(x.quality->find("sim_displacement"), nullptr);  // not simulated
    EXPECT_TRUE(r.find_contact(x.id).has_value());
  }

  CliRun heat = run_oakink("ink heatmap --repo repo --category can -o out/can.png --size 96 --views 2", dir);
  ASSERT_EQ(heat.code, 0) << heat.err;
  const oakink::render::Image img = oakink::render::read_png(dir + "/out/can.png");
  EXPECT_GE(img.width, 2 * 96);
  EXPECT_GT(img.height, 96);
  CliRun folder = run_oakink("ink heatmap --repo repo --category can -o out/heat --size 64 --views 1", dir);
  ASSERT_EQ(folder.code, 0) << folder.err;
  EXPECT_TRUE(fs::exists(dir + "/out/heat/" + object_id + ".png"));
  EXPECT_TRUE(fs::exists(dir + "/out/heat/can.png"));

  // Errors: one line, non-zero exit.
  CliRun no_grasps = run_oakink("ink heatmap --repo repo --category mug -o out/mug.png", dir);
  EXPECT_EQ(no_grasps.code, 1);
  EXPECT_NE(no_grasps.err.find("no interactions"), std::string::npos) << no_grasps.err;
  CliRun bad_cat = run_oakink("ink synth --repo repo --category spaceship", dir);
  EXPECT_EQ(bad_cat.code, 1);
  EXPECT_NE(bad_cat.err.find("spaceship"), std::string::npos) << bad_cat.err;
  CliRun bad_id = run_oakink("ink metrics --repo repo --ids nope --no-progress", dir);
  EXPECT_NE(bad_id.code, 0);
  EXPECT_NE(bad_id.err.find("nope"), std::string::npos) << bad_id.err;
}
