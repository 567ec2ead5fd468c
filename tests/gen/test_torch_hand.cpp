// The differentiable libtorch hand layer against the Eigen one (hand::HandLayer, double, with
// its own analytic Jacobians, themselves checked against finite differences in
// tests/hand/test_layer.cpp): vertices and joints, the autograd gradient against that
// Jacobian and against central differences of the torch layer itself.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "oakink/core/errors.hpp"
#include "oakink/gen/torch_hand.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"

namespace oakink::gen {
namespace {

const std::vector<int> kManoParents{-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14};

// A small random model with MANO's structure and non-zero pose blend shapes (the open hand has
// none, so this is what exercises the posedirs path), like tests/hand/test_layer.cpp's.
hand::HandModel random_model(int V, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0), U01(0.05, 1.0);
  std::uniform_int_distribution<int> pickv(0, V - 1), pickj(0, 15);
  hand::HandModel m;
  m.name = "random-" + std::to_string(V);
  m.parents = kManoParents;
  m.v_template.resize(V, 3);
  for (int i = 0; i < V * 3; ++i) m.v_template.data()[i] = 0.08 * U(rng);
  m.shapedirs.resize(3 * V, 10);
  for (int i = 0; i < 3 * V * 10; ++i) m.shapedirs.data()[i] = 0.005 * U(rng);
  m.posedirs.resize(3 * V, 135);
  for (int i = 0; i < 3 * V * 135; ++i) m.posedirs.data()[i] = 0.004 * U(rng);
  m.J_regressor = hand::RowMatXd::Zero(16, V);
  for (int j = 0; j < 16; ++j) {
    for (int n = 0; n < 6; ++n) m.J_regressor(j, pickv(rng)) += U01(rng);
    m.J_regressor.row(j) /= m.J_regressor.row(j).sum();
  }
  m.weights = hand::RowMatXd::Zero(V, 16);
  for (int v = 0; v < V; ++v) {
    const int j = pickj(rng);
    m.weights(v, j) = U01(rng);
    if (kManoParents[j] >= 0) m.weights(v, kManoParents[j]) = U01(rng);
    m.weights(v, pickj(rng)) += 0.3 * U01(rng);
    m.weights.row(v) /= m.weights.row(v).sum();
  }
  m.faces.resize(V, 3);
  for (int f = 0; f < V; ++f) m.faces.row(f) << f, (f + 1) % V, (f + 2) % V;
  m.hands_components = hand::RowMatXd::Identity(45, 45);
  m.hands_mean = Eigen::VectorXd::Zero(45);
  m.tip_vertex_ids = {V - 1, V - 2, V - 3, V - 4, V - 5};
  return m;
}

struct Batch {
  RowMatXd pose, shape, transl;
};

// Random poses (0.6 rad per component; with B >= 3, hand 0 at exactly zero rotation, for the
// Taylor branch of Rodrigues' formula, and one joint of hand 1 below its switch), shapes
// (+-2), translations (+-0.2 m).
Batch random_batch(int B, int S, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Batch b{RowMatXd(B, 48), RowMatXd(B, S), RowMatXd(B, 3)};
  for (int i = 0; i < B * 48; ++i) b.pose.data()[i] = 0.6 * U(rng);
  for (int i = 0; i < B * S; ++i) b.shape.data()[i] = 2.0 * U(rng);
  for (int i = 0; i < B * 3; ++i) b.transl.data()[i] = 0.2 * U(rng);
  if (B >= 3) {
    b.pose.row(0).setZero();
    b.pose.row(1).segment<3>(3) << 0.03, -0.02, 0.05;  // |r|^2 = 0.0038 < 0.01
  }
  return b;
}

// Largest |torch - Eigen| over vertices and joints (m).
double max_forward_error(const hand::HandModel& model, const Batch& in) {
  const TorchHandLayer torch_layer(model);
  const hand::HandLayer layer(model);
  const TorchHandOutput out = torch_layer.forward(in.pose, in.shape, in.transl);
  const int V = model.num_vertices();
  EXPECT_EQ(out.verts.rows(), in.pose.rows());
  EXPECT_EQ(out.verts.cols(), 3 * V);
  EXPECT_EQ(out.joints.cols(), 48);
  double err = 0;
  hand::HandOutput ref = layer.make_output();
  for (Eigen::Index b = 0; b < in.pose.rows(); ++b) {
    layer.forward(in.pose.row(b).data(), in.shape.row(b).data(), in.transl.row(b).data(), ref);
    for (int v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) err = std::max(err, std::abs(out.verts(b, 3 * v + c) - ref.verts(v, c)));
    for (int j = 0; j < 16; ++j)
      for (int c = 0; c < 3; ++c) err = std::max(err, std::abs(out.joints(b, 3 * j + c) - ref.joints(j, c)));
  }
  return err;
}

TEST(TorchHand, MatchesTheEigenLayerOnTheOpenHand) {
  const hand::HandModel model = hand::open_hand();
  ASSERT_EQ(model.num_vertices(), 1754);
  const TorchHandLayer layer(model);
  EXPECT_EQ(layer.num_vertices(), 1754);
  EXPECT_EQ(layer.num_shape(), 10);
  // float32 inside: a 0.2 m coordinate carries ~1e-8 m of rounding per operation.
  EXPECT_LT(max_forward_error(model, random_batch(5, 10, 1)), 1e-5);
}

TEST(TorchHand, MatchesTheEigenLayerWithPoseBlendShapes) {
  const hand::HandModel model = random_model(60, 7);
  EXPECT_LT(max_forward_error(model, random_batch(6, 10, 2)), 1e-5);
  // The comparison is sensitive: dropping the pose blend shapes moves the vertices by mm.
  hand::HandModel no_blends = model;
  no_blends.posedirs.setZero();
  const Batch in = random_batch(3, 10, 3);
  const TorchHandOutput a = TorchHandLayer(model).forward(in.pose, in.shape, in.transl);
  const TorchHandOutput b = TorchHandLayer(no_blends).forward(in.pose, in.shape, in.transl);
  EXPECT_GT((a.verts - b.verts).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(TorchHand, MissingShapeAndTranslationAreZeros) {
  const hand::HandModel model = random_model(40, 11);
  const TorchHandLayer layer(model);
  const Batch in = random_batch(2, 10, 4);
  const TorchHandOutput full = layer.forward(in.pose, RowMatXd::Zero(2, 10), RowMatXd::Zero(2, 3));
  const TorchHandOutput bare = layer.forward(in.pose, RowMatXd(), RowMatXd());
  EXPECT_EQ((full.verts - bare.verts).cwiseAbs().maxCoeff(), 0.0);
  // Fewer shape columns: the rest are zeros.
  RowMatXd three = in.shape.leftCols(3), padded = RowMatXd::Zero(2, 10);
  padded.leftCols(3) = three;
  const TorchHandOutput a = layer.forward(in.pose, three, in.transl), b = layer.forward(in.pose, padded, in.transl);
  EXPECT_EQ((a.verts - b.verts).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT((a.verts - bare.verts).cwiseAbs().maxCoeff(), 1e-3);
}

// sum_i seed_i dverts_i/dparams from the Eigen layer's analytic Jacobian, per hand.
RowMatXd eigen_gradient(const hand::HandLayer& layer, const Batch& in, const RowMatXd& seed) {
  const int S = layer.num_shape();
  RowMatXd g(in.pose.rows(), 51 + S);
  hand::HandOutput out = layer.make_output(true);
  for (Eigen::Index b = 0; b < in.pose.rows(); ++b) {
    layer.forward(in.pose.row(b).data(), in.shape.row(b).data(), in.transl.row(b).data(), out, {.jacobians = true});
    g.row(b) = seed.row(b) * out.d_verts;  // columns [pose 48 | shape S | tsl 3]
  }
  return g;
}

void expect_gradient_matches(const hand::HandModel& model, unsigned seed_value) {
  const hand::HandLayer eigen_layer(model);
  const TorchHandLayer layer(model);
  const int V = model.num_vertices(), S = model.num_shape(), B = 3;
  const Batch in = random_batch(B, S, seed_value);
  std::mt19937 rng(seed_value + 100);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  RowMatXd seed(B, 3 * V);
  for (Eigen::Index i = 0; i < seed.size(); ++i) seed.data()[i] = U(rng);
  const TorchHandGradient g = layer.gradient(in.pose, in.shape, in.transl, seed);
  ASSERT_EQ(g.pose.rows(), B);
  ASSERT_EQ(g.pose.cols(), 48);
  ASSERT_EQ(g.shape.cols(), S);
  ASSERT_EQ(g.transl.cols(), 3);
  const RowMatXd ref = eigen_gradient(eigen_layer, in, seed);
  RowMatXd got(B, 51 + S);
  got << g.pose, g.shape, g.transl;
  const double scale = ref.cwiseAbs().maxCoeff();
  const double err = (got - ref).cwiseAbs().maxCoeff();
  EXPECT_GT(scale, 0.1);
  // float32 accumulation over 3 V terms: relative errors of order 1e-6.
  EXPECT_LT(err, 1e-4 * scale) << model.name << ": max error " << err << ", max |gradient| " << scale;
}

TEST(TorchHand, AutogradMatchesTheEigenJacobianOnTheOpenHand) { expect_gradient_matches(hand::open_hand(), 21); }

TEST(TorchHand, AutogradMatchesTheEigenJacobianWithPoseBlendShapes) {
  expect_gradient_matches(random_model(60, 9), 22);
}

TEST(TorchHand, AutogradMatchesFiniteDifferencesOfTheTorchLayer) {
  // Independent of the Eigen layer: central differences of <seed, verts> through the torch
  // forward itself (float32, so a large step; truncation ~ h^2, rounding ~ 1e-7 / h).
  const hand::HandModel model = random_model(30, 5);
  const TorchHandLayer layer(model);
  const Batch in = random_batch(1, 10, 6);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  RowMatXd seed(1, 90);
  for (Eigen::Index i = 0; i < seed.size(); ++i) seed.data()[i] = U(rng);
  const TorchHandGradient g = layer.gradient(in.pose, in.shape, in.transl, seed);
  auto f = [&](const Batch& x) { return (layer.forward(x.pose, x.shape, x.transl).verts.cwiseProduct(seed)).sum(); };
  // Observed |numeric - autograd| <= 2e-5; allowed 2e-4 + 1e-3 |numeric| per entry (the shape
  // entries are ~0.05, the pose and translation ones up to ~3).
  const double h = 1e-3;
  double smallest = INFINITY;
  auto check = [&](RowMatXd Batch::*field, int col, double analytic, const char* what) {
    Batch p = in, m = in;
    (p.*field)(0, col) += h;
    (m.*field)(0, col) -= h;
    const double numeric = (f(p) - f(m)) / (2 * h);
    smallest = std::min(smallest, std::abs(numeric));
    EXPECT_NEAR(analytic, numeric, 2e-4 + 1e-3 * std::abs(numeric)) << what << " " << col;
  };
  for (int c : {0, 1, 2, 4, 13, 20, 33, 47}) check(&Batch::pose, c, g.pose(0, c), "pose");
  for (int c : {0, 5, 9}) check(&Batch::shape, c, g.shape(0, c), "shape");
  for (int c = 0; c < 3; ++c) check(&Batch::transl, c, g.transl(0, c), "transl");
  EXPECT_GT(smallest, 5e-3);  // every checked entry is well above the tolerance's floor
  // The translation gradient is exactly the sum of the seed per coordinate.
  for (int c = 0; c < 3; ++c) {
    double s = 0;
    for (int v = 0; v < 30; ++v) s += seed(0, 3 * v + c);
    EXPECT_NEAR(g.transl(0, c), s, 1e-4);
  }
}

TEST(TorchHand, RefusesBadInput) {
  const TorchHandLayer layer(random_model(20, 3));
  const RowMatXd pose = RowMatXd::Zero(2, 48);
  EXPECT_THROW(layer.forward(RowMatXd::Zero(2, 47), {}, {}), InvalidInputError);
  EXPECT_THROW(layer.forward(RowMatXd::Zero(0, 48), {}, {}), InvalidInputError);
  EXPECT_THROW(layer.forward(pose, RowMatXd::Zero(2, 11), {}), InvalidInputError);
  EXPECT_THROW(layer.forward(pose, RowMatXd::Zero(3, 10), {}), InvalidInputError);
  EXPECT_THROW(layer.forward(pose, {}, RowMatXd::Zero(2, 2)), InvalidInputError);
  RowMatXd nan_pose = pose;
  nan_pose(1, 7) = std::nan("");
  EXPECT_THROW(layer.forward(nan_pose, {}, {}), InvalidInputError);
  try {
    layer.gradient(pose, {}, {}, RowMatXd::Zero(2, 59));
    FAIL() << "a seed of the wrong size was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 x 60"), std::string::npos) << e.what();
  }
  hand::HandModel broken = random_model(20, 3);
  broken.weights.resize(19, 16);
  EXPECT_THROW(TorchHandLayer{broken}, InvalidInputError);
}

}  // namespace
}  // namespace oakink::gen
