#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/geom/marching_cubes.hpp"

using namespace oakink::geom;

namespace {

Grid3 sample_grid(const Vec3& lo, double pitch, int n, const std::function<double(const Vec3&)>& f) {
  Grid3 g;
  g.origin = lo;
  g.pitch = pitch;
  g.nx = g.ny = g.nz = n;
  g.values.resize(std::size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) g.values[g.index(i, j, k)] = f(g.point(i, j, k));
  return g;
}

// Edge-face incidence computed here, independently of the library's checks.
struct Topo {
  bool closed = true;         // every undirected edge in exactly two faces
  bool oriented = true;       // ... once in each direction
  bool vertex_manifold = true;  // every vertex's link is one cycle
  int edges = 0;
  int components = 0;
  int euler = 0;
  int degenerate = 0;  // faces of (numerically) zero area or repeated indices
};

Topo topology(const Mesh& m) {
  Topo t;
  std::map<std::pair<int, int>, int> directed;
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) ++directed[{m.F(f, c), m.F(f, (c + 1) % 3)}];
  std::set<std::pair<int, int>> undirected;
  for (const auto& [e, n] : directed) {
    undirected.insert({std::min(e.first, e.second), std::max(e.first, e.second)});
    if (n != 1) t.oriented = false;
    auto rev = directed.find({e.second, e.first});
    if (rev == directed.end() || rev->second != 1 || n != 1) t.closed = false;
  }
  t.edges = int(undirected.size());
  // Vertex links: for face (a, b, c) the link of a holds b -> c.
  std::vector<std::map<int, int>> link(m.num_vertices());
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) link[m.F(f, c)][m.F(f, (c + 1) % 3)] = m.F(f, (c + 2) % 3);
  int used = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (link[v].empty()) continue;
    ++used;
    int start = link[v].begin()->first, cur = start, steps = 0;
    do {
      auto it = link[v].find(cur);
      if (it == link[v].end()) break;
      cur = it->second;
      ++steps;
    } while (cur != start && steps <= int(link[v].size()));
    if (cur != start || steps != int(link[v].size())) t.vertex_manifold = false;
  }
  std::vector<int> parent(m.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 1; c < 3; ++c) parent[find(m.F(f, 0))] = find(m.F(f, c));
  std::set<int> roots;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (!link[v].empty()) roots.insert(find(v));
  t.components = int(roots.size());
  t.euler = used - t.edges + m.num_faces();
  for (int f = 0; f < m.num_faces(); ++f) {
    Vec3 a, b, c;
    m.triangle(f, a, b, c);
    if (m.F(f, 0) == m.F(f, 1) || m.F(f, 1) == m.F(f, 2) || m.F(f, 0) == m.F(f, 2) ||
        (b - a).cross(c - a).norm() == 0.0)
      ++t.degenerate;
  }
  return t;
}

double volume(const Mesh& m) {
  double v = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    Vec3 a, b, c;
    m.triangle(f, a, b, c);
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

double area(const Mesh& m) {
  double s = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    Vec3 a, b, c;
    m.triangle(f, a, b, c);
    s += 0.5 * (b - a).cross(c - a).norm();
  }
  return s;
}

void expect_closed_manifold(const Mesh& m) {
  const Topo t = topology(m);
  EXPECT_TRUE(t.closed);
  EXPECT_TRUE(t.oriented);
  EXPECT_TRUE(t.vertex_manifold);
  EXPECT_EQ(t.degenerate, 0);
}

}  // namespace

TEST(MarchingCubes, SphereVolumeAreaOrientation) {
  const double r = 0.5;
  const Grid3 g = sample_grid(Vec3::Constant(-0.7), 1.4 / 63, 64, [&](const Vec3& p) { return p.norm() - r; });
  const Mesh m = marching_cubes(g);
  expect_closed_manifold(m);
  const Topo t = topology(m);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, 2);
  const double pi = 3.14159265358979323846;
  EXPECT_GT(volume(m), 0);
  EXPECT_NEAR(volume(m), 4.0 / 3.0 * pi * r * r * r, 0.005 * 4.0 / 3.0 * pi * r * r * r);
  EXPECT_NEAR(area(m), 4 * pi * r * r, 0.01 * 4 * pi * r * r);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_NEAR(m.V.row(v).norm(), r, 0.01 * r);
}

TEST(MarchingCubes, TorusHasGenusOne) {
  const double R = 0.5, rr = 0.2;
  auto torus = [&](const Vec3& p) {
    const double q = std::hypot(p.x(), p.y()) - R;
    return std::hypot(q, p.z()) - rr;
  };
  const Grid3 g = sample_grid(Vec3::Constant(-0.8), 1.6 / 63, 64, torus);
  const Mesh m = marching_cubes(g);
  expect_closed_manifold(m);
  const Topo t = topology(m);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, 0);
  const double pi = 3.14159265358979323846;
  const double exact = 2 * pi * pi * R * rr * rr;
  EXPECT_NEAR(volume(m), exact, 0.01 * exact);
}

TEST(MarchingCubes, TwoSpheresTwoComponents) {
  auto f = [](const Vec3& p) {
    return std::min((p - Vec3(-0.4, 0, 0)).norm() - 0.3, (p - Vec3(0.45, 0.1, 0)).norm() - 0.25);
  };
  const Grid3 g = sample_grid(Vec3::Constant(-0.8), 1.6 / 47, 48, f);
  const Mesh m = marching_cubes(g);
  expect_closed_manifold(m);
  const Topo t = topology(m);
  EXPECT_EQ(t.components, 2);
  EXPECT_EQ(t.euler, 4);
  EXPECT_GT(volume(m), 0);
}

TEST(MarchingCubes, RandomFieldsAreAlwaysClosedManifolds) {
  for (int seed = 0; seed < 6; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    std::uniform_int_distribution<int> q(-1, 1);
    const int n = 18;
    // Odd seeds use values in {-1, 0, 1} so that many samples sit exactly on the iso level.
    Grid3 g = sample_grid(Vec3(0.1, -0.2, 0.3), 0.05 + 0.01 * seed, n, [&](const Vec3&) {
      return seed % 2 ? double(q(rng)) : u(rng);
    });
    // Outside on the border so the surface cannot be cut open by the grid box.
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          if (i == 0 || j == 0 || k == 0 || i == n - 1 || j == n - 1 || k == n - 1)
            g.values[g.index(i, j, k)] = 1.0;
    const Mesh m = marching_cubes(g, 0.0);
    ASSERT_GT(m.num_faces(), 100) << "seed " << seed;
    SCOPED_TRACE("seed " + std::to_string(seed));
    expect_closed_manifold(m);
    EXPECT_GT(volume(m), 0);
  }
}

TEST(MarchingCubes, VerticesAreSharedAndOnTheirEdges) {
  const Grid3 g = sample_grid(Vec3::Constant(-1), 2.0 / 23, 24, [](const Vec3& p) {
    return p.squaredNorm() - 0.6 * 0.6;
  });
  const Mesh m = marching_cubes(g);
  std::set<std::array<double, 3>> unique;
  for (int v = 0; v < m.num_vertices(); ++v) unique.insert({m.V(v, 0), m.V(v, 1), m.V(v, 2)});
  EXPECT_EQ(int(unique.size()), m.num_vertices());
  // Every vertex lies on a grid edge, face diagonal or cube diagonal (the Kuhn edges): in
  // cell coordinates its non-zero fractional parts are all equal.
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3 local = (m.V.row(v).transpose() - g.origin) / g.pitch;
    std::vector<double> frac;
    for (int c = 0; c < 3; ++c) {
      const double fr = local[c] - std::floor(local[c] + 1e-9);
      if (fr > 1e-9) frac.push_back(fr);
    }
    ASSERT_FALSE(frac.empty());
    for (double fr : frac) EXPECT_NEAR(fr, frac[0], 1e-9);
  }
}

TEST(MarchingCubes, IsoLevelAndThreadSplitGiveTheSameSurface) {
  // A tall grid is split into several z-slabs; the result must still be one closed sphere.
  Grid3 g;
  g.origin = Vec3(-0.6, -0.6, -0.6);
  g.pitch = 0.6 / 15;
  g.nx = g.ny = 31;
  g.nz = 200;
  g.values.resize(std::size_t(g.nx) * g.ny * g.nz);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Vec3 p = g.point(i, j, k);
        // A long capsule along z, so each slab seam is crossed by the surface.
        const double z = std::clamp(p.z(), 0.0, 6.5);
        g.values[g.index(i, j, k)] = (p - Vec3(0, 0, z)).norm();
      }
  const Mesh m = marching_cubes(g, 0.4);
  expect_closed_manifold(m);
  const Topo t = topology(m);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, 2);
  const double pi = 3.14159265358979323846;
  const double exact = 4.0 / 3.0 * pi * 0.064 + pi * 0.16 * 6.5;
  EXPECT_NEAR(volume(m), exact, 0.01 * exact);
}

TEST(MarchingCubes, RejectsBadGrids) {
  Grid3 g;
  g.nx = g.ny = g.nz = 1;
  g.pitch = 1;
  g.values = {0.0};
  EXPECT_THROW(marching_cubes(g), oakink::InvalidInputError);
  g.nx = g.ny = g.nz = 2;
  g.values.assign(7, 0.0);
  EXPECT_THROW(marching_cubes(g), oakink::InvalidInputError);
  g.values.assign(8, 1.0);
  g.values[3] = std::nan("");
  EXPECT_THROW(marching_cubes(g), oakink::InvalidInputError);
  g.values.assign(8, 1.0);
  EXPECT_EQ(marching_cubes(g).num_faces(), 0);
}
