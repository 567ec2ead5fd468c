// Hand layer speed: forward pass per hand at batch 1 and batch 1024, with and without
// Jacobians, the many-hands path (forward_many, float64 and float32), the backward pass (reverse pass vs Jacobian contraction), on one core and on two threads; for the open hand (no pose blend shapes,
// ~1.75k vertices) and a MANO-sized model (778 vertices, dense posedirs, 10 shape
// components, sparse skinning like MANO's). Reference: manotorch's forward pass takes
// about 550 us per hand on this machine (FACTS.md section 4).
// Reading the output: BM_ForwardOne's Time is the time per hand; BM_ForwardBatch's Time is
// per batch of 1024 (wall clock), its items_per_second hands per second (1e6 / that = us
// per hand).
//   build-*/bench/bench_hand --benchmark_min_time=0.2 --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <random>

#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"

using namespace oakink::hand;

namespace {

// MANO-sized synthetic model: 778 vertices, 1538 faces, dense pose blend shapes, each
// vertex weighted on its bone and the parent bone (plus a third on a quarter of them).
HandModel mano_sized() {
  const int V = 778;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-1, 1), U01(0.05, 1);
  HandModel m;
  m.name = "mano-sized-synthetic";
  m.parents = {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14};
  m.v_template.resize(V, 3);
  for (int i = 0; i < 3 * V; ++i) m.v_template.data()[i] = 0.08 * U(rng);
  m.shapedirs.resize(3 * V, 10);
  for (int i = 0; i < 30 * V; ++i) m.shapedirs.data()[i] = 0.005 * U(rng);
  m.posedirs.resize(3 * V, 135);
  for (int i = 0; i < 405 * V; ++i) m.posedirs.data()[i] = 0.003 * U(rng);
  m.J_regressor = RowMatXd::Zero(16, V);
  for (int j = 0; j < 16; ++j) {
    for (int k = 0; k < 20; ++k) m.J_regressor(j, (j * 47 + k * 13) % V) = 0.05;
  }
  m.weights = RowMatXd::Zero(V, 16);
  for (int v = 0; v < V; ++v) {
    const int j = 1 + v % 15;
    m.weights(v, j) = U01(rng);
    m.weights(v, m.parents[j]) = U01(rng);
    if (v % 4 == 0) m.weights(v, (j + 1) % 16) += U01(rng);
    m.weights.row(v) /= m.weights.row(v).sum();
  }
  m.faces.resize(1538, 3);
  for (int f = 0; f < 1538; ++f) m.faces.row(f) << f % V, (f + 1) % V, (f + 2) % V;
  return m;
}

const HandLayer& layer(int which) {
  static const HandLayer open(open_hand(Side::Right));
  static const HandLayer mano(mano_sized());
  return which == 0 ? open : mano;
}

std::vector<double> random_params(int B, int n, double scale, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-scale, scale);
  std::vector<double> x(std::size_t(B) * n);
  for (auto& v : x) v = U(rng);
  return x;
}

// args: model (0 open, 1 MANO-sized), jacobians (0/1)
void BM_ForwardOne(benchmark::State& state) {
  const HandLayer& l = layer(int(state.range(0)));
  const bool jac = state.range(1) != 0;
  const auto pose = random_params(1, 48, 0.6, 2), shape = random_params(1, 10, 1.0, 3), tsl = random_params(1, 3, 0.1, 4);
  HandOutput out = l.make_output(jac);
  for (auto _ : state) {
    l.forward(pose.data(), shape.data(), tsl.data(), out, {jac});
    benchmark::DoNotOptimize(out.verts.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::string(state.range(0) == 0 ? "open hand " : "MANO-sized ") + std::to_string(l.num_vertices()) + " verts" +
                 (jac ? ", Jacobians" : ""));
}
BENCHMARK(BM_ForwardOne)->ArgsProduct({{0, 1}, {0, 1}})->ArgNames({"model", "jac"})->Unit(benchmark::kMicrosecond);

// The backward pass of one hand: the reverse pass (HandLayer::vjp) vs forming the Jacobians and
// contracting them (what a vjp costs without it), both after a forward pass. args: model, reverse (0/1)
void BM_BackwardOne(benchmark::State& state) {
  const HandLayer& l = layer(int(state.range(0)));
  const bool reverse = state.range(1) != 0;
  const auto pose = random_params(1, 48, 0.6, 2), shape = random_params(1, 10, 1.0, 3), tsl = random_params(1, 3, 0.1, 4);
  const auto gv = random_params(1, 3 * l.num_vertices(), 1.0, 8), gk = random_params(1, 63, 1.0, 9);
  HandOutput out = l.make_output(!reverse);
  Eigen::RowVectorXd grad(l.num_params());
  for (auto _ : state) {
    if (reverse) {
      l.forward(pose.data(), shape.data(), tsl.data(), out);
      l.vjp(pose.data(), out, gv.data(), gk.data(), grad.data());
    } else {
      l.forward(pose.data(), shape.data(), tsl.data(), out, {true});
      grad.noalias() = Eigen::Map<const Eigen::RowVectorXd>(gv.data(), gv.size()) * out.d_verts;
      grad.noalias() += Eigen::Map<const Eigen::RowVectorXd>(gk.data(), 63) * out.d_keypoints;
    }
    benchmark::DoNotOptimize(grad.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::string(state.range(0) == 0 ? "open hand" : "MANO-sized") +
                 (reverse ? ", forward + reverse pass" : ", forward with Jacobians + contraction"));
}
BENCHMARK(BM_BackwardOne)->ArgsProduct({{0, 1}, {0, 1}})->ArgNames({"model", "reverse"})->Unit(benchmark::kMicrosecond);

// args: model, jacobians, threads; batch of 1024 hands.
void BM_ForwardBatch(benchmark::State& state) {
  const HandLayer& l = layer(int(state.range(0)));
  const bool jac = state.range(1) != 0;
  const int threads = int(state.range(2));
  const int B = 1024;
  const auto poses = random_params(B, 48, 0.6, 5), shapes = random_params(B, 10, 1.0, 6), tsls = random_params(B, 3, 0.1, 7);
  std::vector<HandOutput> outs;
  l.forward_batch(B, poses.data(), shapes.data(), tsls.data(), outs, {jac, threads});  // allocate once
  for (auto _ : state) {
    l.forward_batch(B, poses.data(), shapes.data(), tsls.data(), outs, {jac, threads});
    benchmark::DoNotOptimize(outs.data());
  }
  state.SetItemsProcessed(state.iterations() * B);  // items_per_second = hands per second
  state.SetLabel(std::string(state.range(0) == 0 ? "open hand" : "MANO-sized") + ", batch 1024, " +
                 std::to_string(threads) + " thread" + (threads > 1 ? "s" : "") + (jac ? ", Jacobians" : ""));
}
BENCHMARK(BM_ForwardBatch)
    ->ArgsProduct({{0, 1}, {0, 1}, {1, 2}})
    ->ArgNames({"model", "jac", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// HandLayer::forward_many (blocks of 16 hands as one matrix product, the hands as SIMD lanes)
// into one output array. args: model, precision (0 float64, 1 float32), batch, threads.
// Time is per batch; items_per_second hands per second.
template <class T>
void forward_many(benchmark::State& state, const HandLayer& l, int B, int threads) {
  const auto poses = random_params(B, 48, 0.6, 5), shapes = random_params(B, 10, 1.0, 6), tsls = random_params(B, 3, 0.1, 7);
  std::vector<T> verts(std::size_t(B) * l.num_vertices() * 3), kps(std::size_t(B) * 63);
  for (auto _ : state) {
    l.forward_many(B, poses.data(), shapes.data(), tsls.data(), verts.data(), kps.data(), threads);
    benchmark::DoNotOptimize(verts.data());
    benchmark::ClobberMemory();
  }
}
void BM_ForwardMany(benchmark::State& state) {
  const HandLayer& l = layer(int(state.range(0)));
  const bool f32 = state.range(1) != 0;
  const int B = int(state.range(2)), threads = int(state.range(3));
  if (f32)
    forward_many<float>(state, l, B, threads);
  else
    forward_many<double>(state, l, B, threads);
  state.SetItemsProcessed(state.iterations() * B);
  state.SetLabel(std::string(state.range(0) == 0 ? "open hand" : "MANO-sized") + ", " + (f32 ? "float32" : "float64") +
                 ", batch " + std::to_string(B) + ", " + std::to_string(threads) + " thread" + (threads > 1 ? "s" : ""));
}
BENCHMARK(BM_ForwardMany)
    ->ArgsProduct({{0, 1}, {0, 1}, {1, 1024}, {1, 2}})
    ->ArgNames({"model", "f32", "batch", "threads"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
