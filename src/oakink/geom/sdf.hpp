#pragma once
// Signed distance: negative inside, positive outside, metres.
// One-shot: signed_distance(); repeated: SignedDistance (BVH + winding number) or a dense
// SdfGrid with trilinear value and gradient lookup for optimisation loops.
#include <memory>

#include "oakink/geom/bvh.hpp"
#include "oakink/geom/winding.hpp"

namespace oakink::geom {

enum class SignMethod {
  WindingNumber,  // robust on open scans (default)
  PseudoNormal,   // angle-weighted pseudo-normal (Baerentzen & Aanaes): exact for watertight
};

// Reusable signed distance of one mesh; thread-safe queries. Distance from the BVH; sign from
// the fast winding number (inside where w > 0.5) or from the pseudo-normal of the closest
// feature (face, edge or vertex), which needs a welded, consistently oriented closed mesh.
class SignedDistance {
 public:
  // \pre mesh has at least one face and passes validate()
  explicit SignedDistance(const Mesh& mesh, SignMethod method = SignMethod::WindingNumber);
  ~SignedDistance();
  SignedDistance(SignedDistance&&) noexcept;
  SignedDistance& operator=(SignedDistance&&) noexcept;
  // Signed distance at p (m).
  double operator()(const Vec3& p) const;
  // Signed distance and, when closest is not null, the closest surface point.
  double query(const Vec3& p, ClosestPoint* closest) const;
  // #P signed distances (m) for #P by 3 points, using all cores (std::thread).
  Eigen::VectorXd operator()(const MatX3d& points) const;
  const Bvh& bvh() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-shot convenience: builds a SignedDistance and queries the points.
Eigen::VectorXd signed_distance(const Mesh& mesh, const MatX3d& points,
                                SignMethod method = SignMethod::WindingNumber);

// A regular grid of samples: value at grid point (i, j, k) = origin + pitch * (i, j, k),
// stored x-fastest: index = i + nx * (j + ny * k).
struct Grid3 {
  Vec3 origin = Vec3::Zero();
  double pitch = 0;  // m
  int nx = 0, ny = 0, nz = 0;
  std::vector<double> values;
  std::size_t index(int i, int j, int k) const { return std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k); }
  double at(int i, int j, int k) const { return values[index(i, j, k)]; }
  Vec3 point(int i, int j, int k) const { return origin + pitch * Vec3(i, j, k); }
};

// Dense signed distance grid with trilinear interpolation. Outside the grid the value is
// the value at the clamped point q plus |p - q|, the distance to the grid box (a positive
// extension, continuous across the box); its gradient is that of this extension: along the
// clamped axes it is (p - q) / |p - q|, pointing away from the box, so gradient descent leads
// back into the grid.
class SdfGrid {
 public:
  SdfGrid() = default;
  // Samples `sdf` (in parallel) on the box [bounds.min - padding, bounds.max + padding] at
  // pitch_m; the grid starts at the box's min corner and covers it (the last node may lie up to
  // one pitch beyond bounds.max + padding); at least 2 nodes per axis.
  // \pre bounds valid, pitch_m > 0, padding_m >= 0, at most 2^28 nodes
  SdfGrid(const SignedDistance& sdf, const AABB& bounds, double pitch_m, double padding_m = 0);
  // \pre nx, ny, nz >= 2, pitch > 0, values.size() == nx * ny * nz, values finite
  explicit SdfGrid(Grid3 grid);
  // Trilinear value (m). \pre not default-constructed
  double value(const Vec3& p) const;
  // Trilinear value and its analytic gradient (piecewise-smooth derivative of the interpolant).
  double value_and_gradient(const Vec3& p, Vec3* gradient) const;
  const Grid3& grid() const { return grid_; }

 private:
  Grid3 grid_;
};

}  // namespace oakink::geom
