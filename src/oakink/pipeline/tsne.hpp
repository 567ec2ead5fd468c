#pragma once
// Exact t-SNE (van der Maaten & Hinton 2008): the 2-D embedding of the report's hand poses
// (paper appendix). Gaussian input affinities with a per-point bandwidth found by binary
// search to match the perplexity, symmetrised; Student-t output affinities; gradient descent
// with momentum, per-parameter gains and early exaggeration. O(n^2) memory and time per
// iteration: meant for up to a few thousand points.
#include <Eigen/Dense>
#include <cstdint>

namespace oakink::pipeline {

struct TsneOptions {
  double perplexity = 30;  // clamped to (n - 1) / 3 for small sets
  int iterations = 1000;
  double learning_rate = 200;
  double early_exaggeration = 12;     // P multiplied by this ...
  int exaggeration_iterations = 250;  // ... for the first this many iterations (momentum 0.5, then 0.8)
  std::uint64_t seed = 0;             // initial layout ~ N(0, 1e-4 I), deterministic
};

struct TsneResult {
  Eigen::MatrixXd embedding;  // n x 2
  double kl_divergence = 0;   // KL(P || Q) at the end
};

// X: n points (rows) of any dimension. \pre n >= 2, finite values (InvalidInputError).
TsneResult tsne(const Eigen::MatrixXd& X, const TsneOptions& options = {});

// Input affinities of one point's squared distances d2 (d2[self] ignored, set index `self`):
// conditional p_{j|i} summing to 1 whose entropy is log(perplexity) within tol. Exposed for tests.
Eigen::VectorXd conditional_affinities(const Eigen::VectorXd& d2, int self, double perplexity, double tol = 1e-5);

}  // namespace oakink::pipeline
