#pragma once
// Internal to tink: a dense signed-distance grid whose nodes are computed on first use.
// The refinement only ever looks at the cells around the hand, a small share of the target's
// padded bounding box, so filling the whole grid up front (geom::SdfGrid) costs far more than
// the refinement itself. Lookups are trilinear with the same positive extension outside the
// grid as geom::SdfGrid (value at the clamped point plus the distance to the box). Node values
// are stored in atomics: concurrent lookups are safe, and a node's value does not depend on
// who computed it, so results are deterministic.
#include <atomic>
#include <memory>

#include "oakink/geom/sdf.hpp"

namespace oakink::tink::detail {

class LazySdfGrid {
 public:
  // The grid over bounds grown by padding_m, at pitch_m. Sign by pseudo-normals when the mesh
  // is watertight and outward (one closest-point query per node), else by winding numbers.
  LazySdfGrid(const geom::Mesh& mesh, double pitch_m, double padding_m);
  double value(const geom::Vec3& p) const { return evaluate(p, nullptr); }
  double value_and_gradient(const geom::Vec3& p, geom::Vec3* gradient) const { return evaluate(p, gradient); }
  int computed_nodes() const { return computed_.load(std::memory_order_relaxed); }
  int total_nodes() const { return nx_ * ny_ * nz_; }
  const geom::Bvh& bvh() const { return sdf_->bvh(); }

 private:
  double node(int i, int j, int k) const;
  double evaluate(const geom::Vec3& p, geom::Vec3* gradient) const;

  std::unique_ptr<geom::SignedDistance> sdf_;
  geom::Vec3 origin_ = geom::Vec3::Zero();
  double pitch_ = 0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::unique_ptr<std::atomic<double>[]> values_;
  mutable std::atomic<int> computed_{0};
};

}  // namespace oakink::tink::detail
