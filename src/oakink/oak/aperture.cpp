#include "oakink/oak/aperture.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Eigenvalues>

#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"

namespace oakink::oak {

namespace {

// Inside the closed mesh: the parity of crossings, the majority of three skew directions.
bool inside(const geom::Bvh& bvh, const geom::Vec3& p) {
  static const geom::Vec3 dirs[3] = {geom::Vec3(0.577, 0.591, 0.563).normalized(),
                                     geom::Vec3(-0.612, 0.419, 0.671).normalized(),
                                     geom::Vec3(0.233, -0.861, 0.452).normalized()};
  int odd = 0;
  for (const auto& d : dirs) odd += bvh.count_intersections(p, d) % 2;
  return odd >= 2;
}

struct Rays {
  bool enclosed = false;
  std::vector<double> t;  // hit distance per ray
  int on_part = 0;        // rays whose first hit is on the part
  geom::Vec3 mean = geom::Vec3::Zero();  // mean hit point
};

Rays cast(const geom::Bvh& bvh, const std::vector<char>& face_on_part, const geom::Vec3& c, const geom::Vec3& u,
          const geom::Vec3& v, const ApertureOptions& o) {
  Rays r;
  r.t.resize(std::size_t(o.rays));
  for (int k = 0; k < o.rays; ++k) {
    const double a = 2 * std::numbers::pi * k / o.rays;
    const geom::Vec3 d = std::cos(a) * u + std::sin(a) * v;
    const geom::RayHit h = bvh.intersect(c, d, 1e-7, o.reach_m);
    if (!h.hit) return r;  // an open side
    r.t[std::size_t(k)] = h.t;
    r.mean += c + h.t * d;
    r.on_part += face_on_part[std::size_t(h.face)];
  }
  r.mean /= double(o.rays);
  r.enclosed = true;
  return r;
}

}  // namespace

Aperture part_aperture(const Object& object, int part, const ApertureOptions& o) {
  require(part >= 0 && std::size_t(part) < object.parts.size(), "part_aperture: part index out of range");
  require(o.rays >= 4 && o.reach_m > 0 && o.min_radius_m >= 0 && o.inner_beyond_m >= 0,
          "part_aperture: needs rays >= 4, reach_m > 0, min_radius_m >= 0 and inner_beyond_m >= 0");
  Aperture ap;
  const geom::Mesh& mesh = object.mesh;
  const auto& ids = object.parts[std::size_t(part)].vertices;
  if (ids.size() < 20 || mesh.num_faces() == 0) return ap;
  // 1. The part's plane.
  geom::Vec3 c0 = geom::Vec3::Zero();
  for (int i : ids) c0 += mesh.vertex(i);
  c0 /= double(ids.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int i : ids) {
    const geom::Vec3 d = mesh.vertex(i) - c0;
    C += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  geom::Vec3 axis = es.eigenvectors().col(0).normalized();
  int big = 0;
  axis.cwiseAbs().maxCoeff(&big);
  if (axis[big] < 0) axis = -axis;  // a sign convention
  const geom::Vec3 u = es.eigenvectors().col(2).normalized();
  const geom::Vec3 v = axis.cross(u);
  // 2. Enclosed in the plane, from the centroid and then from the middle of the hits.
  std::vector<char> member(std::size_t(mesh.num_vertices()), 0);
  for (int i : ids) member[std::size_t(i)] = 1;
  std::vector<char> face_on_part(std::size_t(mesh.num_faces()), 0);
  for (int f = 0; f < mesh.num_faces(); ++f)
    face_on_part[std::size_t(f)] = member[std::size_t(mesh.F(f, 0))] || member[std::size_t(mesh.F(f, 1))] ||
                                   member[std::size_t(mesh.F(f, 2))];
  const geom::Bvh bvh(mesh);
  geom::Vec3 c = c0;
  Rays rays;
  for (int round = 0; round < 3; ++round) {
    if (inside(bvh, c)) break;
    Rays r = cast(bvh, face_on_part, c, u, v, o);
    if (!r.enclosed || 2 * r.on_part < o.rays) break;
    rays = std::move(r);
    ap.centre = c;
    geom::Vec3 next = rays.mean - (rays.mean - c).dot(axis) * axis;
    if ((next - c).norm() < 1e-4) break;
    c = next;
  }
  if (!rays.enclosed) return ap;
  const auto [lo, hi] = std::minmax_element(rays.t.begin(), rays.t.end());
  if (*lo < o.min_radius_m) return ap;
  ap.found = true;
  ap.axis = axis;
  ap.u = u;
  ap.radius_m = *lo;
  ap.extent_m = *hi;
  ap.rim_m = rays.t;
  for (int k = 0; k < o.rays; ++k)
    ap.span_m = std::max(ap.span_m, rays.t[std::size_t(k)] + rays.t[std::size_t((k + o.rays / 2) % o.rays)]);
  // 3. The inner face.
  geom::MatX3d N = mesh.N.rows() == mesh.V.rows() ? mesh.N : geom::vertex_normals(mesh);
  const double cos60 = 0.5;
  for (int i : ids) {
    geom::Vec3 w = ap.centre - mesh.vertex(i);
    w -= w.dot(axis) * axis;
    const double r = w.norm();
    if (r < 1e-9 || r > ap.extent_m + o.inner_beyond_m) continue;
    if (N.row(i).dot(w / r) > cos60) ap.inner_vertices.push_back(i);
  }
  return ap;
}

bool passes_through(const Aperture& ap, const geom::Vec3& a, const geom::Vec3& b, double margin_m) {
  if (!ap.found || ap.rim_m.empty()) return false;
  const double da = (a - ap.centre).dot(ap.axis), db = (b - ap.centre).dot(ap.axis);
  if (da * db > 0 || da == db) return false;
  const geom::Vec3 p = a + (b - a) * (da / (da - db));
  const geom::Vec3 w = p - ap.centre;
  const geom::Vec3 v = ap.axis.cross(ap.u);
  const double r = std::hypot(w.dot(ap.u), w.dot(v));
  double angle = std::atan2(w.dot(v), w.dot(ap.u));
  if (angle < 0) angle += 2 * std::numbers::pi;
  const int n = int(ap.rim_m.size());
  const double s = angle / (2 * std::numbers::pi) * n;
  const int k = int(std::floor(s)) % n;
  const double f = s - std::floor(s);
  const double rim = (1 - f) * ap.rim_m[std::size_t(k)] + f * ap.rim_m[std::size_t((k + 1) % n)];
  return r < rim - margin_m;
}

}  // namespace oakink::oak
