// Exact t-SNE: perplexity calibration and separated clusters staying separated.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/pipeline/tsne.hpp"

using namespace oakink;
using namespace oakink::pipeline;

TEST(Tsne, AffinitiesMatchThePerplexity) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  Eigen::VectorXd d2(40);
  for (int j = 0; j < 40; ++j) d2[j] = u(rng);
  for (double perplexity : {2.0, 5.0, 15.0}) {
    Eigen::VectorXd p = conditional_affinities(d2, 7, perplexity);
    EXPECT_EQ(p[7], 0.0);
    EXPECT_NEAR(p.sum(), 1.0, 1e-12);
    double H = 0;
    for (int j = 0; j < 40; ++j)
      if (p[j] > 0) H -= p[j] * std::log(p[j]);
    EXPECT_NEAR(std::exp(H), perplexity, 1e-3 * perplexity);
    // Nearer points get more affinity.
    for (int a = 0; a < 40; ++a)
      for (int b = 0; b < 40; ++b)
        if (a != 7 && b != 7 && d2[a] < d2[b]) {
          EXPECT_GE(p[a], p[b]);
        }
  }
}

TEST(Tsne, EqualDistancesGiveUniformAffinities) {
  Eigen::VectorXd d2 = Eigen::VectorXd::Constant(6, 2.0);
  Eigen::VectorXd p = conditional_affinities(d2, 0, 3.0);
  for (int j = 1; j < 6; ++j) EXPECT_NEAR(p[j], 0.2, 1e-12);
}

TEST(Tsne, SeparatedClustersStaySeparated) {
  const int clusters = 4, per = 25, dim = 12;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::MatrixXd X(clusters * per, dim);
  std::vector<int> label;
  for (int c = 0; c < clusters; ++c) {
    Eigen::VectorXd centre = Eigen::VectorXd::Zero(dim);
    centre[c] = 20.0;
    for (int k = 0; k < per; ++k) {
      for (int d = 0; d < dim; ++d) X(c * per + k, d) = centre[d] + noise(rng);
      label.push_back(c);
    }
  }
  TsneOptions o;
  o.perplexity = 10;
  o.iterations = 500;
  const TsneResult r = tsne(X, o);
  ASSERT_EQ(r.embedding.rows(), clusters * per);
  ASSERT_EQ(r.embedding.cols(), 2);
  EXPECT_TRUE(r.embedding.allFinite());
  EXPECT_GE(r.kl_divergence, 0.0);
  // 5-nearest-neighbour purity in the embedding.
  const int n = clusters * per, k = 5;
  int same = 0;
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> d;
    for (int j = 0; j < n; ++j)
      if (j != i) d.emplace_back((r.embedding.row(i) - r.embedding.row(j)).squaredNorm(), j);
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    for (int m = 0; m < k; ++m) same += label[std::size_t(d[std::size_t(m)].second)] == label[std::size_t(i)];
  }
  EXPECT_GT(double(same) / (n * k), 0.9);
  // Same seed, same layout.
  EXPECT_TRUE(tsne(X, o).embedding.isApprox(r.embedding));
}

TEST(Tsne, RefusesBadInput) {
  EXPECT_THROW(tsne(Eigen::MatrixXd::Zero(1, 3)), InvalidInputError);
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(4, 2);
  X(1, 1) = std::nan("");
  EXPECT_THROW(tsne(X), InvalidInputError);
}
