// Ink: contact per grasp (paper and Tink definitions) on a mug-sized object, the handover
// check, and the OakInk-Shape import of the test fixtures.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "oakink/hand/open_hand.hpp"
#include "oakink/ink/ink.hpp"

using namespace oakink;

namespace {

// A closed UV sphere of radius r (m) with about n x 2n vertices.
geom::Mesh uv_sphere(double r, int n) {
  geom::Mesh m;
  const int rings = n, segs = 2 * n;
  m.V.resize(2 + (rings - 1) * segs, 3);
  m.V.row(0) << 0, 0, r;
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      const double th = std::numbers::pi * i / rings, ph = 2 * std::numbers::pi * j / segs;
      m.V.row(1 + (i - 1) * segs + j) << r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph),
          r * std::cos(th);
    }
  const int south = int(m.V.rows()) - 1;
  m.V.row(south) << 0, 0, -r;
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < segs; ++j) f.emplace_back(0, 1 + j, 1 + (j + 1) % segs);
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      const int a = 1 + (i - 1) * segs + j, b = 1 + (i - 1) * segs + (j + 1) % segs;
      const int c = a + segs, d = b + segs;
      f.emplace_back(a, c, d);
      f.emplace_back(a, d, b);
    }
  const int last = 1 + (rings - 2) * segs;
  for (int j = 0; j < segs; ++j) f.emplace_back(south, last + (j + 1) % segs, last + j);
  m.F.resize(int(f.size()), 3);
  for (size_t k = 0; k < f.size(); ++k) m.F.row(int(k)) = f[k].transpose();
  return m;
}

struct Setup {
  hand::HandLayer layer{hand::open_hand(hand::Side::Right)};
  geom::Mesh object = uv_sphere(0.04, 50);  // 4,902 vertices, mug-sized
  ink::Interaction grasp;
  Setup() {
    grasp.id = "bench";
    grasp.object_id = "sphere";
    // The palm (facing -y) over the sphere's top in y: the mean of the palm anchors 5, 12,
    // 18, 25 placed 4 mm above the sphere.
    const hand::HandOutput out = ink::pose_hand(layer, grasp.hand);
    const auto anchors = hand::anchor_positions(layer.model(), out.verts);
    Eigen::Vector3d palm = Eigen::Vector3d::Zero();
    for (int a : {5, 12, 18, 25}) palm += anchors.row(a).transpose() / 4.0;
    grasp.hand.tsl = Eigen::Vector3d(0, 0.044, 0) - palm;
  }
};

const Setup& setup() {
  static const Setup s;
  return s;
}

void BM_ContactPaper(benchmark::State& state) {
  const Setup& s = setup();
  ink::HandLayers layers{&s.layer, nullptr};
  int n = 0;
  for (auto _ : state) {
    const ink::ContactMap m = ink::interaction_contact(layers, s.grasp, s.object);
    n = m.num_in_contact();
    benchmark::DoNotOptimize(n);
  }
  state.counters["points_in_contact"] = n;
  state.counters["object_vertices"] = s.object.num_vertices();
}
BENCHMARK(BM_ContactPaper)->Unit(benchmark::kMicrosecond);

void BM_ContactTink(benchmark::State& state) {
  const Setup& s = setup();
  ink::HandLayers layers{&s.layer, nullptr};
  ink::ContactOptions o;
  o.method = ink::ContactMethod::Tink;
  int n = 0;
  for (auto _ : state) {
    const ink::ContactMap m = ink::interaction_contact(layers, s.grasp, s.object, o);
    n = m.num_in_contact();
    benchmark::DoNotOptimize(n);
  }
  state.counters["points_in_contact"] = n;
}
BENCHMARK(BM_ContactTink)->Unit(benchmark::kMicrosecond);

void BM_HandoverCheck(benchmark::State& state) {
  const Setup& s = setup();
  ink::HandLayers layers{&s.layer, nullptr};
  ink::Interaction giver = s.grasp, receiver = s.grasp;
  giver.intent = ink::Intent::HandOut;
  receiver.intent = ink::Intent::Receive;
  receiver.hand.tsl.z() += 0.12;
  for (auto _ : state) benchmark::DoNotOptimize(ink::check_handover(layers, giver, receiver).min_distance_m);
}
BENCHMARK(BM_HandoverCheck)->Unit(benchmark::kMicrosecond);

void BM_ImportOakInkShapeFixtures(benchmark::State& state) {
  const std::string root = std::string(OAKINK_SOURCE_DIR) + "/tests/ink/fixtures/oakink_shape_v2";
  size_t n = 0;
  for (auto _ : state) {
    n = ink::import_oakink_shape(root).size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["grasps"] = double(n);
}
BENCHMARK(BM_ImportOakInkShapeFixtures)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
