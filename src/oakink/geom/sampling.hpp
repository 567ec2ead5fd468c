#pragma once
// Surface sampling, nearest neighbours and rigid alignment.
#include <cstdint>
#include <memory>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

struct SurfaceSamples {
  MatX3d points;              // #S by 3 (m)
  MatX3d normals;             // #S by 3 face normals at the samples
  std::vector<int> faces;     // face of each sample
  MatX3d barycentric;         // #S by 3 weights of the face's corners
};

// Area-uniform random samples (std::mt19937_64), deterministic for a seed.
// \pre mesh has positive total area; count >= 0
SurfaceSamples sample_uniform(const Mesh& mesh, int count, std::uint64_t seed = 0);
// Poisson-disk samples (sample elimination, Yuksel 2015, from ~5x uniform candidates):
// exactly `count` points (a subset of the candidates, with their faces/barycentrics) whose
// minimum spacing is about 0.7 of the hexagonal packing distance sqrt(2 A / (sqrt(3) count)).
// \pre as sample_uniform
SurfaceSamples sample_poisson_disk(const Mesh& mesh, int count, std::uint64_t seed = 0);

// k-d tree over a fixed point set (nanoflann); thread-safe queries.
class KdTree {
 public:
  // Copies the #P by 3 points (may be empty). \pre finite coordinates
  explicit KdTree(const MatX3d& points);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;
  // Index of the nearest point and its squared distance; -1 (and infinity) when empty.
  int nearest(const Vec3& q, double* squared_distance = nullptr) const;
  // k nearest (sorted by distance); fewer when the set is smaller.
  void knn(const Vec3& q, int k, std::vector<int>& indices, std::vector<double>& squared_distances) const;
  // All points closer than radius_m (unsorted).
  void radius(const Vec3& q, double radius_m, std::vector<int>& indices) const;
  const MatX3d& points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

enum class IcpMethod { PointToPoint, PointToPlane };

struct IcpOptions {
  IcpMethod method = IcpMethod::PointToPoint;
  int max_iterations = 50;
  double tolerance = 1e-7;         // stop when the RMS residual changes less than this (m)
  double max_correspondence_m = std::numeric_limits<double>::infinity();
};

struct IcpResult {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vec3 t = Vec3::Zero();   // target ~ R * source + t
  double rms_m = 0;        // final RMS point-to-point residual over the correspondences
  int iterations = 0;      // transform updates made
  int correspondences = 0; // pairs used by the final residual
  bool converged = false;
  std::string termination; // why it stopped, one sentence
  std::string summary() const;
};

// Rigid ICP aligning `source` (#S by 3) to `target` (#T by 3): closest-point pairs from a
// k-d tree, then Kabsch/SVD (point-to-point) or a linearised 6x6 least squares on the
// rotation vector and translation (point-to-plane, needs unit target_normals #T by 3).
// \pre #S >= 3, #T >= 1, finite coordinates
IcpResult icp(const MatX3d& source, const MatX3d& target, const IcpOptions& options = {},
              const MatX3d* target_normals = nullptr);

}  // namespace oakink::geom
