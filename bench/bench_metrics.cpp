// Grasp quality metrics per grasp on a mug-sized object (single thread): penetration (with
// contact), solid intersection volume, simulation displacement and all of them together
// (GraspEvaluator::evaluate); the per-object preprocessing separately. The hand is a
// hand-sized closed surface of ~1.5k triangles (palm block, four fingers and a thumb as
// capsules) grasping the mug's wall, in 16 placements around the mug (the hand's solid
// overlaps the wall by the press depth, as generated grasps do).
// Optional: OAKINK_BENCH_YCB=005_tomato_soup_can.obj uses that YCB scan (made watertight)
// as the object instead.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "../tests/metrics/shapes.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/metrics/close_holes.hpp"
#include "oakink/metrics/evaluator.hpp"

using namespace oakink;
using namespace oakink::metrics;
using geom::Vec3;

namespace {

// Capsule from a to b of radius r: `around` segments per ring, `caps` rings per hemisphere
// and rings every `step_m` along the cylinder (so vertices sample the whole surface, as a
// hand mesh's do).
geom::Mesh capsule(const Vec3& a, const Vec3& b, double r, int around = 12, int caps = 3, double step_m = 0.007) {
  const Vec3 axis = (b - a).normalized();
  const Vec3 u = axis.unitOrthogonal(), v = axis.cross(u);
  const double length = (b - a).norm();
  const int body = std::max(1, int(std::ceil(length / step_m)));
  std::vector<std::pair<Vec3, double>> rings;  // ring centre and radius, from a's pole to b's
  for (int k = 1; k <= caps; ++k) {
    const double lat = -M_PI / 2 + M_PI / 2 * k / caps;
    rings.push_back({a + r * std::sin(lat) * axis, r * std::cos(lat)});
  }
  for (int k = 1; k <= body; ++k) rings.push_back({a + (length * k / body) * axis, r});
  for (int k = 1; k < caps; ++k) {
    const double lat = M_PI / 2 * k / caps;
    rings.push_back({b + r * std::sin(lat) * axis, r * std::cos(lat)});
  }
  std::vector<Vec3> pts{a - r * axis};
  for (const auto& [c, rr] : rings)
    for (int j = 0; j < around; ++j) {
      const double t = 2 * M_PI * j / around;
      pts.push_back(c + rr * (std::cos(t) * u + std::sin(t) * v));
    }
  pts.push_back(b + r * axis);
  const int nrings = int(rings.size()), north = int(pts.size()) - 1;
  auto ring = [&](int k, int j) { return 1 + k * around + (j % around); };
  std::vector<std::array<int, 3>> f;
  for (int j = 0; j < around; ++j) f.push_back({0, ring(0, j + 1), ring(0, j)});
  for (int k = 0; k + 1 < nrings; ++k)
    for (int j = 0; j < around; ++j) {
      f.push_back({ring(k, j), ring(k, j + 1), ring(k + 1, j + 1)});
      f.push_back({ring(k, j), ring(k + 1, j + 1), ring(k + 1, j)});
    }
  for (int j = 0; j < around; ++j) f.push_back({north, ring(nrings - 1, j), ring(nrings - 1, j + 1)});
  geom::Mesh m;
  m.V.resize(Eigen::Index(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) m.V.row(Eigen::Index(i)) = pts[i].transpose();
  m.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) << f[i][0], f[i][1], f[i][2];
  return m;
}

// A grasp of the cup at azimuth `angle`: four fingers tangent to the outer wall on one side,
// the thumb on the opposite side, all pressing `press_m` into the surface; the palm block
// behind the fingers.
geom::Mesh grasp(const testing::CupShape& cup, double angle, double press_m) {
  const double r_f = 0.009;
  std::vector<geom::Mesh> parts;
  const Vec3 radial(std::cos(angle), std::sin(angle), 0), tangent(-std::sin(angle), std::cos(angle), 0);
  for (int i = 0; i < 4; ++i) {
    const double z = 0.025 + 0.019 * i;
    const Vec3 c = (cup.r_out + r_f - press_m) * radial + Vec3(0, 0, z);
    parts.push_back(capsule(c - 0.035 * tangent, c + 0.035 * tangent, r_f));
  }
  const double r_t = 0.011;
  const Vec3 t = -(cup.r_out + r_t - press_m) * radial + Vec3(0, 0, 0.05);
  parts.push_back(capsule(t - 0.03 * tangent, t + 0.03 * tangent, r_t));
  geom::Mesh palm = testing::box(Vec3(-0.01, -0.045, 0.01), Vec3(0.01, 0.045, 0.09));  // radial x, tangent y
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix();
  geom::transform(palm, R, (cup.r_out + 2 * r_f + 0.012) * radial);
  parts.push_back(palm);
  std::vector<const geom::Mesh*> ptrs;
  for (const auto& p : parts) ptrs.push_back(&p);
  return geom::concatenate(ptrs);
}

struct Scene {
  geom::Mesh object;
  std::string name;
  std::vector<geom::Mesh> hands;
  std::unique_ptr<GraspEvaluator> evaluator;
  Scene() {
    testing::CupShape cup;
    cup.handle = true;
    if (const char* ycb = std::getenv("OAKINK_BENCH_YCB")) {
      const auto path = std::filesystem::path(OAKINK_SOURCE_DIR) / ".." / "shared" / "data" / "ycb" / ycb;
      geom::ReadOptions ro;
      ro.weld = true;
      object = geom::read_mesh(path.string(), ro);
      // YCB scans stand on z = 0 around the origin; the cup-sized grasp fits the soup can.
      name = ycb;
    } else {
      object = testing::cup_mesh(cup, 0.003);
      name = "generated mug";
    }
    // 16 azimuths away from the handle (at azimuth 0), pressing 0.5 to 1.3 mm.
    for (int i = 0; i < 16; ++i)
      hands.push_back(grasp(cup, 0.9 + (2 * M_PI - 1.8) * i / 15, 0.0005 + 0.0002 * (i % 5)));
    const auto t0 = std::chrono::steady_clock::now();
    evaluator = std::make_unique<GraspEvaluator>(object, options());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("object: %s, %d vertices, %d faces; hand: %d vertices, %d faces\n", name.c_str(),
                object.num_vertices(), object.num_faces(), hands[0].num_vertices(), hands[0].num_faces());
    std::printf("preprocessing %.0f ms: %s\n", ms, evaluator->report().summary().c_str());
    const auto g = evaluator->evaluate(hands[0]);
    std::printf("grasp 0: %s\n", g.summary().c_str());
    std::printf("%s\n", summarize(evaluator->evaluate(hands, 1)).summary().c_str());
  }
  static MetricsOptions options() {
    MetricsOptions o;
    o.simulation.gravity = Vec3(0, 0, -9.8);  // the mug stands on z = 0
    return o;
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

template <class F>
void per_grasp(benchmark::State& state, F&& f) {
  const auto& s = scene();
  std::size_t i = 0;
  for (auto _ : state) {
    f(s, s.hands[i]);
    i = (i + 1) % s.hands.size();
  }
  state.SetLabel(s.name);
}

void BM_Preprocess(benchmark::State& state) {
  const auto& s = scene();
  for (auto _ : state) {
    GraspEvaluator ev(s.object, Scene::options());
    benchmark::DoNotOptimize(ev.report().total_ms);
  }
  state.SetLabel(s.name + ": signed distance, voxels (128), convex decomposition");
}
BENCHMARK(BM_Preprocess)->Unit(benchmark::kMillisecond)->Iterations(3);

// The proximity structure of the object, built once outside the loops (as the evaluator's).
const ObjectProximity& proximity() {
  static const ObjectProximity prox(scene().object);
  return prox;
}

void BM_Contact(benchmark::State& state) {
  // Signed distances of the hand's vertices (exact only within the 5 mm threshold).
  per_grasp(state, [&](const Scene&, const geom::Mesh& hand) {
    benchmark::DoNotOptimize(in_contact(proximity().signed_distances(hand.V, kContactThresholdM)));
  });
}
BENCHMARK(BM_Contact)->Unit(benchmark::kMillisecond);

void BM_PenetrationAndContact(benchmark::State& state) {
  // Penetration reuses contact's signed distances: the increment over BM_Contact is its cost.
  const auto method = state.range(0) ? PenetrationMethod::NearestObjectVertex : PenetrationMethod::SurfaceDistance;
  per_grasp(state, [&](const Scene&, const geom::Mesh& hand) {
    const auto sd = proximity().signed_distances(hand.V, kContactThresholdM);
    benchmark::DoNotOptimize(proximity().penetration(hand.V, sd, method).depth_cm);
    benchmark::DoNotOptimize(in_contact(sd));
  });
  state.SetLabel(state.range(0) ? "to the nearest object vertex (OakInk)" : "to the surface (ObMan)");
}
BENCHMARK(BM_PenetrationAndContact)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_IntersectionVolume(benchmark::State& state) {
  // Arg 0: 128 voxels along the longest side (OakInk); 5: ObMan's 5 mm pitch.
  static const SolidIntersection oakink(scene().evaluator->closed_object());
  static const SolidIntersection obman(scene().evaluator->closed_object(), IntersectionOptions{128, 0.005});
  const SolidIntersection& volume = state.range(0) ? obman : oakink;
  per_grasp(state, [&](const Scene&, const geom::Mesh& hand) {
    benchmark::DoNotOptimize(volume.volume_cm3(close_holes_fan(hand)));
  });
  state.SetLabel(state.range(0) ? "5 mm pitch (ObMan)" : "128 voxels along the longest side (OakInk)");
}
BENCHMARK(BM_IntersectionVolume)->Arg(0)->Arg(5)->Unit(benchmark::kMillisecond);

void BM_Simulation(benchmark::State& state) {
  // Arg 1: the default (convex decomposition, triangle culling); 0: culling off (Bullet's own
  // convex-concave algorithm); 2: the object as a single convex hull.
  SimulationOptions o = Scene::options().simulation;
  o.cull_separated_triangles = state.range(0) != 0;
  static const ConvexDecomposition hull = single_convex_hull(scene().evaluator->closed_object());
  const ConvexDecomposition& object = state.range(0) == 2 ? hull : scene().evaluator->collision_object();
  const GraspSimulator sim(object, o);
  // Where the time goes, per grasp and step (SimulationResult's counts; 0 without culling).
  double in_boxes = 0, tests = 0, contacts = 0, runs = 0;
  per_grasp(state, [&](const Scene&, const geom::Mesh& hand) {
    const SimulationResult r = sim.simulate(hand);
    in_boxes += double(r.triangles_in_boxes);
    tests += double(r.triangle_tests);
    contacts += r.contact_points;
    runs += 1;
  });
  const double steps = std::max(1, o.steps) * std::max(1.0, runs);
  state.counters["parts"] = double(object.parts.size());
  state.counters["tri_in_boxes_per_step"] = in_boxes / steps;
  state.counters["gjk_per_step"] = tests / steps;
  state.counters["contacts_end"] = contacts / std::max(1.0, runs);
  const char* labels[] = {"decomposition, no culling", "decomposition, culling", "single convex hull, culling"};
  state.SetLabel(labels[state.range(0)]);
}
BENCHMARK(BM_Simulation)->Arg(1)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_AllMetrics(benchmark::State& state) {
  per_grasp(state, [&](const Scene& s, const geom::Mesh& hand) { benchmark::DoNotOptimize(s.evaluator->evaluate(hand).total_ms); });
}
BENCHMARK(BM_AllMetrics)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
