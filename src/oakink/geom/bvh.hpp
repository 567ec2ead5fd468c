#pragma once
// Bounding volume hierarchy over the triangles of a mesh: closest point and ray queries.
#include <memory>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

struct ClosestPoint {
  Vec3 point = Vec3::Zero();  // closest point on the surface (m)
  int face = -1;              // triangle index
  Vec3 barycentric = Vec3::Zero();  // weights of F(face, 0..2), summing to 1
  double distance = 0;        // unsigned distance (m)
};

struct RayHit {
  bool hit = false;
  double t = 0;  // ray parameter: point = origin + t * direction
  int face = -1;
  Vec3 barycentric = Vec3::Zero();
};

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// Immutable after construction; queries are thread-safe. Keeps a copy of V and F.
class Bvh {
 public:
  // \pre mesh has at least one face and passes validate()
  explicit Bvh(const Mesh& mesh);
  // Closest surface point to p; when max_distance_m is finite, faces farther away are skipped
  // and the result has face == -1 if none is closer.
  ClosestPoint closest_point(const Vec3& p,
                             double max_distance_m = std::numeric_limits<double>::infinity()) const;
  // First intersection along the ray with t in [t_min, t_max]; direction need not be unit.
  RayHit intersect(const Vec3& origin, const Vec3& direction, double t_min = 0,
                   double t_max = std::numeric_limits<double>::infinity()) const;
  // Number of intersections along the whole ray (t > 0), for parity tests.
  int count_intersections(const Vec3& origin, const Vec3& direction) const;
  const MatX3d& vertices() const { return V_; }
  const MatX3i& faces() const { return F_; }
  AABB bounds() const;

 private:
  struct Node {
    AABB box;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int begin = 0, end = 0;     // range in order_ for leaves
  };
  void build(int node, int begin, int end, std::vector<Vec3>& centroids);
  MatX3d V_;
  MatX3i F_;
  std::vector<Node> nodes_;
  std::vector<int> order_;  // triangle indices, grouped by leaf
};

}  // namespace oakink::geom
