// Grid and point algorithms of the geometry module: marching cubes, voxelisation,
// make_watertight, Poisson-disk sampling, reading a scan. Wall-clock times (the algorithms use all cores).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "oakink/geom/io.hpp"
#include "oakink/geom/marching_cubes.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/geom/voxelize.hpp"
#include "oakink/geom/watertight.hpp"

using namespace oakink::geom;
namespace fs = std::filesystem;

namespace {

// Sphere (shape 0) or torus (shape 1) signed distance on an n^3 grid over [-1, 1]^3.
Grid3 analytic_grid(int n, int shape) {
  Grid3 g;
  g.origin = Vec3::Constant(-1);
  g.pitch = 2.0 / (n - 1);
  g.nx = g.ny = g.nz = n;
  g.values.resize(std::size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vec3 p = g.point(i, j, k);
        g.values[g.index(i, j, k)] = shape == 0 ? p.norm() - 0.7
                                                : std::hypot(std::hypot(p.x(), p.y()) - 0.55, p.z()) - 0.25;
      }
  return g;
}

// A YCB scan from ../shared/data/ycb (or $OAKINK_SHARED_DATA/ycb), welded at seams.
std::optional<Mesh> ycb(const std::string& file) {
  fs::path dir = fs::path(OAKINK_SOURCE_DIR) / ".." / "shared" / "data";
  if (const char* env = std::getenv("OAKINK_SHARED_DATA")) dir = env;
  const fs::path p = dir / "ycb" / file;
  if (!fs::exists(p)) return std::nullopt;
  ReadOptions options;
  options.weld = true;
  return read_mesh(p.string(), options);
}

const char* kScans[] = {"011_banana.obj", "035_power_drill.obj"};

void BM_MarchingCubes(benchmark::State& state) {
  const Grid3 g = analytic_grid(int(state.range(0)), int(state.range(1)));
  std::int64_t faces = 0;
  for (auto _ : state) {
    Mesh m = marching_cubes(g);
    faces = m.num_faces();
    benchmark::DoNotOptimize(m.V.data());
  }
  state.counters["faces"] = double(faces);
  state.SetLabel(state.range(1) == 0 ? "sphere" : "torus");
}
BENCHMARK(BM_MarchingCubes)->Args({128, 0})->Args({128, 1})->Args({256, 0})->Args({256, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Reading a YCB scan (OBJ text, 7,866 vertices for the banana): was a timed test.
void BM_ReadYcbObj(benchmark::State& state) {
  fs::path dir = fs::path(OAKINK_SOURCE_DIR) / ".." / "shared" / "data";
  if (const char* env = std::getenv("OAKINK_SHARED_DATA")) dir = env;
  const fs::path p = dir / "ycb" / kScans[state.range(0)];
  if (!fs::exists(p)) {
    state.SkipWithError("shared data absent: ../shared/data/ycb");
    return;
  }
  for (auto _ : state) {
    Mesh m = read_mesh(p.string());
    benchmark::DoNotOptimize(m.V.data());
  }
  state.SetLabel(kScans[state.range(0)]);
}
BENCHMARK(BM_ReadYcbObj)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_VoxelizeYcb128(benchmark::State& state) {
  const auto mesh = ycb(kScans[state.range(0)]);
  if (!mesh) {
    state.SkipWithError("shared data absent: ../shared/data/ycb");
    return;
  }
  std::size_t count = 0;
  for (auto _ : state) {
    VoxelGrid g = voxelize_solid_resolution(*mesh, 128);
    count = g.count();
    benchmark::DoNotOptimize(g.occupied.data());
  }
  state.counters["occupied"] = double(count);
  state.SetLabel(kScans[state.range(0)]);
}
BENCHMARK(BM_VoxelizeYcb128)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MakeWatertightYcb(benchmark::State& state) {
  const auto mesh = ycb(kScans[state.range(0)]);
  if (!mesh) {
    state.SkipWithError("shared data absent: ../shared/data/ycb");
    return;
  }
  WatertightReport report;
  for (auto _ : state) {
    Mesh m = make_watertight(*mesh, {}, &report);
    benchmark::DoNotOptimize(m.V.data());
  }
  state.counters["grid_nodes"] = double(report.nx) * report.ny * report.nz;
  state.counters["faces"] = report.faces;
  state.SetLabel(kScans[state.range(0)]);
}
BENCHMARK(BM_MakeWatertightYcb)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

void BM_PoissonDisk5000(benchmark::State& state) {
  const auto mesh = ycb(kScans[0]);
  if (!mesh) {
    state.SkipWithError("shared data absent: ../shared/data/ycb");
    return;
  }
  for (auto _ : state) {
    SurfaceSamples s = sample_poisson_disk(*mesh, 5000, 0);
    benchmark::DoNotOptimize(s.points.data());
  }
  state.SetLabel(kScans[0]);
}
BENCHMARK(BM_PoissonDisk5000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_IcpPointToPlane(benchmark::State& state) {
  const auto mesh = ycb(kScans[0]);
  if (!mesh) {
    state.SkipWithError("shared data absent: ../shared/data/ycb");
    return;
  }
  const SurfaceSamples t = sample_poisson_disk(*mesh, 5000, 1);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.05, Vec3(0, 0.6, 0.8)).toRotationMatrix();
  const MatX3d source = ((t.points.rowwise() - Vec3(0.002, 0, 0.001).transpose()) * R).eval();
  IcpOptions options;
  options.method = IcpMethod::PointToPlane;
  int iterations = 0;
  for (auto _ : state) {
    IcpResult r = icp(source, t.points, options, &t.normals);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.R.data());
  }
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_IcpPointToPlane)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
