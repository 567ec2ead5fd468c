#include "oakink/metrics/diversity.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "oakink/core/errors.hpp"

namespace oakink::metrics {

namespace {

// splitmix64: a fixed, portable generator (std:: distributions differ between libraries).
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

struct Run {
  Eigen::MatrixXd centers;
  std::vector<int> assignment;
  double inertia = std::numeric_limits<double>::infinity();
  int iterations = 0;
};

// k-means++ seeding (Arthur & Vassilvitskii 2007); stops early when every point coincides
// with a centre.
Eigen::MatrixXd seed_centers(const Eigen::MatrixXd& X, int k, Rng& rng) {
  const Eigen::Index n = X.rows();
  std::vector<Eigen::Index> chosen{Eigen::Index(rng.next() % std::uint64_t(n))};
  Eigen::VectorXd d2 = (X.rowwise() - X.row(chosen[0])).rowwise().squaredNorm();
  while (int(chosen.size()) < k) {
    const double total = d2.sum();
    if (!(total > 0)) break;
    double target = rng.uniform() * total;
    Eigen::Index pick = n - 1;
    for (Eigen::Index i = 0; i < n; ++i) {
      target -= d2[i];
      if (target < 0 && d2[i] > 0) {
        pick = i;
        break;
      }
    }
    if (!(d2[pick] > 0)) {  // rounding at the end of the scan: take the last positive weight
      for (Eigen::Index i = n - 1; i >= 0; --i)
        if (d2[i] > 0) {
          pick = i;
          break;
        }
    }
    chosen.push_back(pick);
    d2 = d2.cwiseMin((X.rowwise() - X.row(pick)).rowwise().squaredNorm());
  }
  Eigen::MatrixXd C(Eigen::Index(chosen.size()), X.cols());
  for (std::size_t c = 0; c < chosen.size(); ++c) C.row(Eigen::Index(c)) = X.row(chosen[c]);
  return C;
}

Run lloyd(const Eigen::MatrixXd& X, Eigen::MatrixXd C, int max_iterations) {
  const Eigen::Index n = X.rows(), k = C.rows();
  Run r;
  r.assignment.assign(std::size_t(n), -1);
  for (int it = 0; it < max_iterations; ++it) {
    bool changed = false;
    double inertia = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      int best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (Eigen::Index c = 0; c < k; ++c) {
        const double d = (X.row(i) - C.row(c)).squaredNorm();
        if (d < best_d) {
          best_d = d;
          best = int(c);
        }
      }
      inertia += best_d;
      if (r.assignment[i] != best) {
        r.assignment[i] = best;
        changed = true;
      }
    }
    r.inertia = inertia;
    r.iterations = it + 1;
    if (!changed && it > 0) break;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, X.cols());
    std::vector<int> count(std::size_t(k), 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      sum.row(r.assignment[i]) += X.row(i);
      ++count[r.assignment[i]];
    }
    for (Eigen::Index c = 0; c < k; ++c)
      if (count[c] > 0) C.row(c) = sum.row(c) / double(count[c]);  // an empty cluster keeps its centre
  }
  r.centers = std::move(C);
  return r;
}

}  // namespace

std::string DiversityResult::summary() const {
  char buf[256];
  int used = 0;
  for (int c : counts) used += c > 0;
  std::snprintf(buf, sizeof buf, "%zu grasps in %d clusters (%d non-empty): entropy %.3f, mean distance to centre %.2f cm.",
                assignment.size(), int(counts.size()), used, entropy, mean_distance_cm);
  return buf;
}

DiversityResult grasp_diversity(const Eigen::MatrixXd& keypoints, const DiversityOptions& options) {
  require(keypoints.rows() >= 1 && keypoints.cols() >= 1, "grasp_diversity: no grasps given.");
  require(keypoints.allFinite(), "grasp_diversity: the keypoints contain non-finite values.");
  require(options.clusters >= 1 && options.restarts >= 1 && options.max_iterations >= 1,
          "grasp_diversity: clusters, restarts and max_iterations must be positive.");
  const int k = int(std::min<Eigen::Index>(options.clusters, keypoints.rows()));
  Run best;
  for (int r = 0; r < options.restarts; ++r) {
    Rng rng{options.seed * 0x2545F4914F6CDD1Dull + std::uint64_t(r)};
    Run run = lloyd(keypoints, seed_centers(keypoints, k, rng), options.max_iterations);
    if (run.inertia < best.inertia) best = std::move(run);
  }
  DiversityResult out;
  out.assignment = best.assignment;
  out.centers = Eigen::MatrixXd::Zero(options.clusters, keypoints.cols());
  out.centers.topRows(best.centers.rows()) = best.centers;
  out.counts.assign(std::size_t(options.clusters), 0);
  double dist = 0;
  for (Eigen::Index i = 0; i < keypoints.rows(); ++i) {
    ++out.counts[out.assignment[i]];
    dist += (keypoints.row(i) - best.centers.row(out.assignment[i])).norm();
  }
  const double n = double(keypoints.rows());
  for (int c : out.counts)
    if (c > 0) out.entropy -= (c / n) * std::log(c / n);
  out.mean_distance_cm = 100.0 * dist / n;
  out.inertia_m2 = best.inertia;
  out.iterations = best.iterations;
  return out;
}

}  // namespace oakink::metrics
