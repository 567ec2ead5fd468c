#pragma once
// Analytic test meshes: closed, welded, outward-oriented (counter-clockwise seen from outside).
#include <cmath>
#include <numbers>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom::shapes {

// Axis-aligned box [min, max]: 8 vertices, 12 triangles.
inline Mesh make_box(const Vec3& min, const Vec3& max) {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)  // vertex i has bit 0 -> x, bit 1 -> y, bit 2 -> z at max
    m.V.row(i) << ((i & 1) ? max.x() : min.x()), ((i & 2) ? max.y() : min.y()),
        ((i & 4) ? max.z() : min.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 3, 0, 3, 1,  // z = min (normal -z)
      4, 5, 7, 4, 7, 6,     // z = max
      0, 1, 5, 0, 5, 4,     // y = min
      2, 6, 7, 2, 7, 3,     // y = max
      0, 4, 6, 0, 6, 2,     // x = min
      1, 3, 7, 1, 7, 5;     // x = max
  return m;
}

// UV sphere: n_lat >= 2 latitude bands (two poles), n_lon >= 3 meridians.
// Vertex 0 is the north pole (+z), then rings from north to south, then the south pole.
inline Mesh make_uv_sphere(const Vec3& center, double r, int n_lat, int n_lon) {
  Mesh m;
  const int rings = n_lat - 1;
  m.V.resize(2 + rings * n_lon, 3);
  m.V.row(0) = (center + Vec3(0, 0, r)).transpose();
  for (int i = 0; i < rings; ++i) {
    const double theta = std::numbers::pi * (i + 1) / n_lat;
    for (int j = 0; j < n_lon; ++j) {
      const double phi = 2 * std::numbers::pi * j / n_lon;
      m.V.row(1 + i * n_lon + j) =
          (center + r * Vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                             std::cos(theta)))
              .transpose();
    }
  }
  const int south = 1 + rings * n_lon;
  m.V.row(south) = (center + Vec3(0, 0, -r)).transpose();
  m.F.resize(2 * n_lon * rings, 3);
  auto ring = [&](int i, int j) { return 1 + i * n_lon + (j % n_lon); };
  int f = 0;
  for (int j = 0; j < n_lon; ++j) m.F.row(f++) << 0, ring(0, j), ring(0, j + 1);
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < n_lon; ++j) {
      const int a = ring(i, j), b = ring(i, j + 1), c = ring(i + 1, j), d = ring(i + 1, j + 1);
      m.F.row(f++) << a, c, d;
      m.F.row(f++) << a, d, b;
    }
  for (int j = 0; j < n_lon; ++j) m.F.row(f++) << south, ring(rings - 1, j + 1), ring(rings - 1, j);
  return m;
}

// Torus around the z axis through the origin: major radius R, minor radius r < R,
// n segments around the axis, m around the tube; 2 n m triangles.
inline Mesh make_torus(double R, double r, int n, int m_tube) {
  Mesh m;
  m.V.resize(n * m_tube, 3);
  for (int i = 0; i < n; ++i) {
    const double u = 2 * std::numbers::pi * i / n;
    for (int j = 0; j < m_tube; ++j) {
      const double v = 2 * std::numbers::pi * j / m_tube;
      m.V.row(i * m_tube + j) << (R + r * std::cos(v)) * std::cos(u),
          (R + r * std::cos(v)) * std::sin(u), r * std::sin(v);
    }
  }
  auto idx = [&](int i, int j) { return (i % n) * m_tube + (j % m_tube); };
  m.F.resize(2 * n * m_tube, 3);
  int f = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m_tube; ++j) {
      m.F.row(f++) << idx(i, j), idx(i + 1, j), idx(i + 1, j + 1);
      m.F.row(f++) << idx(i, j), idx(i + 1, j + 1), idx(i, j + 1);
    }
  return m;
}

}  // namespace oakink::geom::shapes
