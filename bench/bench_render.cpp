// The software rasteriser: a 16k-face sphere at 512 x 512 (colour with supersampling, depth,
// silhouette). Was a timed test; speed belongs here (tests assert no times).
//   build/bench/bench_render
#include <benchmark/benchmark.h>

#include "../tests/geom/shapes.hpp"
#include "oakink/render/camera.hpp"
#include "oakink/render/raster.hpp"

using namespace oakink;
using namespace oakink::render;

namespace {

struct SphereScene {
  geom::Mesh sphere = geom::shapes::make_uv_sphere(geom::Vec3::Zero(), 0.1, 64, 128);
  Camera cam = orbit_camera(intrinsics_from_fov(512, 512, 30), bounding_sphere({&sphere}), 30, 20);
  Scene scene;
  SphereScene() { scene.add(sphere); }
};

void BM_RenderColour16kFaces512(benchmark::State& state) {
  const SphereScene s;
  for (auto _ : state) {
    Image img = render::render(s.scene, s.cam);
    benchmark::DoNotOptimize(img.data.data());
  }
  state.counters["faces"] = double(s.sphere.num_faces());
}
BENCHMARK(BM_RenderColour16kFaces512)->Unit(benchmark::kMillisecond);

void BM_RenderDepth16kFaces512(benchmark::State& state) {
  const SphereScene s;
  for (auto _ : state) {
    auto depth = render_depth(s.scene, s.cam);
    benchmark::DoNotOptimize(depth.z.data());
  }
}
BENCHMARK(BM_RenderDepth16kFaces512)->Unit(benchmark::kMillisecond);

void BM_RenderMask16kFaces512(benchmark::State& state) {
  const SphereScene s;
  for (auto _ : state) {
    auto mask = render_mask(s.scene, s.cam);
    benchmark::DoNotOptimize(mask.data.data());
  }
}
BENCHMARK(BM_RenderMask16kFaces512)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
