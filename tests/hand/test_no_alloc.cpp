// The layer's hot path allocates nothing: malloc is wrapped for this test program (glibc's
// __libc_malloc does the work) and counted while a forward pass runs on reused buffers.
// Eigen and operator new both allocate through malloc, so every heap allocation is seen.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <random>

#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/regions.hpp"

// Not under AddressSanitizer: it replaces malloc itself, and a second definition here ran
// before ASan had set up (a segfault in test discovery, found by scripts/sanitize.sh).
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
extern "C" void* __libc_malloc(std::size_t size);
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace
extern "C" void* malloc(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#define OAKINK_COUNTS_MALLOC 1
#endif

using namespace oakink::hand;

#ifdef OAKINK_COUNTS_MALLOC
namespace {
// Allocations made by f().
template <class F>
long count_allocations(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

// A model with pose blend shapes and a full shape space (the open hand has no posedirs).
HandModel with_pose_blends(HandModel m) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1e-3, 1e-3);
  for (Eigen::Index i = 0; i < m.posedirs.size(); ++i) m.posedirs.data()[i] = U(rng);
  return m;
}
}  // namespace

TEST(HandLayerNoAlloc, CounterSeesAllocations) {
  // The counter works: a vector and an Eigen matrix are both seen.
  const long n = count_allocations([] {
    std::vector<double> v(100);
    RowMatXd M(10, 10);
    M.setZero();
    v[1] = M(1, 1);
    EXPECT_EQ(v[1], 0.0);
  });
  EXPECT_GE(n, 2);
}

TEST(HandLayerNoAlloc, ForwardWithAndWithoutJacobiansAllocatesNothing) {
  for (const HandModel& m : {open_hand(Side::Right), with_pose_blends(open_hand(Side::Left))}) {
    const HandLayer layer(m);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> U(-0.8, 0.8);
    std::vector<double> pose(48), shape(10), tsl(3), anchors(3 * kNumAnchors);
    for (auto* v : {&pose, &shape, &tsl})
      for (double& x : *v) x = U(rng);
    for (bool jac : {false, true}) {
      HandOutput out = layer.make_output(jac);
      layer.forward(pose.data(), shape.data(), tsl.data(), out, {jac});  // warm (buffers exist already)
      const long n = count_allocations([&] {
        for (int t = 0; t < 3; ++t) {
          pose[5] += 0.01;
          layer.forward(pose.data(), shape.data(), tsl.data(), out, {jac});
          anchor_positions(m, out.verts.data(), anchors.data());
        }
      });
      EXPECT_EQ(n, 0) << m.name << (jac ? " with" : " without") << " Jacobians";
      EXPECT_TRUE(out.verts.allFinite());
    }
  }
}

TEST(HandLayerNoAlloc, BatchReusesItsOutputs) {
  const HandLayer layer(open_hand(Side::Right));
  const int B = 8;
  std::vector<double> poses(B * 48, 0.1), shapes(B * 10, 0.2), tsls(B * 3, 0.0);
  std::vector<HandOutput> outs;
  layer.forward_batch(B, poses.data(), shapes.data(), tsls.data(), outs, {true, 1});
  const long n = count_allocations([&] { layer.forward_batch(B, poses.data(), shapes.data(), tsls.data(), outs, {true, 1}); });
  EXPECT_EQ(n, 0);
}
#else
TEST(HandLayerNoAlloc, NeedsGlibcMallocWithoutAddressSanitizer) {
  GTEST_SKIP() << "malloc cannot be counted here (not glibc, or built with AddressSanitizer, which owns malloc)";
}
#endif
