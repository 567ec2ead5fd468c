// DeepSDF measurements (issue 6, part 1), on the procedural object library:
//   build/bench/bench_learn --benchmark_filter=Category   train the default size on one
//       category (8 mugs: 7 for training, 1 held out and auto-decoded), Chamfer distance of
//       the reconstructions, time of a 10-shape interpolation path (uncached and cached)
//   build/bench/bench_learn --benchmark_filter=ReferenceStep   one training step at the
//       reference size (8 x 512, code 256, 16,384 samples; FACTS.md: ~7 s in PyTorch here)
//   build/bench/bench_learn --benchmark_filter=Decode   the default decoder's inference
//       throughput (points per second and GFLOP/s) on 1 and 2 threads, random weights
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "oakink/geom/checks.hpp"
#include "oakink/learn/learn.hpp"
#include "oakink/oak/library.hpp"

namespace fs = std::filesystem;
namespace learn = oakink::learn;
namespace oak = oakink::oak;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_CategoryDeepSdf(benchmark::State& state) {
  const std::string category = "mug";
  const int threads = int(state.range(0));
  constexpr int kObjects = 8, kTrain = 7;
  std::vector<oak::Object> objects;
  for (int i = 0; i < kObjects; ++i) objects.push_back(oak::generate_object(category, oak::instance_seed(0, category, i)));
  std::vector<const oakink::geom::Mesh*> meshes;
  for (const auto& o : objects) meshes.push_back(&o.mesh);
  // The held-out object shares the category frame (OakInk normalises the whole category).
  const learn::Normalization norm = learn::category_normalization(meshes);

  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    std::vector<learn::SdfSamples> samples;
    learn::SampleOptions so;
    so.count = 250000;
    for (int i = 0; i < kObjects; ++i) {
      so.seed = std::uint64_t(i);
      samples.push_back(learn::sample_sdf(objects[std::size_t(i)].mesh, norm, so, objects[std::size_t(i)].id));
    }
    const double sample_s = seconds_since(t0);
    const learn::SdfSamples held_out = samples.back();
    samples.pop_back();

    learn::DeepSdf model(learn::DecoderOptions{}, 1);
    learn::TrainOptions to;
    to.threads = threads;
    to.progress = true;
    const learn::TrainReport tr = model.train(samples, norm, to);

    t0 = std::chrono::steady_clock::now();
    double cd_sum = 0, cd_max = 0;
    int same_topology = 0;
    learn::ReconstructOptions ro;  // default resolution
    ro.threads = threads;
    for (int i = 0; i < kTrain; ++i) {
      const oakink::geom::Mesh rec = learn::reconstruct_mesh(model, model.code(i), ro);
      const double cd = rec.empty() ? 1e9 : learn::chamfer_distance(rec, objects[std::size_t(i)].mesh).chamfer_mm;
      // Chamfer hides a thin part (the handle) coming loose: compare the component counts too.
      if (oakink::geom::check_topology(rec).components == oakink::geom::check_topology(objects[std::size_t(i)].mesh).components)
        ++same_topology;
      cd_sum += cd;
      cd_max = std::max(cd_max, cd);
    }
    const double recon_s = seconds_since(t0) / kTrain;

    learn::FitOptions fo;
    fo.threads = threads;
    learn::FitReport fr;
    const std::vector<float> code = model.fit_code(held_out, fo, &fr);
    const oakink::geom::Mesh rec = learn::reconstruct_mesh(model, code, ro);
    const double cd_held = rec.empty() ? 1e9 : learn::chamfer_distance(rec, objects.back().mesh).chamfer_mm;

    const std::string cache = (fs::temp_directory_path() / ("oakink_bench_learn_" + std::to_string(::getpid()))).string();
    fs::remove_all(cache);
    learn::PathOptions po;
    po.cache_dir = cache;
    po.reconstruct.threads = threads;
    t0 = std::chrono::steady_clock::now();
    const learn::ShapePath path = learn::interpolation_path(model, model.code(0), model.code(1), po);
    const double path_s = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    const learn::ShapePath cached = learn::interpolation_path(model, model.code(0), model.code(1), po);
    const double cached_s = seconds_since(t0);
    fs::remove_all(cache);

    state.counters["threads"] = threads;
    state.counters["parameters"] = double(model.num_parameters());
    state.counters["sample_s"] = sample_s;
    state.counters["train_s"] = tr.seconds;
    state.counters["final_loss"] = tr.final_loss;
    state.counters["final_l1"] = tr.final_l1;
    state.counters["chamfer_mean_mm"] = cd_sum / kTrain;
    state.counters["chamfer_max_mm"] = cd_max;
    state.counters["reconstruct_s"] = recon_s;
    state.counters["same_components"] = same_topology;
    state.counters["heldout_fit_s"] = fr.seconds;
    state.counters["heldout_chamfer_mm"] = cd_held;
    state.counters["path10_s"] = path_s;
    state.counters["path10_cached_s"] = cached_s;
    state.counters["path_cache_hit"] = cached.from_cache ? 1 : 0;
    state.SetLabel(tr.summary() + "; path of " + std::to_string(path.meshes.size()) + " shapes");
  }
}
BENCHMARK(BM_CategoryDeepSdf)->Arg(2)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_ReferenceStep(benchmark::State& state) {
  const int threads = int(state.range(0));
  const oak::Object mug = oak::generate_object("mug", oak::instance_seed(0, "mug", 0));
  const oakink::geom::Mesh& mesh = mug.mesh;
  const learn::Normalization norm = learn::category_normalization({&mesh});
  learn::SampleOptions so;
  so.count = 50000;
  const std::vector<learn::SdfSamples> samples = {learn::sample_sdf(mesh, norm, so, "mug")};
  for (auto _ : state) {
    learn::DeepSdf model(learn::DecoderOptions::reference(), 1);
    learn::TrainOptions to;
    to.steps = 1;
    to.samples_per_shape = 16384;
    to.threads = threads;
    to.progress = false;
    const learn::TrainReport r = model.train(samples, norm, to);
    state.counters["step_s"] = r.seconds;
  }
  state.counters["threads"] = threads;
}
BENCHMARK(BM_ReferenceStep)->Arg(2)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// Inference of the default decoder (6 x 128, code 32) on 50,000 points in [-1, 1]^3: what a
// path shape's coarse-to-fine grid decodes at resolution 48. Random weights: the time does not
// depend on their values.
void BM_Decode(benchmark::State& state) {
  const int threads = int(state.range(0));
  const learn::DecoderOptions opt;
  const learn::DeepSdf model(opt, 1);
  constexpr int kPoints = 50000;
  std::vector<float> points(3 * kPoints), code(std::size_t(opt.code_size), 0.01f);
  std::uint32_t x = 1;
  for (float& p : points) {
    x = x * 1664525u + 1013904223u;
    p = float(x >> 8) / float(1u << 24) * 2.f - 1.f;
  }
  for (auto _ : state) benchmark::DoNotOptimize(model.decode(code, points, threads));
  // Multiply-adds of the hidden layers and the output (the latent skip included).
  const double in0 = opt.code_size + 3, skip_out = opt.width - in0;
  const double macs = in0 * opt.width + (opt.depth - 2) * double(opt.width) * opt.width +
                      skip_out * opt.width + double(opt.width) * 1;
  state.counters["points_per_s"] = benchmark::Counter(double(kPoints), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GFLOP_per_s"] =
      benchmark::Counter(2.0 * macs * kPoints * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = threads;
}
BENCHMARK(BM_Decode)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
