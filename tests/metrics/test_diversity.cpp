#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/metrics/diversity.hpp"

namespace oakink::metrics {
namespace {

// 20 well separated grasp "types", each sampled at +-r along one coordinate: k-means finds the
// types, the entropy is ln 20 and every grasp is exactly r from its centre.
TEST(Diversity, SeparatedClustersGiveKnownEntropyAndSpread) {
  std::mt19937 rng(11);
  std::normal_distribution<double> nd(0, 1);
  const int types = 20, per = 6;
  const double r = 0.004;  // 4 mm
  Eigen::MatrixXd X(types * per, 63);
  for (int t = 0; t < types; ++t) {
    Eigen::VectorXd centre(63);
    for (int c = 0; c < 63; ++c) centre[c] = nd(rng) * 0.2;
    for (int s = 0; s < per; ++s) {
      Eigen::VectorXd x = centre;
      x[s / 2 * 7 % 63] += (s % 2 ? r : -r);
      X.row(t * per + s) = x.transpose();
    }
  }
  const auto d = grasp_diversity(X);
  EXPECT_NEAR(d.entropy, std::log(20.0), 1e-12);
  EXPECT_NEAR(d.mean_distance_cm, 0.4, 1e-9);
  for (int c : d.counts) EXPECT_EQ(c, per);
  EXPECT_FALSE(d.summary().empty());
}

TEST(Diversity, IdenticalGraspsHaveZeroEntropy) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Constant(30, 63, 0.01);
  const auto d = grasp_diversity(X);
  EXPECT_EQ(d.entropy, 0.0);
  EXPECT_NEAR(d.mean_distance_cm, 0.0, 1e-9);
  EXPECT_EQ(d.counts.size(), 20u);
}

TEST(Diversity, UnevenClustersAndDeterminism) {
  // Two clusters of 30 and 10 grasps with k = 2: entropy of (3/4, 1/4).
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(40, 63);
  for (int i = 0; i < 40; ++i) X(i, 0) = (i < 30 ? 0.0 : 1.0) + 1e-3 * (i % 3);
  DiversityOptions o;
  o.clusters = 2;
  const auto a = grasp_diversity(X, o);
  EXPECT_NEAR(a.entropy, -(0.75 * std::log(0.75) + 0.25 * std::log(0.25)), 1e-12);
  const auto b = grasp_diversity(X, o);
  EXPECT_EQ(a.assignment, b.assignment);
  // Random data: same seed, same answer.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 0.1);
  Eigen::MatrixXd Y(100, 63);
  for (int i = 0; i < Y.rows(); ++i)
    for (int c = 0; c < 63; ++c) Y(i, c) = u(rng);
  const auto y1 = grasp_diversity(Y), y2 = grasp_diversity(Y);
  EXPECT_EQ(y1.assignment, y2.assignment);
  EXPECT_EQ(y1.mean_distance_cm, y2.mean_distance_cm);
  EXPECT_GT(y1.entropy, 2.0);
}

TEST(Diversity, FewerGraspsThanClusters) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(5, 63);
  for (int i = 0; i < 5; ++i) X(i, i) = 0.1;
  const auto d = grasp_diversity(X);
  EXPECT_NEAR(d.entropy, std::log(5.0), 1e-12);
  EXPECT_NEAR(d.mean_distance_cm, 0.0, 1e-9);
  EXPECT_THROW(grasp_diversity(Eigen::MatrixXd(0, 63)), InvalidInputError);
}

}  // namespace
}  // namespace oakink::metrics
