#pragma once
// Closed test shapes with known geometry, in metres (header-only, for tests and benchmarks).
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <vector>

#include "oakink/geom/marching_cubes.hpp"
#include "oakink/geom/mesh.hpp"

namespace oakink::metrics::testing {

// Axis-aligned box [lo, hi], 8 vertices, 12 outward triangles.
inline geom::Mesh box(const geom::Vec3& lo, const geom::Vec3& hi) {
  geom::Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()), ((i & 4) ? hi.z() : lo.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3,  // z = lo
      4, 5, 6, 5, 7, 6,     // z = hi
      0, 1, 4, 1, 5, 4,     // y = lo
      2, 6, 3, 3, 6, 7,     // y = hi
      0, 4, 2, 2, 4, 6,     // x = lo
      1, 3, 5, 3, 7, 5;     // x = hi
  return m;
}

// Icosphere of the given radius: 10 * 4^level + 2 vertices.
inline geom::Mesh sphere(const geom::Vec3& centre, double radius, int level = 3) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<geom::Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                               {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                       {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = std::move(g);
  }
  geom::Mesh m;
  m.V.resize(Eigen::Index(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(Eigen::Index(i)) = (centre + radius * v[i]).transpose();
  m.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) << f[i][0], f[i][1], f[i][2];
  return m;
}

// Signed distance of the capped cylinder {x^2 + y^2 <= r^2, z0 <= z <= z1}.
inline double cylinder_sdf(const geom::Vec3& p, double r, double z0, double z1) {
  const double dx = std::hypot(p.x(), p.y()) - r;
  const double dz = std::max(z0 - p.z(), p.z() - z1);
  return std::hypot(std::max(dx, 0.0), std::max(dz, 0.0)) + std::min(std::max(dx, dz), 0.0);
}

// A mug-like cup standing on z = 0, axis z, open at the top: outer radius r_out, height h,
// cavity of radius r_in from z = floor up. Optionally a ring handle in the xz plane at +x.
struct CupShape {
  double r_out = 0.04, r_in = 0.034, height = 0.10, floor = 0.01;
  bool handle = false;
  double handle_major = 0.025, handle_minor = 0.006;
  double sdf(const geom::Vec3& p) const {
    double d = cylinder_sdf(p, r_out, 0, height);
    if (handle) {
      const double cx = r_out + 0.004, cz = 0.5 * height;
      const double q = std::hypot(p.x() - cx, p.z() - cz) - handle_major;
      d = std::min(d, std::hypot(q, p.y()) - handle_minor);
    }
    return std::max(d, -cylinder_sdf(p, r_in, floor, 1.0));
  }
  // Volume of the solid without the handle (m^3).
  double body_volume() const { return M_PI * (r_out * r_out * height - r_in * r_in * (height - floor)); }
  // A point in the middle of the cavity.
  geom::Vec3 cavity_centre() const { return {0, 0, 0.5 * (floor + height)}; }
};

// Marching cubes of an SDF sampled at `pitch` over [lo, hi] (padded so the mesh closes).
inline geom::Mesh mesh_from_sdf(const std::function<double(const geom::Vec3&)>& sdf, const geom::Vec3& lo,
                                const geom::Vec3& hi, double pitch) {
  geom::Grid3 g;
  g.pitch = pitch;
  g.origin = lo - geom::Vec3::Constant(2 * pitch);
  const geom::Vec3 ext = hi - lo;
  g.nx = int(std::ceil(ext.x() / pitch)) + 5;
  g.ny = int(std::ceil(ext.y() / pitch)) + 5;
  g.nz = int(std::ceil(ext.z() / pitch)) + 5;
  g.values.resize(std::size_t(g.nx) * g.ny * g.nz);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) g.values[g.index(i, j, k)] = sdf(g.point(i, j, k));
  return geom::marching_cubes(g, 0.0);
}

inline geom::Mesh cup_mesh(const CupShape& cup, double pitch = 0.0025) {
  const double reach = cup.handle ? cup.r_out + 0.004 + cup.handle_major + cup.handle_minor : cup.r_out;
  return mesh_from_sdf([&](const geom::Vec3& p) { return cup.sdf(p); }, geom::Vec3(-cup.r_out, -cup.r_out, 0),
                       geom::Vec3(reach, cup.r_out, cup.height), pitch);
}

}  // namespace oakink::metrics::testing
