// HandLayer::forward_many (blocks of hands as one matrix product) against the one-hand path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "random_model.hpp"

using namespace oakink::hand;
using oakink::hand::testing_models::random_model;

namespace {

std::vector<double> uniform(std::size_t n, double scale, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-scale, scale);
  std::vector<double> x(n);
  for (auto& v : x) v = U(rng);
  return x;
}

struct Inputs {
  std::vector<double> poses, shapes, tsls;
};

Inputs inputs(const HandLayer& L, int B, unsigned seed) {
  return {uniform(std::size_t(B) * 48, 0.7, seed), uniform(std::size_t(B) * L.num_shape(), 1.5, seed + 1),
          uniform(std::size_t(B) * 3, 0.2, seed + 2)};
}

// Largest difference of forward_many's vertices and keypoints from forward() hand by hand.
template <class T>
double max_difference_from_one_by_one(const HandLayer& L, int B, const Inputs& in, bool with_shape, bool with_tsl,
                                      int threads) {
  const int V = L.num_vertices();
  std::vector<T> verts(std::size_t(B) * V * 3, T(-7)), kps(std::size_t(B) * 63, T(-7));
  const double* sp = with_shape ? in.shapes.data() : nullptr;
  const double* tp = with_tsl ? in.tsls.data() : nullptr;
  L.forward_many(B, in.poses.data(), sp, tp, verts.data(), kps.data(), threads);
  HandOutput out = L.make_output();
  double worst = 0;
  for (int b = 0; b < B; ++b) {
    L.forward(in.poses.data() + 48 * b, sp ? sp + L.num_shape() * b : nullptr, tp ? tp + 3 * b : nullptr, out);
    for (int i = 0; i < 3 * V; ++i)
      worst = std::max(worst, std::abs(double(verts[std::size_t(b) * 3 * V + i]) - out.verts.data()[i]));
    for (int i = 0; i < 63; ++i) worst = std::max(worst, std::abs(double(kps[std::size_t(b) * 63 + i]) - out.keypoints.data()[i]));
  }
  return worst;
}

TEST(ForwardMany, Float64EqualsTheOneHandPathToRounding) {
  const HandLayer open(open_hand(Side::Right));
  const HandLayer mano(random_model(778, 3, true, false));    // MANO-sized, pose blend shapes
  const HandLayer dense(random_model(97, 4, true, true));     // every weight nonzero
  const HandLayer no_blends(random_model(60, 5, false, false));
  unsigned seed = 10;
  for (const HandLayer* L : {&open, &mano, &dense, &no_blends})
    for (int B : {1, 3, 4, 16, 37}) {  // one by one, a block of 4, a full block, blocks and a tail
      const Inputs in = inputs(*L, B, seed += 3);
      for (int variant = 0; variant < 3; ++variant) {
        const bool shape = variant != 1, tsl = variant != 2;
        const double d = max_difference_from_one_by_one<double>(*L, B, in, shape, tsl, 2);
        EXPECT_LT(d, 1e-12) << L->model().name << " B=" << B << " shape " << shape << " tsl " << tsl;
      }
    }
}

TEST(ForwardMany, Float32ErrorAgainstFloat64IsBelowAMicrometre) {
  const HandLayer mano(random_model(778, 6, true, false));
  const HandLayer open(open_hand(Side::Right));
  for (const HandLayer* L : {&mano, &open}) {
    const int B = 70;
    const Inputs in = inputs(*L, B, 40);
    const double d = max_difference_from_one_by_one<float>(*L, B, in, true, true, 0);
    EXPECT_LT(d, 1e-6) << L->model().name;
    EXPECT_GT(d, 0.0) << "float32 results equal to float64 in every bit: not computed in float32";
    std::printf("[ info     ] %s: float32 vs float64 max difference %.3g m\n", L->model().name.c_str(), d);
  }
}

TEST(ForwardMany, TheSameBitsForAnyThreadCountAndWithoutKeypointsOrVertices) {
  const HandLayer L(random_model(200, 7, true, false));
  const int B = 53, V = L.num_vertices();
  const Inputs in = inputs(L, B, 70);
  std::vector<double> v1(std::size_t(B) * V * 3), k1(std::size_t(B) * 63);
  L.forward_many(B, in.poses.data(), in.shapes.data(), in.tsls.data(), v1.data(), k1.data(), 1);
  for (int threads : {2, 3, 0}) {
    std::vector<double> v(v1.size()), k(k1.size());
    L.forward_many(B, in.poses.data(), in.shapes.data(), in.tsls.data(), v.data(), k.data(), threads);
    EXPECT_EQ(0, std::memcmp(v.data(), v1.data(), v.size() * sizeof(double))) << threads << " threads";
    EXPECT_EQ(0, std::memcmp(k.data(), k1.data(), k.size() * sizeof(double))) << threads << " threads";
  }
  std::vector<double> k(k1.size()), v(v1.size());
  L.forward_many(B, in.poses.data(), in.shapes.data(), in.tsls.data(), nullptr, k.data(), 2);  // tips still right
  EXPECT_EQ(0, std::memcmp(k.data(), k1.data(), k.size() * sizeof(double)));
  L.forward_many(B, in.poses.data(), in.shapes.data(), in.tsls.data(), v.data(), nullptr, 2);
  EXPECT_EQ(0, std::memcmp(v.data(), v1.data(), v.size() * sizeof(double)));
}

TEST(ForwardMany, RefusesANegativeBatchAndMissingPoses) {
  const HandLayer L(open_hand(Side::Right));
  std::vector<double> v(3 * L.num_vertices());
  EXPECT_THROW(L.forward_many(-1, nullptr, nullptr, nullptr, v.data(), nullptr), oakink::InvalidInputError);
  EXPECT_THROW(L.forward_many(1, nullptr, nullptr, nullptr, v.data(), nullptr), oakink::InvalidInputError);
  EXPECT_NO_THROW(L.forward_many(0, nullptr, nullptr, nullptr, v.data(), nullptr));
  EXPECT_EQ(parse_precision("float32"), Precision::Float32);
  EXPECT_EQ(std::string(precision_name(parse_precision("float64"))), "float64");
  try {
    parse_precision("half");
    FAIL() << "'half' accepted";
  } catch (const oakink::InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("float64, float32"), std::string::npos) << e.what();
  }
}

}  // namespace
