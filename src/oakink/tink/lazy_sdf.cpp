#include "oakink/tink/lazy_sdf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"

namespace oakink::tink::detail {

LazySdfGrid::LazySdfGrid(const geom::Mesh& mesh, double pitch_m, double padding_m) {
  if (mesh.num_faces() == 0) throw InvalidInputError("signed distance grid: the mesh is empty");
  if (!(pitch_m > 0) || !(padding_m >= 0))
    throw InvalidInputError("signed distance grid: pitch must be > 0 and padding >= 0");
  const geom::TopologyReport topo = geom::check_topology(mesh);
  sdf_ = std::make_unique<geom::SignedDistance>(
      mesh, topo.outward ? geom::SignMethod::PseudoNormal : geom::SignMethod::WindingNumber);
  const geom::AABB box = geom::bounding_box(mesh);
  origin_ = box.min - geom::Vec3::Constant(padding_m);
  const geom::Vec3 extent = box.max - box.min + geom::Vec3::Constant(2 * padding_m);
  int n[3];
  double total = 1;
  for (int k = 0; k < 3; ++k) {
    n[k] = std::max(2, int(std::ceil(extent[k] / pitch_m * (1 - 1e-12))) + 1);
    total *= n[k];
  }
  if (total > double(1 << 27))
    throw InvalidInputError("signed distance grid: pitch " + std::to_string(pitch_m) +
                            " m is too fine for the target (over 2^27 nodes)");
  nx_ = n[0], ny_ = n[1], nz_ = n[2];
  pitch_ = pitch_m;
  values_ = std::make_unique<std::atomic<double>[]>(std::size_t(total));
  for (std::size_t i = 0; i < std::size_t(total); ++i)
    values_[i].store(std::numeric_limits<double>::quiet_NaN(), std::memory_order_relaxed);
}

double LazySdfGrid::node(int i, int j, int k) const {
  std::atomic<double>& slot = values_[std::size_t(i) + std::size_t(nx_) * (std::size_t(j) + std::size_t(ny_) * k)];
  double v = slot.load(std::memory_order_relaxed);
  if (std::isnan(v)) {
    const geom::Vec3 q = origin_ + pitch_ * geom::Vec3(i, j, k);
    v = (*sdf_)(q);
    slot.store(v, std::memory_order_relaxed);
    computed_.fetch_add(1, std::memory_order_relaxed);
  }
  return v;
}

// The trilinear interpolant and its extension, as geom::SdfGrid (geom/sdf.cpp, evaluate()).
double LazySdfGrid::evaluate(const geom::Vec3& p, geom::Vec3* gradient) const {
  const int n[3] = {nx_, ny_, nz_};
  int cell[3];
  double u[3];
  geom::Vec3 outside = geom::Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    const double hi = origin_[k] + pitch_ * (n[k] - 1);
    const double q = std::clamp(p[k], origin_[k], hi);
    outside[k] = p[k] - q;
    const double s = (q - origin_[k]) / pitch_;
    cell[k] = std::clamp(int(std::floor(s)), 0, n[k] - 2);
    u[k] = std::clamp(s - cell[k], 0.0, 1.0);
  }
  const int i = cell[0], j = cell[1], k = cell[2];
  const double c000 = node(i, j, k), c100 = node(i + 1, j, k);
  const double c010 = node(i, j + 1, k), c110 = node(i + 1, j + 1, k);
  const double c001 = node(i, j, k + 1), c101 = node(i + 1, j, k + 1);
  const double c011 = node(i, j + 1, k + 1), c111 = node(i + 1, j + 1, k + 1);
  const double x = u[0], y = u[1], z = u[2];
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
    geom::Vec3 grad = geom::Vec3(dx, dy, dz) / pitch_;
    for (int a = 0; a < 3; ++a)
      if (outside[a] != 0) grad[a] = outside[a] / dist;
    *gradient = grad;
  }
  return value;
}

}  // namespace oakink::tink::detail
