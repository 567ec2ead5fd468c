#pragma once
// Signed distance: negative inside, positive outside, metres.
// One-shot: signed_distance(); repeated: SignedDistance (BVH + winding number) or a dense
// SdfGrid with trilinear value and gradient lookup for optimisation loops.
#include <algorithm>
#include <cmath>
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

// The interpolant of SdfGrid (below) over any source of node values node(i, j, k) on an
// nx x ny x nz grid (each >= 2) from `origin` with `pitch`: trilinear inside the box, the
// clamped value plus the distance to the box outside it; the gradient of the same when
// `gradient` is set. SdfGrid reads stored nodes; grids filled on demand (Tink) compute them.
template <class NodeFn>
double interpolate_grid(int nx, int ny, int nz, const Vec3& origin, double pitch, const NodeFn& node, const Vec3& p,
                        Vec3* gradient) {
  const int n[3] = {nx, ny, nz};
  int cell[3];
  double u[3];
  Vec3 outside = Vec3::Zero();
  for (int a = 0; a < 3; ++a) {
    const double hi = origin[a] + pitch * (n[a] - 1);
    const double q = std::clamp(p[a], origin[a], hi);
    outside[a] = p[a] - q;
    const double s = (q - origin[a]) / pitch;
    cell[a] = std::clamp(int(std::floor(s)), 0, n[a] - 2);
    u[a] = std::clamp(s - cell[a], 0.0, 1.0);
  }
  const int i = cell[0], j = cell[1], k = cell[2];
  const double c000 = node(i, j, k), c100 = node(i + 1, j, k);
  const double c010 = node(i, j + 1, k), c110 = node(i + 1, j + 1, k);
  const double c001 = node(i, j, k + 1), c101 = node(i + 1, j, k + 1);
  const double c011 = node(i, j + 1, k + 1), c111 = node(i + 1, j + 1, k + 1);
  const double x = u[0], y = u[1], z = u[2];
  // Interpolate along x, then y, then z.
  const double c00 = c000 + x * (c100 - c000), c10 = c010 + x * (c110 - c010);
  const double c01 = c001 + x * (c101 - c001), c11 = c011 + x * (c111 - c011);
  const double c0 = c00 + y * (c10 - c00), c1 = c01 + y * (c11 - c01);
  const double dist = outside.norm();
  const double value = c0 + z * (c1 - c0) + dist;
  if (gradient) {
    const double dx = (1 - y) * (1 - z) * (c100 - c000) + y * (1 - z) * (c110 - c010) +
                      (1 - y) * z * (c101 - c001) + y * z * (c111 - c011);
    const double dy = (1 - z) * (c10 - c00) + z * (c11 - c01);
    const double dz = c1 - c0;
    Vec3 grad = Vec3(dx, dy, dz) / pitch;
    // Along a clamped axis the interpolant is constant and the distance term takes over.
    for (int a = 0; a < 3; ++a)
      if (outside[a] != 0) grad[a] = outside[a] / dist;
    *gradient = grad;
  }
  return value;
}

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
