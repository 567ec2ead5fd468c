// Spatial queries on a 16k-face scan: closest point (BVH vs brute force), signed distance
// (exact vs SdfGrid lookup), winding number (fast vs exact). Rates in counters["queries_per_s"].
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>

#include "oakink/geom/bvh.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/geom/winding.hpp"

using namespace oakink::geom;

namespace {

std::string scan_path() {
  if (const char* env = std::getenv("OAKINK_SHARED_DATA")) return std::string(env) + "/ycb/011_banana.obj";
  return std::string(OAKINK_SOURCE_DIR) + "/../shared/data/ycb/011_banana.obj";
}

// A UV sphere of radius 5 cm with 2 * 128 * 63 = 16128 faces.
Mesh generated_sphere() {
  const int n_lat = 64, n_lon = 128;
  const double r = 0.05;
  Mesh m;
  m.V.resize(2 + (n_lat - 1) * n_lon, 3);
  m.V.row(0) << 0, 0, r;
  for (int i = 1; i < n_lat; ++i)
    for (int j = 0; j < n_lon; ++j) {
      const double t = std::numbers::pi * i / n_lat, p = 2 * std::numbers::pi * j / n_lon;
      m.V.row(1 + (i - 1) * n_lon + j) << r * std::sin(t) * std::cos(p), r * std::sin(t) * std::sin(p),
          r * std::cos(t);
    }
  const int south = int(m.V.rows()) - 1;
  m.V.row(south) << 0, 0, -r;
  auto ring = [&](int i, int j) { return 1 + i * n_lon + j % n_lon; };
  m.F.resize(2 * n_lon * (n_lat - 1), 3);
  int f = 0;
  for (int j = 0; j < n_lon; ++j) m.F.row(f++) << 0, ring(0, j), ring(0, j + 1);
  for (int i = 0; i + 2 < n_lat; ++i)
    for (int j = 0; j < n_lon; ++j) {
      m.F.row(f++) << ring(i, j), ring(i + 1, j), ring(i + 1, j + 1);
      m.F.row(f++) << ring(i, j), ring(i + 1, j + 1), ring(i, j + 1);
    }
  for (int j = 0; j < n_lon; ++j) m.F.row(f++) << south, ring(n_lat - 2, j + 1), ring(n_lat - 2, j);
  return m;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Scene {
  Mesh mesh;
  std::unique_ptr<SignedDistance> sdf, sdf_pseudo;
  std::unique_ptr<WindingNumber> winding;
  SdfGrid grid;
  std::vector<Vec3> points;  // uniform in the bounding box padded by 20%
  std::vector<Vec3> near_points;  // within 5 mm of a surface vertex (contact-like queries)
  MatX3d point_matrix;

  Scene() {
    const std::string path = scan_path();
    if (std::filesystem::exists(path)) {
      ReadOptions options;
      options.weld = true;  // pseudo-normals need shared vertices across texture seams
      mesh = read_mesh(path, options);
      std::printf("mesh: %s (%d vertices, %d faces, welded)\n", path.c_str(), mesh.num_vertices(),
                  mesh.num_faces());
    } else {
      mesh = generated_sphere();
      std::printf("mesh: %s is absent; using a generated UV sphere (%d faces)\n", path.c_str(),
                  mesh.num_faces());
    }
    auto t0 = std::chrono::steady_clock::now();
    const Bvh bvh(mesh);
    std::printf("Bvh build: %.2f ms (%zu nodes)\n", 1e3 * seconds_since(t0), bvh.nodes().size());
    t0 = std::chrono::steady_clock::now();
    winding = std::make_unique<WindingNumber>(mesh);
    std::printf("WindingNumber build: %.2f ms\n", 1e3 * seconds_since(t0));
    sdf = std::make_unique<SignedDistance>(mesh, SignMethod::WindingNumber);
    sdf_pseudo = std::make_unique<SignedDistance>(mesh, SignMethod::PseudoNormal);
    const AABB box = bvh.bounds();
    t0 = std::chrono::steady_clock::now();
    grid = SdfGrid(*sdf, box, 0.002, 0.01);
    const Grid3& g = grid.grid();
    std::printf("SdfGrid build (2 mm, 1 cm padding, %d x %d x %d nodes, all cores): %.2f s\n", g.nx,
                g.ny, g.nz, seconds_since(t0));
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    const Vec3 lo = box.min - 0.2 * box.extent(), ext = 1.4 * box.extent();
    points.resize(4096);
    near_points.resize(4096);
    point_matrix.resize(4096, 3);
    std::uniform_int_distribution<int> vertex(0, mesh.num_vertices() - 1);
    for (std::size_t i = 0; i < points.size(); ++i) {
      points[i] = lo + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(ext);
      point_matrix.row(Eigen::Index(i)) = points[i].transpose();
      near_points[i] = mesh.vertex(vertex(rng)) + 0.01 * (Vec3(u(rng), u(rng), u(rng)) - Vec3::Constant(0.5));
    }
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

// state.range(0): 0 = points uniform in the padded bounding box, 1 = points near the surface.
template <class Query>
void run_queries(benchmark::State& state, Query&& query) {
  const auto& points = state.range(0) == 0 ? scene().points : scene().near_points;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(query(points[i]));
    i = (i + 1) % points.size();
  }
  state.counters["queries_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(state.range(0) == 0 ? "box points" : "near-surface points");
}

void BM_ClosestPoint_Bvh(benchmark::State& state) {
  const Bvh& bvh = scene().sdf->bvh();
  run_queries(state, [&](const Vec3& p) { return bvh.closest_point(p).distance; });
}
BENCHMARK(BM_ClosestPoint_Bvh)->Arg(0)->Arg(1);

void BM_ClosestPoint_BruteForce(benchmark::State& state) {
  const Mesh& m = scene().mesh;
  run_queries(state, [&](const Vec3& p) {
    double best = std::numeric_limits<double>::infinity();
    Vec3 a, b, c;
    for (int f = 0; f < m.num_faces(); ++f) {
      m.triangle(f, a, b, c);
      best = std::min(best, closest_point_on_triangle(p, a, b, c).distance);
    }
    return best;
  });
}
BENCHMARK(BM_ClosestPoint_BruteForce)->Arg(0);  // cost independent of the points

void BM_SignedDistance_WindingSign(benchmark::State& state) {
  const SignedDistance& sdf = *scene().sdf;
  run_queries(state, [&](const Vec3& p) { return sdf(p); });
}
BENCHMARK(BM_SignedDistance_WindingSign)->Arg(0)->Arg(1);

void BM_SignedDistance_PseudoNormalSign(benchmark::State& state) {
  const SignedDistance& sdf = *scene().sdf_pseudo;
  run_queries(state, [&](const Vec3& p) { return sdf(p); });
}
BENCHMARK(BM_SignedDistance_PseudoNormalSign)->Arg(0)->Arg(1);

// The batched call on all cores, per point (wall-clock rate).
void BM_SignedDistance_BatchedAllCores(benchmark::State& state) {
  const SignedDistance& sdf = *scene().sdf;
  const MatX3d& P = scene().point_matrix;
  for (auto _ : state) benchmark::DoNotOptimize(sdf(P));
  state.counters["queries_per_s"] =
      benchmark::Counter(double(state.iterations() * P.rows()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SignedDistance_BatchedAllCores)->UseRealTime();

// The same 4096 points one by one on one thread, wall-clock: the baseline of the batched call.
void BM_SignedDistance_SerialLoop(benchmark::State& state) {
  const SignedDistance& sdf = *scene().sdf;
  const auto& points = scene().points;
  for (auto _ : state)
    for (const Vec3& p : points) benchmark::DoNotOptimize(sdf(p));
  state.counters["queries_per_s"] =
      benchmark::Counter(double(state.iterations() * points.size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SignedDistance_SerialLoop)->UseRealTime();

void BM_SdfGrid_Value(benchmark::State& state) {
  const SdfGrid& grid = scene().grid;
  run_queries(state, [&](const Vec3& p) { return grid.value(p); });
}
BENCHMARK(BM_SdfGrid_Value)->Arg(0)->Arg(1);

void BM_SdfGrid_ValueAndGradient(benchmark::State& state) {
  const SdfGrid& grid = scene().grid;
  run_queries(state, [&](const Vec3& p) {
    Vec3 g;
    const double v = grid.value_and_gradient(p, &g);
    return v + g.x();
  });
}
BENCHMARK(BM_SdfGrid_ValueAndGradient)->Arg(0)->Arg(1);

void BM_Winding_Fast(benchmark::State& state) {
  const WindingNumber& w = *scene().winding;
  run_queries(state, [&](const Vec3& p) { return w(p); });
}
BENCHMARK(BM_Winding_Fast)->Arg(0)->Arg(1);

void BM_Winding_Exact(benchmark::State& state) {
  const Mesh& m = scene().mesh;
  run_queries(state, [&](const Vec3& p) { return winding_number_exact(m, p); });
}
BENCHMARK(BM_Winding_Exact)->Arg(0);

}  // namespace

BENCHMARK_MAIN();
