// The procedural object library: every category's instances are closed, outward, labelled,
// plausibly sized, of the expected topology, deterministic in the seed and varied across seeds.
#include <gtest/gtest.h>

#include <chrono>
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
      {"hammer", {0.25, 0.34, 0}},       {"pen", {0.125, 0.155, 0}},         {"toothbrush", {0.165, 0.2, 0}},
      {"frying pan", {0.34, 0.5, 1}},    {"flashlight", {0.12, 0.22, 0}},    {"wineglass", {0.13, 0.21, 0}},
      {"teapot", {0.2, 0.3, 1}},         {"apple", {0.06, 0.1, 0}},          {"banana", {0.13, 0.24, 0}},
      {"donut", {0.09, 0.14, 1}},        {"box", {0.08, 0.21, 0}},           {"mouse", {0.1, 0.125, 0}},
      {"phone", {0.135, 0.166, 0}},      {"lightbulb", {0.09, 0.14, 0}},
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
  for (int i = 0; i < 3; ++i) {
    const std::uint64_t seed = oak::instance_seed(7, category, i);
    oak::MeshingReport report;
    auto t0 = std::chrono::steady_clock::now();
    oak::Object o = oak::generate_object(category, seed, {}, &report);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
    EXPECT_LT(seconds, 1.5);
  }
}

INSTANTIATE_TEST_SUITE_P(AllCategories, LibraryTest, ::testing::ValuesIn(oak::procedural_categories()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string s = param_info.param;
                           for (char& c : s)
                             if (c == ' ') c = '_';
                           return s;
                         });

}  // namespace
