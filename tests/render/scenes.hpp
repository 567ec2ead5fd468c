#pragma once
// Meshes and brute-force references for the render tests.
#include <cmath>
#include <numbers>
#include <optional>

#include "geom/shapes.hpp"
#include "oakink/geom/mesh.hpp"
#include "oakink/render/camera.hpp"

namespace oakink::render::test {

using geom::Mesh;

// The shared analytic meshes of tests/geom/shapes.hpp, under the names these tests use.
inline Mesh uv_sphere(const Vec3& center, double r, int n_lat, int n_lon) {
  return geom::shapes::make_uv_sphere(center, r, n_lat, n_lon);
}
inline Mesh box(const Vec3& lo, const Vec3& hi) { return geom::shapes::make_box(lo, hi); }

// Planar quad a, b, c, d (two triangles a b c, a c d).
inline Mesh quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  Mesh m;
  m.V.resize(4, 3);
  m.V << a.transpose(), b.transpose(), c.transpose(), d.transpose();
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  return m;
}

// Camera at the origin looking down +z (camera = world frame).
inline Camera identity_camera(double f, int width, int height) {
  Camera cam;
  cam.intrinsics = {f, f, 0.5 * width, 0.5 * height, width, height};
  return cam;
}

// Distance along a unit ray from o to the triangle (Moller-Trumbore), with the smallest
// barycentric coordinate in `margin`; nullopt when missed.
inline std::optional<double> ray_triangle(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c,
                                          double& margin) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-300) return std::nullopt;
  const Vec3 s = o - a;
  const double u = s.dot(p) / det;
  const Vec3 q = s.cross(e1);
  const double v = d.dot(q) / det;
  const double t = e2.dot(q) / det;
  margin = std::min({u, v, 1 - u - v});
  if (margin < 0) return std::nullopt;
  return t;
}

}  // namespace oakink::render::test
