#pragma once
// Labelled implicit solids for the procedural object library: signed-distance primitives
// (negative inside, metres) combined by (smooth) union, subtraction and intersection, each
// primitive tagged with the part it belongs to; meshed by marching cubes into a watertight
// mesh whose vertices carry the part of the dominant primitive.
#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::oak {

// Field value (m, negative inside; exact for primitives, a bound near smooth blends) and the
// part index of the primitive that dominates at the point.
struct FieldSample {
  double distance = 0;
  int part = -1;
};

class Implicit {
 public:
  virtual ~Implicit() = default;
  virtual FieldSample eval(const geom::Vec3& p) const = 0;
  // A box that contains the solid's inside region.
  virtual geom::AABB bounds() const = 0;
};
using ImplicitPtr = std::shared_ptr<const Implicit>;

// A rigid placement: x_object = R * x_local + t.
struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  geom::Vec3 t = geom::Vec3::Zero();
  // Local z along (b - a), origin at a.
  static Frame along(const geom::Vec3& a, const geom::Vec3& b);
  // Rotation about a unit axis by angle_rad, then translation.
  static Frame rotate(const geom::Vec3& axis, double angle_rad, const geom::Vec3& t = geom::Vec3::Zero());
  static Frame at(const geom::Vec3& t);
};

// Primitives (sizes in metres). `part` is the part index the primitive's surface belongs to.
// Cylinder with axis a->b, radius r, edges rounded by rounding_m (< r and < half length).
ImplicitPtr capped_cylinder(const geom::Vec3& a, const geom::Vec3& b, double r, double rounding_m, int part);
// Segment a->b swept by a sphere of radius r.
ImplicitPtr capsule(const geom::Vec3& a, const geom::Vec3& b, double r, int part);
// Tapered capsule: spheres of radius ra at a and rb at b joined by their tangent cone.
ImplicitPtr round_cone(const geom::Vec3& a, const geom::Vec3& b, double ra, double rb, int part);
// Truncated cone with flat ends: radius ra at a, rb at b.
ImplicitPtr cone(const geom::Vec3& a, const geom::Vec3& b, double ra, double rb, int part);
// Box with half extents h (local axes), edges rounded by rounding_m (< min h).
ImplicitPtr rounded_box(const Frame& frame, const geom::Vec3& half, double rounding_m, int part);
// Torus in the local xy plane: centre circle radius major_m, tube radius minor_m.
ImplicitPtr torus(const Frame& frame, double major_m, double minor_m, int part);
// Ellipsoid with local semi-axes `radii` (approximate distance, exact sign).
ImplicitPtr ellipsoid(const Frame& frame, const geom::Vec3& radii, int part);
// Solid of revolution about local z of the closed polygon `profile` given as (r, z) points
// with r >= 0 (counter-clockwise or clockwise); exact distance.
ImplicitPtr lathe(const Frame& frame, const std::vector<Eigen::Vector2d>& profile, int part);

// Combinations. smoothing_m = 0 gives the sharp operation; > 0 blends over about that width
// (polynomial smooth min). The part of a union is its nearest operand's.
ImplicitPtr unite(const std::vector<ImplicitPtr>& shapes, double smoothing_m = 0);
// a minus b; the cut surface gets b's part (give the cutter the part its walls belong to).
ImplicitPtr subtract(const ImplicitPtr& a, const ImplicitPtr& b, double smoothing_m = 0);
ImplicitPtr intersect(const ImplicitPtr& a, const ImplicitPtr& b, double smoothing_m = 0);
// The shape moved by `frame` (evaluates at frame^-1 p).
ImplicitPtr transformed(const Frame& frame, const ImplicitPtr& shape);
// The geometry of `shape`, with points inside `region` (region distance < 0) labelled
// `part`: a label decal that does not change the surface (buttons, screens, icing).
ImplicitPtr paint(const ImplicitPtr& shape, const ImplicitPtr& region, int part);
// A user-defined field (negative inside) with the given bounds; `distance` must be a lower
// bound of the true distance outside for pruning to stay exact (a plain SDF is).
ImplicitPtr field(std::function<double(const geom::Vec3&)> distance, const geom::AABB& bounds, int part);
// The shape stretched by factors s about the origin (approximate distance: scaled by min s).
ImplicitPtr scaled(const ImplicitPtr& shape, const geom::Vec3& s);
// Relabels every point of `shape` as `part` (e.g. a whole sub-assembly is the handle).
ImplicitPtr relabel(const ImplicitPtr& shape, int part);

struct MeshingOptions {
  int target_vertices = 6000;  // vertices of the final mesh (approximately)
  double oversample = 3.0;     // the grid resolves about oversample * target vertices first
  double min_feature_m = 0;    // thinnest wall/blade; the pitch stays <= min_feature_m / 2
  double min_pitch_m = 0.0003;
  double max_pitch_m = 0.006;
};

struct MeshingReport {
  double pitch_m = 0;
  int nx = 0, ny = 0, nz = 0;
  int raw_vertices = 0;  // marching-cubes output before decimation
  int vertices = 0, faces = 0;
  double seconds = 0;
  std::string summary() const;
};

// Samples the field on a padded grid (pitch from a coarse calibration pass and the thinnest
// feature), extracts the zero level by geom::marching_cubes, labels every vertex with the
// dominant part, then decimates to the target (decimate(), label boundaries kept).
// Output: closed, manifold, outward, labels.size() == #V.
// \pre shape.bounds() is finite and non-empty
geom::Mesh mesh_implicit(const Implicit& shape, const MeshingOptions& options = {}, MeshingReport* report = nullptr);

}  // namespace oakink::oak
