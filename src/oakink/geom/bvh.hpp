#pragma once
// Bounding volume hierarchy over the triangles of a mesh: closest point and ray queries.
#include <limits>
#include <memory>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

struct ClosestPoint {
  Vec3 point = Vec3::Zero();  // closest point on the surface (m)
  int face = -1;              // triangle index; -1 when nothing was found (max_distance_m)
  Vec3 barycentric = Vec3::Zero();  // weights of F(face, 0..2), summing to 1
  double distance = 0;        // unsigned distance (m); +infinity when face == -1
};

struct RayHit {
  bool hit = false;
  double t = 0;  // ray parameter: point = origin + t * direction
  int face = -1;
  Vec3 barycentric = Vec3::Zero();  // weights of F(face, 0..2)
};

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
// Degenerate triangles (collinear or coincident corners) are handled as their edges; a weight
// is exactly 0 when the point lies on the opposite edge, exactly 1 at a corner. face is 0.
ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// Immutable after construction; queries are thread-safe. Keeps a copy of V and F.
// Binned-SAH tree in one flat array, at most 4 triangles per leaf.
// Ray tests are watertight (Woop et al. 2013) with a consistent tie rule on shared edges and
// vertices, so a ray through an edge of a closed mesh is counted exactly once.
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

  // The tree, for algorithms that walk it (e.g. fast winding numbers). nodes()[0] is the root.
  // A node is a leaf when count > 0 and holds faces leaf_faces()[first, first + count);
  // otherwise its children are node + 1 and `first`.
  struct Node {
    AABB box;
    int first = 0;
    int count = 0;
  };
  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<int>& leaf_faces() const { return order_; }

 private:
  struct Triangle {  // corners, stored in leaf order for cache-friendly traversal
    Vec3 a, b, c;
  };
  int build(int begin, int end, int depth, const std::vector<Vec3>& centroids,
            const std::vector<AABB>& face_boxes);
  MatX3d V_;
  MatX3i F_;
  std::vector<Node> nodes_;
  std::vector<int> order_;  // triangle indices, grouped by leaf
  std::vector<Triangle> tris_;  // tris_[i] = corners of face order_[i]
};

}  // namespace oakink::geom
