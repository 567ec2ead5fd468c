#include "oakink/pipeline/tsne.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "oakink/core/errors.hpp"

namespace oakink::pipeline {

Eigen::VectorXd conditional_affinities(const Eigen::VectorXd& d2, int self, double perplexity, double tol) {
  const int n = int(d2.size());
  require(n >= 2 && self >= 0 && self < n, "t-SNE: affinities need at least two points");
  require(perplexity > 0, "t-SNE: perplexity must be positive");
  const double target = std::log(perplexity);
  // Distances relative to the nearest neighbour keep exp() in range for any bandwidth.
  double dmin = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j)
    if (j != self) dmin = std::min(dmin, d2[j]);
  double beta = 1, lo = 0, hi = std::numeric_limits<double>::infinity();
  Eigen::VectorXd p(n);
  for (int iter = 0; iter < 200; ++iter) {
    double sum = 0, weighted = 0;
    for (int j = 0; j < n; ++j) {
      p[j] = j == self ? 0.0 : std::exp(-beta * (d2[j] - dmin));
      sum += p[j];
      weighted += p[j] * (d2[j] - dmin);
    }
    // Entropy of p / sum: H = log(sum) + beta * E[d2 - dmin].
    const double H = std::log(sum) + beta * weighted / sum;
    p /= sum;
    const double diff = H - target;
    if (std::abs(diff) < tol) break;
    if (diff > 0) {  // too flat: narrower kernel
      lo = beta;
      beta = std::isinf(hi) ? beta * 2 : (beta + hi) / 2;
    } else {
      hi = beta;
      beta = (beta + lo) / 2;
    }
  }
  return p;
}

TsneResult tsne(const Eigen::MatrixXd& X, const TsneOptions& options) {
  const int n = int(X.rows());
  require(n >= 2, "t-SNE needs at least two points");
  require(X.allFinite(), "t-SNE input has non-finite values");
  require(options.iterations >= 0 && options.learning_rate > 0,
          "t-SNE: iterations >= 0 and learning rate > 0 required");
  const double perplexity = std::clamp(options.perplexity, 1.0, std::max(1.0, (n - 1) / 3.0));

  // Squared distances, then symmetrised joint probabilities.
  Eigen::MatrixXd D(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) D(i, j) = D(j, i) = (X.row(i) - X.row(j)).squaredNorm();
  Eigen::MatrixXd P(n, n);
  for (int i = 0; i < n; ++i) P.row(i) = conditional_affinities(D.row(i).transpose(), i, perplexity).transpose();
  P = (P + P.transpose()).eval() / (2.0 * n);
  P = P.cwiseMax(1e-12);
  for (int i = 0; i < n; ++i) P(i, i) = 0;

  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1e-2);
  Eigen::MatrixXd Y(n, 2), velocity = Eigen::MatrixXd::Zero(n, 2), gains = Eigen::MatrixXd::Ones(n, 2);
  for (int i = 0; i < n; ++i) Y(i, 0) = normal(rng), Y(i, 1) = normal(rng);

  Eigen::MatrixXd num(n, n), grad(n, 2);
  for (int iter = 0; iter < options.iterations; ++iter) {
    const bool early = iter < options.exaggeration_iterations;
    const double exaggeration = early ? options.early_exaggeration : 1.0;
    const double momentum = early ? 0.5 : 0.8;
    double qsum = 0;
    for (int i = 0; i < n; ++i) {
      num(i, i) = 0;
      for (int j = i + 1; j < n; ++j) {
        const double w = 1.0 / (1.0 + (Y.row(i) - Y.row(j)).squaredNorm());
        num(i, j) = num(j, i) = w;
        qsum += 2 * w;
      }
    }
    // dC/dy_i = 4 sum_j (p_ij - q_ij) w_ij (y_i - y_j), q_ij = w_ij / sum w.
    grad.setZero();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        if (i == j) continue;
        const double c = (exaggeration * P(i, j) - num(i, j) / qsum) * num(i, j);
        grad.row(i) += 4.0 * c * (Y.row(i) - Y.row(j));
      }
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 2; ++k) {
        const bool same_sign = (grad(i, k) > 0) == (velocity(i, k) > 0);
        gains(i, k) = std::max(0.01, same_sign ? gains(i, k) * 0.8 : gains(i, k) + 0.2);
        velocity(i, k) = momentum * velocity(i, k) - options.learning_rate * gains(i, k) * grad(i, k);
        Y(i, k) += velocity(i, k);
      }
    Y.rowwise() -= Y.colwise().mean();
  }

  TsneResult result;
  double qsum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i != j) qsum += 1.0 / (1.0 + (Y.row(i) - Y.row(j)).squaredNorm());
  double kl = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      const double q = std::max(1e-12, 1.0 / (1.0 + (Y.row(i) - Y.row(j)).squaredNorm()) / qsum);
      kl += P(i, j) * std::log(P(i, j) / q);
    }
  result.embedding = std::move(Y);
  result.kl_divergence = kl;
  return result;
}

}  // namespace oakink::pipeline
