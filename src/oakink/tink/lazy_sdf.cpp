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

// The interpolant of geom::SdfGrid over nodes computed on first use.
double LazySdfGrid::evaluate(const geom::Vec3& p, geom::Vec3* gradient) const {
  return geom::interpolate_grid(nx_, ny_, nz_, origin_, pitch_, [this](int i, int j, int k) { return node(i, j, k); }, p,
                                gradient);
}

}  // namespace oakink::tink::detail
