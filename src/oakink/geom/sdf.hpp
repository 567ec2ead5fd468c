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

// Reusable signed distance of one mesh; thread-safe queries.
class SignedDistance {
 public:
  explicit SignedDistance(const Mesh& mesh, SignMethod method = SignMethod::WindingNumber);
  ~SignedDistance();
  SignedDistance(SignedDistance&&) noexcept;
  SignedDistance& operator=(SignedDistance&&) noexcept;
  double operator()(const Vec3& p) const;
  // Signed distance and the closest surface point.
  double query(const Vec3& p, ClosestPoint* closest) const;
  // #P values for #P by 3 points, using all cores.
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
// the value at the clamped point plus the distance to the grid box (still an upper-bound-like
// positive extension), and the gradient points towards the box.
class SdfGrid {
 public:
  SdfGrid() = default;
  // Samples `sdf` on the box [bounds.min - padding, bounds.max + padding] at pitch_m.
  SdfGrid(const SignedDistance& sdf, const AABB& bounds, double pitch_m, double padding_m = 0);
  explicit SdfGrid(Grid3 grid);
  // Trilinear value (m).
  double value(const Vec3& p) const;
  // Trilinear value and its analytic gradient (piecewise-smooth derivative of the interpolant).
  double value_and_gradient(const Vec3& p, Vec3* gradient) const;
  const Grid3& grid() const { return grid_; }

 private:
  Grid3 grid_;
};

}  // namespace oakink::geom
