// The procedural object library: every category's instances are closed, outward, labelled,
// plausibly sized, of the expected topology, deterministic in the seed and varied across seeds.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/oak/knowledge.hpp"
#include "oakink/oak/library.hpp"

namespace oak = oakink::oak;
namespace geom = oakink::geom;

namespace {

// Plausible real-world sizes: the longest side of the bounding box (m).
struct Expect {
  double min_len, max_len;
  int genus;  // handles through the solid (mug handle, donut hole, pan hanging hole)
};

const std::map<std::string, Expect>& expectations() {
  static const std::map<std::string, Expect> e = {
      {"mug", {0.08, 0.13, 1}},          {"cup", {0.085, 0.13, 0}},          {"bowl", {0.12, 0.18, 0}},
      {"can", {0.095, 0.126, 0}},        {"cylinder bottle", {0.18, 0.25, 0}}, {"lotion bottle", {0.14, 0.23, 0}},
      {"trigger sprayer", {0.19, 0.29, 0}}, {"knife", {0.18, 0.30, 0}},       {"screwdriver", {0.14, 0.27, 0}},
      {"hammer", {0.25, 0.34, 0}},       {"pen", {0.125, 0.155, 1}},         {"toothbrush", {0.165, 0.2, 0}},
      {"frying pan", {0.34, 0.5, 1}},    {"flashlight", {0.12, 0.22, 0}},    {"wineglass", {0.13, 0.21, 0}},
      {"teapot", {0.2, 0.3, 1}},         {"apple", {0.06, 0.1, 0}},          {"banana", {0.13, 0.24, 0}},
      {"donut", {0.09, 0.14, 1}},        {"box", {0.08, 0.21, 0}},           {"mouse", {0.095, 0.13, 0}},
      {"phone", {0.135, 0.166, 0}},      {"lightbulb", {0.09, 0.14, 0}},
      // Tools and devices (scissors: the two finger loops; wrench: the ring end).
      {"wrench", {0.11, 0.26, 1}},       {"drill", {0.19, 0.30, 0}},         {"pincer", {0.135, 0.22, 0}},
      {"scissors", {0.115, 0.205, 2}},   {"stapler", {0.115, 0.2, 0}},       {"squeeze tube", {0.11, 0.225, 0}},
      {"eyeglasses", {0.12, 0.17, 0}},   {"headphones", {0.175, 0.23, 0}},   {"binoculars", {0.1, 0.17, 0}},
      {"game controller", {0.13, 0.17, 0}}, {"camera", {0.1, 0.15, 0}},
  };
  return e;
}

int euler_characteristic(const geom::Mesh& m) {
  std::set<std::pair<int, int>> edges;
  for (int f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  return m.num_vertices() - int(edges.size()) + m.num_faces();
}

class LibraryTest : public ::testing::TestWithParam<std::string> {};

TEST_P(LibraryTest, InstancesAreWatertightLabelledAndPlausible) {
  const std::string category = GetParam();
  ASSERT_TRUE(expectations().count(category)) << category;
  const Expect& ex = expectations().at(category);
  oak::KnowledgeBase kb;
  for (int i = 0; i < 2; ++i) {
    const std::uint64_t seed = oak::instance_seed(7, category, i);
    oak::MeshingReport report;
    oak::Object o = oak::generate_object(category, seed, {}, &report);
    SCOPED_TRACE(category + " seed " + std::to_string(seed) + ": " + report.summary());
    auto topo = geom::check_topology(o.mesh);
    EXPECT_TRUE(topo.watertight) << topo.summary();
    EXPECT_TRUE(topo.outward) << topo.summary();
    EXPECT_EQ(topo.components, 1) << topo.summary();
    EXPECT_EQ(euler_characteristic(o.mesh), 2 - 2 * ex.genus);
    EXPECT_GT(geom::signed_volume(o.mesh), 0);
    // Every vertex has a part, every part has vertices, labels agree with the parts.
    ASSERT_EQ(int(o.mesh.labels.size()), o.mesh.num_vertices());
    for (int l : o.mesh.labels) ASSERT_TRUE(l >= 0 && l < int(o.parts.size()));
    int covered = 0;
    for (const auto& p : o.parts) {
      EXPECT_GT(p.vertex_count, 0) << "part " << p.name;
      covered += p.vertex_count;
    }
    EXPECT_EQ(covered, o.mesh.num_vertices());
    // The knowledge base accepts it (known category and phrases, consistent parts).
    EXPECT_NO_THROW(kb.add_object(o));
    // Canonical frame: centred on the bounding box; plausible size.
    geom::AABB box = geom::bounding_box(o.mesh);
    EXPECT_LT(box.center().norm(), 1e-9);
    double len = box.extent().maxCoeff();
    EXPECT_GE(len, ex.min_len);
    EXPECT_LE(len, ex.max_len);
    EXPECT_GE(o.mesh.num_vertices(), 2500);
    EXPECT_LE(o.mesh.num_vertices(), 9000);
  }
}

TEST_P(LibraryTest, SameSeedSameMeshOtherSeedOtherShape) {
  const std::string category = GetParam();
  oak::Object a = oak::generate_object(category, 11);
  oak::Object b = oak::generate_object(category, 11);
  ASSERT_EQ(a.mesh.num_vertices(), b.mesh.num_vertices());
  ASSERT_EQ(a.mesh.num_faces(), b.mesh.num_faces());
  EXPECT_EQ(a.mesh.V, b.mesh.V);
  EXPECT_EQ(a.mesh.F, b.mesh.F);
  EXPECT_EQ(a.mesh.labels, b.mesh.labels);
  EXPECT_EQ(a.provenance.params, b.provenance.params);
  EXPECT_EQ(a.id, b.id);
  oak::Object c = oak::generate_object(category, 12);
  EXPECT_NE(a.provenance.params, c.provenance.params);
  EXPECT_NE(a.id, c.id);
  geom::Vec3 ea = geom::bounding_box(a.mesh).extent(), ec = geom::bounding_box(c.mesh).extent();
  EXPECT_GT((ea - ec).norm(), 1e-3) << "seeds 11 and 12 give boxes " << ea.transpose() << " and " << ec.transpose();
}

TEST(Library, CoversTheRequestedCategoriesWithValidPhrases) {
  const std::vector<std::string> wanted = {"mug", "cup", "bowl", "can", "cylinder bottle", "lotion bottle",
                                           "trigger sprayer", "knife", "screwdriver", "hammer", "pen", "toothbrush",
                                           "frying pan", "flashlight", "wineglass", "teapot", "apple", "banana",
                                           "donut", "box", "mouse", "phone", "lightbulb", "wrench", "drill",
                                           "pincer", "scissors", "stapler", "squeeze tube", "eyeglasses",
                                           "headphones", "binoculars", "game controller", "camera"};
  auto cats = oak::procedural_categories();
  oak::Vocabulary vocab = oak::Vocabulary::builtin();
  for (const auto& w : wanted) {
    EXPECT_TRUE(oak::has_generator(w)) << w;
    oak::Design d = oak::design_object(w, 3);
    EXPECT_FALSE(d.parts.empty());
    for (const auto& p : d.parts)
      for (const auto& ph : p.phrases) EXPECT_NE(vocab.find(ph), nullptr) << w << " part " << p.name << " phrase " << ph;
  }
  EXPECT_EQ(cats.size(), wanted.size());
  // Every category of the taxonomy (the paper's 33 and the release's squeeze tube) has one.
  const oak::Taxonomy taxonomy = oak::Taxonomy::builtin();
  EXPECT_EQ(cats.size(), taxonomy.categories().size());
  EXPECT_TRUE(oak::has_generator("trigger_sprayer"));  // released folder names resolve too
  EXPECT_TRUE(oak::has_generator("power_drill"));
  EXPECT_TRUE(oak::has_generator("squeezable"));
  EXPECT_FALSE(oak::has_generator("spatula"));
  EXPECT_THROW(oak::design_object("spatula", 1), oakink::InvalidInputError);
  EXPECT_THROW(oak::design_object("no such thing", 1), oakink::InvalidInputError);
}

TEST(Library, ToolsAndDevicesOfferTheirIntentsOnThePartsAHandUses) {
  // Per category: the parts 'use', 'hold' (= 'lift-up') and 'hand-out' may act on.
  struct Want {
    std::set<std::string> use, hold, hand_out;
  };
  const std::map<std::string, Want> want = {
      {"wrench", {{"handle"}, {"handle"}, {"open end", "ring end"}}},
      {"drill", {{"trigger"}, {"handle"}, {"body"}}},
      {"pincer", {{"left handle", "right handle"}, {"left handle", "right handle"}, {"jaws"}}},
      {"scissors", {{"thumb handle", "finger handle"}, {"thumb handle", "finger handle"}, {"blades"}}},
      {"stapler", {{"top arm"}, {"base"}, {"base"}}},
      {"squeeze tube", {{"body"}, {"body"}, {"body", "cap"}}},
      {"eyeglasses", {{"frame"}, {"frame"}, {"left temple", "right temple", "left lens", "right lens"}}},
      {"headphones", {{"headband"}, {"headband"}, {"left ear cup", "right ear cup"}}},
      {"binoculars", {{"left barrel", "right barrel"}, {"left barrel", "right barrel"}, {"left barrel", "right barrel"}}},
      {"game controller", {{"buttons"}, {"left grip", "right grip"}, {"body"}}},
      {"camera", {{"shutter button"}, {"body"}, {"lens"}}},
  };
  const oak::Vocabulary vocab = oak::Vocabulary::builtin();
  for (const auto& [category, w] : want) {
    oak::Object o = oak::generate_object(category, oak::instance_seed(7, category, 0));
    std::map<oak::Intent, std::string> part;
    for (const auto& s : oak::intents_of(o, vocab)) {
      EXPECT_TRUE(s.supported) << category << " " << oak::to_string(s.intent) << ": " << s.reason;
      part[s.intent] = s.part;
    }
    EXPECT_TRUE(w.use.count(part[oak::Intent::Use])) << category << " use: " << part[oak::Intent::Use];
    EXPECT_TRUE(w.hold.count(part[oak::Intent::Hold])) << category << " hold: " << part[oak::Intent::Hold];
    EXPECT_EQ(part[oak::Intent::LiftUp], part[oak::Intent::Hold]) << category;
    EXPECT_TRUE(w.hand_out.count(part[oak::Intent::HandOut])) << category << " hand-out: " << part[oak::Intent::HandOut];
  }
}

TEST(Library, SizesFollowTheDrawnParameters) {
  // The mug's height parameter is its bounding-box height; the knife's length is its length.
  for (std::uint64_t seed : {1ull, 2ull, 3ull}) {
    oak::Object mug = oak::generate_object("mug", seed);
    double h = mug.provenance.params.at("height_m");
    EXPECT_GE(h, 0.08);
    EXPECT_LE(h, 0.12);
    EXPECT_NEAR(geom::bounding_box(mug.mesh).extent().z(), h, 0.003);
    oak::Object knife = oak::generate_object("knife", seed);
    double len = knife.provenance.params.at("length_m");
    EXPECT_GE(len, 0.18);
    EXPECT_LE(len, 0.30);
    EXPECT_NEAR(geom::bounding_box(knife.mesh).extent().x(), len, 0.003);
  }
}

TEST(Library, InstanceSeedsAreDistinct) {
  std::set<std::uint64_t> seeds;
  for (const auto& c : oak::procedural_categories())
    for (int i = 0; i < 50; ++i) seeds.insert(oak::instance_seed(0, c, i));
  EXPECT_EQ(seeds.size(), 50 * oak::procedural_categories().size());
  EXPECT_EQ(oak::instance_seed(5, "mug", 3), oak::instance_seed(5, "mug", 3));
  EXPECT_NE(oak::instance_seed(5, "mug", 3), oak::instance_seed(6, "mug", 3));
}

INSTANTIATE_TEST_SUITE_P(AllCategories, LibraryTest, ::testing::ValuesIn(oak::procedural_categories()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string s = param_info.param;
                           for (char& c : s)
                             if (c == ' ') c = '_';
                           return s;
                         });

}  // namespace
