#pragma once
// Meshes and brute-force references for the render tests.
#include <cmath>
#include <numbers>
#include <optional>

#include "oakink/geom/mesh.hpp"
#include "oakink/render/camera.hpp"

namespace oakink::render::test {

using geom::Mesh;

// UV sphere with poles on +-z, outward (counter-clockwise) faces: 2 n_lon (n_lat - 1) faces.
inline Mesh uv_sphere(const Vec3& center, double r, int n_lat, int n_lon) {
  Mesh m;
  const int rings = n_lat - 1;
  m.V.resize(2 + rings * n_lon, 3);
  m.V.row(0) = (center + Vec3(0, 0, r)).transpose();
  for (int i = 0; i < rings; ++i) {
    const double theta = std::numbers::pi * (i + 1) / n_lat;
    for (int j = 0; j < n_lon; ++j) {
      const double phi = 2 * std::numbers::pi * j / n_lon;
      const Vec3 d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      m.V.row(1 + i * n_lon + j) = (center + r * d).transpose();
    }
  }
  const int south = 1 + rings * n_lon;
  m.V.row(south) = (center - Vec3(0, 0, r)).transpose();
  m.F.resize(2 * n_lon * rings, 3);
  auto ring = [&](int i, int j) { return 1 + i * n_lon + (j % n_lon); };
  int f = 0;
  for (int j = 0; j < n_lon; ++j) m.F.row(f++) << 0, ring(0, j), ring(0, j + 1);
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < n_lon; ++j) {
      m.F.row(f++) << ring(i, j), ring(i + 1, j), ring(i + 1, j + 1);
      m.F.row(f++) << ring(i, j), ring(i + 1, j + 1), ring(i, j + 1);
    }
  for (int j = 0; j < n_lon; ++j) m.F.row(f++) << south, ring(rings - 1, j + 1), ring(rings - 1, j);
  return m;
}

// Axis-aligned box [lo, hi], 12 outward triangles.
inline Mesh box(const Vec3& lo, const Vec3& hi) {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()), ((i & 4) ? hi.z() : lo.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5;
  return m;
}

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
