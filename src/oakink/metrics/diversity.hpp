#pragma once
// Diversity of a set of grasps: k-means on their 21 hand keypoints (63-d vectors), as in the
// GrabNet / OakInk evaluations: entropy of the cluster sizes (higher = more evenly spread)
// and the mean distance of grasps to their cluster centre.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace oakink::metrics {

struct DiversityOptions {
  int clusters = 20;
  std::uint64_t seed = 0;   // k-means++ seeding; same seed, same result
  int restarts = 4;         // seedings tried; the one with the lowest inertia is kept
  int max_iterations = 300; // Lloyd iterations per restart
};

struct DiversityResult {
  double entropy = 0;           // of the cluster sizes, natural log (ln k at most)
  double mean_distance_cm = 0;  // mean 63-d distance of a grasp to its cluster centre
  std::vector<int> counts;      // grasps per cluster
  std::vector<int> assignment;  // cluster of each grasp
  Eigen::MatrixXd centers;      // clusters by 63 (m)
  double inertia_m2 = 0;        // sum of squared distances to the centres
  int iterations = 0;           // Lloyd iterations of the kept restart
  std::string summary() const;
};

// keypoints: #G by 63 (21 joints x, y, z per grasp, m). With fewer distinct grasps than
// clusters, only as many clusters as distinct grasps are used (the rest stay empty).
// \pre keypoints.rows() >= 1, keypoints.cols() == 63 (any positive width is accepted)
DiversityResult grasp_diversity(const Eigen::MatrixXd& keypoints, const DiversityOptions& options = {});

}  // namespace oakink::metrics
