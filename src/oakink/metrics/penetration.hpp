#pragma once
// Penetration depth of a hand into an object: the deepest hand vertex inside the object.
// Inside = negative signed distance with the generalised winding number sign, so open scans
// work as well as closed meshes.
#include <limits>
#include <memory>

#include "oakink/geom/mesh.hpp"

namespace oakink::metrics {

enum class PenetrationMethod {
  SurfaceDistance,      // distance of the vertex to the object surface (ObMan; default)
  NearestObjectVertex,  // distance to the nearest object vertex (OakInk's evaluation)
};

struct PenetrationResult {
  double depth_cm = 0;      // depth of the deepest inside vertex; 0 when none is inside
  int deepest_vertex = -1;  // its hand vertex index; -1 when none is inside
  int inside_vertices = 0;  // hand vertices inside the object
};

// Signed distances to one object (built once, e.g. per object of a grasp set); const queries
// are thread-safe.
class ObjectProximity {
 public:
  // \pre object has at least one face and passes geom::validate
  explicit ObjectProximity(const geom::Mesh& object);
  ~ObjectProximity();
  ObjectProximity(ObjectProximity&&) noexcept;
  ObjectProximity& operator=(ObjectProximity&&) noexcept;

  // Signed distances (m, negative inside) of #P by 3 points. Points farther than cutoff_m from
  // the object's bounding box are outside: they get the distance to the box (a lower bound of
  // the true distance, > cutoff_m) without a surface query.
  Eigen::VectorXd signed_distances(const geom::MatX3d& points,
                                   double cutoff_m = std::numeric_limits<double>::infinity()) const;
  // Penetration of #P by 3 points given their signed distances (from signed_distances).
  PenetrationResult penetration(const geom::MatX3d& points, const Eigen::VectorXd& signed_distances,
                                PenetrationMethod method = PenetrationMethod::SurfaceDistance) const;
  PenetrationResult penetration(const geom::MatX3d& points,
                                PenetrationMethod method = PenetrationMethod::SurfaceDistance) const;
  const geom::AABB& bounds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-off: penetration depth (cm) of the hand's vertices into the object.
double penetration_depth_cm(const geom::Mesh& hand, const geom::Mesh& object,
                            PenetrationMethod method = PenetrationMethod::SurfaceDistance);

}  // namespace oakink::metrics
