#include "oakink/metrics/penetration.hpp"

#include <cmath>
#include <mutex>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/geom/sdf.hpp"

namespace oakink::metrics {

struct ObjectProximity::Impl {
  explicit Impl(const geom::Mesh& object)
      : V(object.V), sdf(object, geom::SignMethod::WindingNumber), box(geom::bounding_box(object.V)) {}
  geom::MatX3d V;
  geom::SignedDistance sdf;
  geom::AABB box;
  // The k-d tree over the object's vertices is only needed by the OakInk variant: built on
  // first use.
  mutable std::once_flag kd_once;
  mutable std::unique_ptr<geom::KdTree> kd;
  const geom::KdTree& kdtree() const {
    std::call_once(kd_once, [this] { kd = std::make_unique<geom::KdTree>(V); });
    return *kd;
  }
};

ObjectProximity::ObjectProximity(const geom::Mesh& object) {
  require(!object.empty(), "ObjectProximity: the object mesh has no faces.");
  geom::validate(object, "object mesh");
  impl_ = std::make_unique<Impl>(object);
}
ObjectProximity::~ObjectProximity() = default;
ObjectProximity::ObjectProximity(ObjectProximity&&) noexcept = default;
ObjectProximity& ObjectProximity::operator=(ObjectProximity&&) noexcept = default;

const geom::AABB& ObjectProximity::bounds() const { return impl_->box; }

Eigen::VectorXd ObjectProximity::signed_distances(const geom::MatX3d& points, double cutoff_m) const {
  const auto n = points.rows();
  Eigen::VectorXd d(n);
  const double cutoff2 = cutoff_m * cutoff_m;
  for (Eigen::Index i = 0; i < n; ++i) {
    const geom::Vec3 p = points.row(i).transpose();
    const double box2 = impl_->box.squared_distance(p);
    if (box2 > cutoff2) {
      d[i] = std::sqrt(box2);
    } else {
      d[i] = impl_->sdf(p);
    }
  }
  return d;
}

PenetrationResult ObjectProximity::penetration(const geom::MatX3d& points,
                                               const Eigen::VectorXd& signed_distances,
                                               PenetrationMethod method) const {
  require(signed_distances.size() == points.rows(),
          "penetration: one signed distance per point is needed.");
  PenetrationResult r;
  double deepest_m = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (!(signed_distances[i] < 0)) continue;
    ++r.inside_vertices;
    double depth = -signed_distances[i];
    if (method == PenetrationMethod::NearestObjectVertex) {
      double d2 = 0;
      impl_->kdtree().nearest(points.row(i).transpose(), &d2);
      depth = std::sqrt(d2);
    }
    if (r.deepest_vertex < 0 || depth > deepest_m) {
      deepest_m = depth;
      r.deepest_vertex = int(i);
    }
  }
  r.depth_cm = 100.0 * deepest_m;
  return r;
}

PenetrationResult ObjectProximity::penetration(const geom::MatX3d& points, PenetrationMethod method) const {
  // Only inside points matter: everything outside the object's box is skipped.
  return penetration(points, signed_distances(points, 0.0), method);
}

double penetration_depth_cm(const geom::Mesh& hand, const geom::Mesh& object, PenetrationMethod method) {
  return ObjectProximity(object).penetration(hand.V, method).depth_cm;
}

}  // namespace oakink::metrics
