// Grid and point algorithms of the geometry module: marching cubes, voxelisation,
// make_watertight, Poisson-disk sampling.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "oakink/geom/marching_cubes.hpp"

using namespace oakink::geom;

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
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
