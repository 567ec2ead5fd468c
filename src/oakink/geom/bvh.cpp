#include "oakink/geom/bvh.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "oakink/core/errors.hpp"

namespace oakink::geom {

namespace {

constexpr int kMaxLeafSize = 4;
constexpr int kSahBins = 16;
// Below this depth the tree uses SAH; deeper it splits at the median, which bounds the depth
// (and the traversal stacks below) by kMaxSahDepth + log2(#F).
constexpr int kMaxSahDepth = 48;
constexpr int kStackSize = 128;

double surface_area(const AABB& box) {
  if (!box.valid()) return 0;
  Vec3 e = box.extent();
  return 2 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
}

// Closest point on segment [a, b] to p; t is the weight of b.
void closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, Vec3& point, double& t) {
  Vec3 ab = b - a;
  double len2 = ab.squaredNorm();
  t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  point = a + t * ab;
}

// Closest point of the three edges, for triangles too thin for the region tests.
void closest_on_degenerate_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                    Vec3& point, Vec3& bary) {
  Vec3 q;
  double t;
  closest_on_segment(p, a, b, q, t);
  point = q;
  bary = Vec3(1 - t, t, 0);
  double best = (p - q).squaredNorm();
  closest_on_segment(p, b, c, q, t);
  if (double d = (p - q).squaredNorm(); d < best) {
    best = d;
    point = q;
    bary = Vec3(0, 1 - t, t);
  }
  closest_on_segment(p, c, a, q, t);
  if (double d = (p - q).squaredNorm(); d < best) {
    point = q;
    bary = Vec3(t, 0, 1 - t);
  }
}

// Ericson 5.1.5: Voronoi-region tests, then the projection onto the plane.
void closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& point,
                         Vec3& bary) {
  const Vec3 ab = b - a, ac = c - a;
  const double lmax = std::max({ab.squaredNorm(), ac.squaredNorm(), (c - b).squaredNorm()});
  // |ab x ac|^2 relative to the longest edge^4: a sine of ~1e-12 is treated as collinear,
  // where the region tests below would divide by (near) zero.
  if (ab.cross(ac).squaredNorm() <= 1e-24 * lmax * lmax) {
    closest_on_degenerate_triangle(p, a, b, c, point, bary);
    return;
  }
  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    point = a;
    bary = Vec3(1, 0, 0);
    return;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    point = b;
    bary = Vec3(0, 1, 0);
    return;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    point = a + v * ab;
    bary = Vec3(1 - v, v, 0);
    return;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    point = c;
    bary = Vec3(0, 0, 1);
    return;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    point = a + w * ac;
    bary = Vec3(1 - w, 0, w);
    return;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    point = b + w * (c - b);
    bary = Vec3(0, 1 - w, w);
    return;
  }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  if (!std::isfinite(v) || !std::isfinite(w)) {
    closest_on_degenerate_triangle(p, a, b, c, point, bary);
    return;
  }
  point = a + v * ab + w * ac;
  bary = Vec3(1 - v - w, v, w);
}

// Ray set up for the watertight test (Woop, Benthin, Wald 2013): the dominant axis becomes z
// and the ray is sheared onto the +z axis through the origin.
struct PreparedRay {
  Vec3 origin, inv_direction;
  std::array<bool, 3> zero{};
  int kx = 0, ky = 1, kz = 2;
  double sx = 0, sy = 0, sz = 0;

  PreparedRay(const Vec3& o, const Vec3& d) : origin(o) {
    d.cwiseAbs().maxCoeff(&kz);
    kx = (kz + 1) % 3;
    ky = (kx + 1) % 3;
    if (d[kz] < 0) std::swap(kx, ky);  // keeps the winding of triangles
    sx = d[kx] / d[kz];
    sy = d[ky] / d[kz];
    sz = 1 / d[kz];
    for (int k = 0; k < 3; ++k) {
      inv_direction[k] = 1 / d[k];
      zero[k] = !std::isfinite(inv_direction[k]);
    }
  }

  // Entry parameter of the box along the ray, clipped to [t_min, t_max]; false when missed.
  bool hits_box(const AABB& box, double t_min, double t_max, double* t_enter) const {
    for (int k = 0; k < 3; ++k) {
      if (zero[k]) {
        if (origin[k] < box.min[k] || origin[k] > box.max[k]) return false;
        continue;
      }
      double t0 = (box.min[k] - origin[k]) * inv_direction[k];
      double t1 = (box.max[k] - origin[k]) * inv_direction[k];
      if (t0 > t1) std::swap(t0, t1);
      // Conservative by a few ulps so that the triangle test, not the box, decides edge cases.
      t0 -= 1e-12 * std::abs(t0);
      t1 += 1e-12 * std::abs(t1);
      t_min = std::max(t_min, t0);
      t_max = std::min(t_max, t1);
      if (t_min > t_max) return false;
    }
    *t_enter = t_min;
    return true;
  }
};

// Edge function E(P, Q) = Qx Py - Qy Px, evaluated with the endpoints in a canonical order so
// that E(Q, P) == -E(P, Q) bit for bit (also under FMA contraction): the two triangles sharing
// an edge then agree exactly on which side of it the ray passes.
inline double edge_function(double px, double py, double qx, double qy) {
  if (px < qx || (px == qx && py < qy)) return qx * py - qy * px;
  return -(px * qy - py * qx);
}

// Tie rule for a ray exactly on edge P -> Q of a positively oriented (projected) triangle:
// exactly one of the directions P -> Q and Q -> P owns it (the "top-left" rule of rasterisers).
inline bool owns_edge(double px, double py, double qx, double qy) {
  const double dx = qx - px, dy = qy - py;
  return dy > 0 || (dy == 0 && dx > 0);
}

// Watertight ray-triangle test; t is the ray parameter of the hit (any sign).
bool ray_triangle(const PreparedRay& r, const Vec3& a, const Vec3& b, const Vec3& c, double* t,
                  Vec3* bary) {
  const Vec3 A = a - r.origin, B = b - r.origin, C = c - r.origin;
  const double ax = A[r.kx] - r.sx * A[r.kz], ay = A[r.ky] - r.sy * A[r.kz];
  const double bx = B[r.kx] - r.sx * B[r.kz], by = B[r.ky] - r.sy * B[r.kz];
  const double cx = C[r.kx] - r.sx * C[r.kz], cy = C[r.ky] - r.sy * C[r.kz];
  double u = edge_function(bx, by, cx, cy);
  double v = edge_function(cx, cy, ax, ay);
  double w = edge_function(ax, ay, bx, by);
  if ((u < 0 || v < 0 || w < 0) && (u > 0 || v > 0 || w > 0)) return false;
  double det = u + v + w;
  if (det == 0) return false;  // ray parallel to the plane, or a degenerate projection
  const bool flip = det < 0;
  if (flip) {
    u = -u;
    v = -v;
    w = -w;
    det = -det;
  }
  auto owns = [flip](double px, double py, double qx, double qy) {
    return flip ? owns_edge(qx, qy, px, py) : owns_edge(px, py, qx, qy);
  };
  if (u == 0 && !owns(bx, by, cx, cy)) return false;
  if (v == 0 && !owns(cx, cy, ax, ay)) return false;
  if (w == 0 && !owns(ax, ay, bx, by)) return false;
  const double az = r.sz * A[r.kz], bz = r.sz * B[r.kz], cz = r.sz * C[r.kz];
  *t = (u * az + v * bz + w * cz) / det;
  *bary = Vec3(u, v, w) / det;
  return true;
}

}  // namespace

ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  ClosestPoint out;
  closest_on_triangle(p, a, b, c, out.point, out.barycentric);
  out.face = 0;
  out.distance = (p - out.point).norm();
  return out;
}

Bvh::Bvh(const Mesh& mesh) : V_(mesh.V), F_(mesh.F) {
  require(mesh.num_faces() > 0, "Bvh: the mesh has no faces; a BVH needs at least one triangle");
  validate(mesh, "Bvh mesh");
  const int nf = mesh.num_faces();
  std::vector<Vec3> centroids(nf);
  std::vector<AABB> face_boxes(nf);
  for (int f = 0; f < nf; ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    centroids[f] = (a + b + c) / 3;
    face_boxes[f].extend(a);
    face_boxes[f].extend(b);
    face_boxes[f].extend(c);
  }
  order_.resize(nf);
  for (int f = 0; f < nf; ++f) order_[f] = f;
  nodes_.reserve(std::size_t(2) * nf);
  build(0, nf, 0, centroids, face_boxes);
  tris_.resize(nf);
  for (int i = 0; i < nf; ++i) mesh.triangle(order_[i], tris_[i].a, tris_[i].b, tris_[i].c);
}

int Bvh::build(int begin, int end, int depth, const std::vector<Vec3>& centroids,
               const std::vector<AABB>& face_boxes) {
  const int node = int(nodes_.size());
  nodes_.emplace_back();
  AABB box, cbox;
  for (int i = begin; i < end; ++i) {
    box.extend(face_boxes[order_[i]]);
    cbox.extend(centroids[order_[i]]);
  }
  nodes_[node].box = box;
  const int n = end - begin;
  auto make_leaf = [&] {
    nodes_[node].first = begin;
    nodes_[node].count = n;
    return node;
  };
  if (n <= 4) return make_leaf();

  // Binned SAH (Wald 2007): cost = 1 (traversal) + sum over children of area ratio * count.
  int best_axis = -1, best_bin = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  const double area = surface_area(box);
  if (depth < kMaxSahDepth && area > 0) {
    for (int axis = 0; axis < 3; ++axis) {
      const double lo = cbox.min[axis], extent = cbox.max[axis] - lo;
      if (!(extent > 0)) continue;
      std::array<int, kSahBins> counts{};
      std::array<AABB, kSahBins> boxes;
      const double scale = kSahBins / extent;
      for (int i = begin; i < end; ++i) {
        int bin = std::min(kSahBins - 1, int((centroids[order_[i]][axis] - lo) * scale));
        ++counts[bin];
        boxes[bin].extend(face_boxes[order_[i]]);
      }
      std::array<double, kSahBins> left_cost{};
      AABB acc;
      int count = 0;
      for (int bin = 0; bin < kSahBins - 1; ++bin) {
        acc.extend(boxes[bin]);
        count += counts[bin];
        left_cost[bin] = count * surface_area(acc);
      }
      acc = AABB();
      count = 0;
      for (int bin = kSahBins - 1; bin > 0; --bin) {
        acc.extend(boxes[bin]);
        count += counts[bin];
        const int left_count = n - count;
        if (left_count == 0 || count == 0) continue;
        const double cost = 1 + (left_cost[bin - 1] + count * surface_area(acc)) / area;
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = axis;
          best_bin = bin - 1;  // split after this bin
        }
      }
    }
  }
  if (n <= kMaxLeafSize && !(best_cost < n)) return make_leaf();

  int mid;
  if (best_axis >= 0) {
    const double lo = cbox.min[best_axis];
    const double scale = kSahBins / (cbox.max[best_axis] - lo);
    auto* split = std::partition(order_.data() + begin, order_.data() + end, [&](int f) {
      return std::min(kSahBins - 1, int((centroids[f][best_axis] - lo) * scale)) <= best_bin;
    });
    mid = int(split - order_.data());
  } else {
    // No SAH split (coincident centroids or too deep): median along the widest axis.
    int axis;
    cbox.extent().maxCoeff(&axis);
    mid = begin + n / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](int f, int g) { return centroids[f][axis] < centroids[g][axis]; });
  }
  build(begin, mid, depth + 1, centroids, face_boxes);
  const int right = build(mid, end, depth + 1, centroids, face_boxes);
  nodes_[node].first = right;
  nodes_[node].count = 0;
  return node;
}

AABB Bvh::bounds() const { return nodes_[0].box; }

ClosestPoint Bvh::closest_point(const Vec3& p, double max_distance_m) const {
  ClosestPoint out;
  out.distance = std::numeric_limits<double>::infinity();
  // Faces at exactly max_distance_m are kept: start just above its square.
  double best2 = std::isfinite(max_distance_m)
                     ? std::nextafter(max_distance_m * max_distance_m, std::numeric_limits<double>::infinity())
                     : std::numeric_limits<double>::infinity();
  int best = -1;
  Vec3 best_point = Vec3::Zero(), best_bary = Vec3::Zero();

  std::array<std::pair<int, double>, kStackSize> stack;
  int top = 0;
  const double root_d2 = nodes_[0].box.squared_distance(p);
  if (root_d2 < best2) stack[top++] = {0, root_d2};
  Vec3 q, bary;
  while (top > 0) {
    const auto [index, d2] = stack[--top];
    if (d2 >= best2) continue;
    const Node& node = nodes_[index];
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Triangle& tri = tris_[i];
        closest_on_triangle(p, tri.a, tri.b, tri.c, q, bary);
        const double e2 = (p - q).squaredNorm();
        if (e2 < best2) {
          best2 = e2;
          best = i;
          best_point = q;
          best_bary = bary;
        }
      }
      continue;
    }
    // Visit the nearer child first: it usually shrinks best2 enough to skip the other.
    int near = index + 1, far = node.first;
    double dn = nodes_[near].box.squared_distance(p), df = nodes_[far].box.squared_distance(p);
    if (df < dn) {
      std::swap(near, far);
      std::swap(dn, df);
    }
    if (df < best2) stack[top++] = {far, df};
    if (dn < best2) stack[top++] = {near, dn};
  }
  if (best >= 0) {
    out.face = order_[best];
    out.point = best_point;
    out.barycentric = best_bary;
    out.distance = (p - best_point).norm();
  }
  return out;
}

RayHit Bvh::intersect(const Vec3& origin, const Vec3& direction, double t_min, double t_max) const {
  RayHit out;
  if (!(direction.squaredNorm() > 0) || !origin.allFinite() || !direction.allFinite() || t_min > t_max)
    return out;
  const PreparedRay ray(origin, direction);
  double best_t = t_max;
  std::array<std::pair<int, double>, kStackSize> stack;
  int top = 0;
  double t_enter;
  if (ray.hits_box(nodes_[0].box, t_min, best_t, &t_enter)) stack[top++] = {0, t_enter};
  double t;
  Vec3 bary;
  while (top > 0) {
    const auto [index, entry] = stack[--top];
    if (entry > best_t) continue;
    const Node& node = nodes_[index];
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Triangle& tri = tris_[i];
        if (ray_triangle(ray, tri.a, tri.b, tri.c, &t, &bary) && t >= t_min && t <= best_t &&
            (!out.hit || t < out.t)) {
          out.hit = true;
          out.t = t;
          out.face = order_[i];
          out.barycentric = bary;
          best_t = t;
        }
      }
      continue;
    }
    double t_left, t_right;
    const bool hit_left = ray.hits_box(nodes_[index + 1].box, t_min, best_t, &t_left);
    const bool hit_right = ray.hits_box(nodes_[node.first].box, t_min, best_t, &t_right);
    if (hit_left && hit_right) {
      if (t_left <= t_right) {
        stack[top++] = {node.first, t_right};
        stack[top++] = {index + 1, t_left};
      } else {
        stack[top++] = {index + 1, t_left};
        stack[top++] = {node.first, t_right};
      }
    } else if (hit_left) {
      stack[top++] = {index + 1, t_left};
    } else if (hit_right) {
      stack[top++] = {node.first, t_right};
    }
  }
  return out;
}

int Bvh::count_intersections(const Vec3& origin, const Vec3& direction) const {
  if (!(direction.squaredNorm() > 0) || !origin.allFinite() || !direction.allFinite()) return 0;
  const PreparedRay ray(origin, direction);
  const double inf = std::numeric_limits<double>::infinity();
  std::array<int, kStackSize> stack;
  int top = 0, count = 0;
  double t_enter, t;
  Vec3 bary;
  if (ray.hits_box(nodes_[0].box, 0, inf, &t_enter)) stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Triangle& tri = tris_[i];
        if (ray_triangle(ray, tri.a, tri.b, tri.c, &t, &bary) && t > 0) ++count;
      }
      continue;
    }
    const int index = int(&node - nodes_.data());
    if (ray.hits_box(nodes_[index + 1].box, 0, inf, &t_enter)) stack[top++] = index + 1;
    if (ray.hits_box(nodes_[node.first].box, 0, inf, &t_enter)) stack[top++] = node.first;
  }
  return count;
}

}  // namespace oakink::geom
