#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"

using namespace oakink::geom;

namespace {

// Axis-aligned box [lo, lo + size], 8 vertices, 12 outward triangles.
Mesh box(const Vec3& lo = Vec3::Zero(), const Vec3& size = Vec3::Ones()) {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    const Vec3 unit((i == 1 || i == 2 || i == 5 || i == 6) ? 1 : 0, (i == 2 || i == 3 || i == 6 || i == 7) ? 1 : 0, i >= 4 ? 1 : 0);
    m.V.row(i) = (lo + size.cwiseProduct(unit)).transpose();
  }
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5;
  return m;
}

// Icosahedron (circumradius 1) subdivided `levels` times, vertices projected on the unit sphere.
Mesh icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (Vec3& p : v) p.normalize();
  std::vector<Vec3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                          {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                          {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[std::size_t(a)] + v[std::size_t(b)]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<Vec3i> g;
    for (const Vec3i& tri : f) {
      int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.insert(g.end(), {{tri[0], a, c}, {tri[1], b, a}, {tri[2], c, b}, {a, b, c}});
    }
    f = std::move(g);
  }
  Mesh m;
  m.V.resize(Eigen::Index(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(Eigen::Index(i)) = v[i].transpose();
  m.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) = f[i].transpose();
  return m;
}

// UV sphere of radius r: `rings` latitude bands, `segments` longitudes, one vertex per pole.
Mesh uv_sphere(double r, int rings, int segments) {
  Mesh m;
  const int nv = 2 + (rings - 1) * segments;
  m.V.resize(nv, 3);
  m.V.row(0) << 0, 0, r;
  m.V.row(nv - 1) << 0, 0, -r;
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      m.V.row(1 + (i - 1) * segments + j) << r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th);
    }
  std::vector<Vec3i> f;
  auto at = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) {
    f.push_back({0, at(1, j), at(1, j + 1)});
    f.push_back({nv - 1, at(rings - 1, j + 1), at(rings - 1, j)});
    for (int i = 1; i + 1 < rings; ++i) {
      f.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      f.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  m.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) = f[i].transpose();
  return m;
}

Mesh drop_faces(const Mesh& m, const std::vector<int>& drop) {
  Mesh out = m;
  std::vector<int> keep;
  for (int f = 0; f < m.num_faces(); ++f)
    if (std::find(drop.begin(), drop.end(), f) == drop.end()) keep.push_back(f);
  out.F.resize(Eigen::Index(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) out.F.row(Eigen::Index(i)) = m.F.row(keep[i]);
  return out;
}

Mesh append_face(Mesh m, int a, int b, int c) {
  m.F.conservativeResize(m.num_faces() + 1, 3);
  m.F.row(m.num_faces() - 1) << a, b, c;
  return m;
}

}  // namespace

TEST(MeshChecks, UnitCube) {
  Mesh m = box();
  EXPECT_NEAR(surface_area(m), 6.0, 1e-12);
  EXPECT_NEAR(signed_volume(m), 1.0, 1e-12);
  EXPECT_LT((center_of_mass(m) - Vec3(0.5, 0.5, 0.5)).norm(), 1e-12);
  TopologyReport r = check_topology(m);
  EXPECT_EQ(r.vertices, 8);
  EXPECT_EQ(r.faces, 12);
  EXPECT_EQ(r.edges, 18);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.boundary_loops, 0);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.nonmanifold_vertices, 0);
  EXPECT_EQ(r.inconsistent_edges, 0);
  EXPECT_EQ(r.degenerate_faces, 0);
  EXPECT_EQ(r.duplicate_faces, 0);
  EXPECT_EQ(r.components, 1);
  EXPECT_TRUE(r.watertight && r.manifold && r.oriented && r.outward);
  EXPECT_NE(r.summary().find("Watertight"), std::string::npos) << r.summary();
  EXPECT_NE(r.summary().find("facing outward"), std::string::npos) << r.summary();
}

TEST(MeshChecks, ShiftedBoxIntegrals) {
  const Vec3 lo(5, -1, 2), size(2, 3, 4);
  Mesh m = box(lo, size);
  EXPECT_NEAR(surface_area(m), 2 * (6 + 8 + 12), 1e-12);
  EXPECT_NEAR(signed_volume(m), 24.0, 1e-11);
  EXPECT_LT((center_of_mass(m) - (lo + size / 2)).norm(), 1e-12);
  AABB b = bounding_box(m);
  EXPECT_EQ(b.min, lo);
  EXPECT_EQ(b.max, lo + size);
  flip_faces(m);
  EXPECT_NEAR(signed_volume(m), -24.0, 1e-11);
  EXPECT_LT((center_of_mass(m) - (lo + size / 2)).norm(), 1e-12);  // sign cancels
  TopologyReport r = check_topology(m);
  EXPECT_TRUE(r.watertight && r.oriented);
  EXPECT_FALSE(r.outward);
}

TEST(MeshChecks, IcosahedronExactAndSphereLimit) {
  Mesh ico = icosphere(0);
  const double a = 4.0 / std::sqrt(10.0 + 2.0 * std::sqrt(5.0));  // edge for circumradius 1
  EXPECT_NEAR(surface_area(ico), 5.0 * std::sqrt(3.0) * a * a, 1e-12);
  EXPECT_NEAR(signed_volume(ico), 5.0 / 12.0 * (3.0 + std::sqrt(5.0)) * a * a * a, 1e-12);
  Mesh s = icosphere(4);
  TopologyReport r = check_topology(s);
  EXPECT_EQ(r.vertices, 2562);
  EXPECT_EQ(r.vertices - r.edges + r.faces, 2);  // Euler characteristic of a sphere
  EXPECT_TRUE(r.watertight && r.manifold && r.oriented && r.outward);
  EXPECT_NEAR(signed_volume(s), 4.0 / 3.0 * M_PI, 0.005 * 4.0 / 3.0 * M_PI);
  EXPECT_NEAR(surface_area(s), 4.0 * M_PI, 0.005 * 4.0 * M_PI);
  EXPECT_LT(signed_volume(s), 4.0 / 3.0 * M_PI);  // inscribed
  // Centre of mass of a shifted UV sphere is its centre (symmetry).
  Mesh uv = uv_sphere(0.05, 24, 48);
  transform(uv, Eigen::Matrix3d::Identity(), Vec3(0.3, -0.2, 1.0));
  EXPECT_LT((center_of_mass(uv) - Vec3(0.3, -0.2, 1.0)).norm(), 1e-12);
  TopologyReport ru = check_topology(uv);
  EXPECT_TRUE(ru.watertight && ru.manifold && ru.outward);
  EXPECT_NEAR(signed_volume(uv), 4.0 / 3.0 * M_PI * std::pow(0.05, 3), 0.01 * 4.0 / 3.0 * M_PI * std::pow(0.05, 3));
}

TEST(MeshChecks, BoxWithOneSideRemoved) {
  Mesh m = drop_faces(box(), {2, 3});  // the z = 1 square
  TopologyReport r = check_topology(m);
  EXPECT_EQ(r.boundary_edges, 4);
  EXPECT_EQ(r.boundary_loops, 1);
  EXPECT_EQ(r.edges, 17);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.nonmanifold_vertices, 0);
  EXPECT_EQ(r.components, 1);
  EXPECT_FALSE(r.watertight);
  EXPECT_FALSE(r.outward);
  EXPECT_TRUE(r.manifold && r.oriented);
  EXPECT_NE(r.summary().find("4 boundary edges in 1 loop"), std::string::npos) << r.summary();
}

TEST(MeshChecks, FlippedFaceIsInconsistent) {
  Mesh m = box();
  std::swap(m.F(5, 1), m.F(5, 2));
  TopologyReport r = check_topology(m);
  EXPECT_EQ(r.inconsistent_edges, 3);
  EXPECT_FALSE(r.oriented);
  EXPECT_TRUE(r.watertight);
  EXPECT_TRUE(r.manifold);
  EXPECT_FALSE(r.outward);
  EXPECT_NE(r.summary().find("inconsistently oriented (3 edges"), std::string::npos) << r.summary();
}

TEST(MeshChecks, CubesSharingAnEdgeOrAVertex) {
  // Second cube [1,2]x[1,2]x[0,1] touches the first along the edge x = y = 1.
  Mesh a = box(), b = box(Vec3(1, 1, 0));
  Mesh edge = concatenate({&a, &b});
  EXPECT_EQ(weld_vertices(edge), 2);
  TopologyReport r = check_topology(edge);
  EXPECT_EQ(r.nonmanifold_edges, 1);
  EXPECT_EQ(r.nonmanifold_vertices, 2);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.components, 1);  // joined through the shared edge
  EXPECT_FALSE(r.watertight);
  EXPECT_FALSE(r.manifold);
  EXPECT_NEAR(signed_volume(edge), 2.0, 1e-12);
  // Touching at the corner (1,1,1) only: closed, but one non-manifold vertex.
  Mesh c = box(Vec3(1, 1, 1));
  Mesh corner = concatenate({&a, &c});
  EXPECT_EQ(weld_vertices(corner), 1);
  TopologyReport rc = check_topology(corner);
  EXPECT_EQ(rc.nonmanifold_edges, 0);
  EXPECT_EQ(rc.nonmanifold_vertices, 1);
  EXPECT_EQ(rc.components, 2);
  EXPECT_TRUE(rc.watertight);
  EXPECT_FALSE(rc.manifold);
}

TEST(MeshChecks, DegenerateDuplicateAndUnreferenced) {
  Mesh m = box();
  m = append_face(m, 0, 0, 1);  // repeated index: ignored by edge counts
  TopologyReport r = check_topology(m);
  EXPECT_EQ(r.degenerate_faces, 1);
  EXPECT_TRUE(r.watertight);
  EXPECT_EQ(r.components, 1);
  // Zero-area sliver on a new collinear vertex (midpoint of edge 0-1).
  Mesh s = box();
  s.V.conservativeResize(9, 3);
  s.V.row(8) << 0.5, 0, 0;
  s = append_face(s, 0, 1, 8);
  r = check_topology(s);
  EXPECT_EQ(r.degenerate_faces, 1);
  EXPECT_EQ(r.boundary_edges, 2);  // 0-8 and 8-1; 0-1 becomes non-manifold
  EXPECT_EQ(r.nonmanifold_edges, 1);
  // Duplicate face, and a vertex no face uses.
  Mesh d = append_face(box(), 1, 0, 2);  // same set as face 0, other order
  d.V.conservativeResize(9, 3);
  d.V.row(8) << 9, 9, 9;
  r = check_topology(d);
  EXPECT_EQ(r.duplicate_faces, 1);
  EXPECT_EQ(r.unreferenced_vertices, 1);
  EXPECT_EQ(r.nonmanifold_edges, 3);
  EXPECT_NE(r.summary().find("1 unreferenced"), std::string::npos) << r.summary();
}

TEST(MeshChecks, BoundaryEdgesMatchBruteForce) {
  Mesh s = icosphere(2);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<int> drop;
    for (int f = 0; f < s.num_faces(); ++f)
      if (rng() % 5 == 0) drop.push_back(f);
    Mesh m = drop_faces(s, drop);
    std::map<std::pair<int, int>, int> uses;
    for (int f = 0; f < m.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) ++uses[std::minmax(m.F(f, k), m.F(f, (k + 1) % 3))];
    int boundary = 0;
    for (auto& [e, n] : uses) boundary += n == 1;
    TopologyReport r = check_topology(m);
    EXPECT_EQ(r.boundary_edges, boundary);
    EXPECT_EQ(r.edges, int(uses.size()));
    EXPECT_EQ(r.inconsistent_edges, 0);
    EXPECT_EQ(r.nonmanifold_edges, 0);
  }
}

TEST(MeshChecks, ComponentsAndPreconditions) {
  Mesh a = box(), b = box(Vec3(3, 0, 0)), c = icosphere(1);
  Mesh three = concatenate({&a, &b, &c});
  EXPECT_EQ(check_topology(three).components, 3);
  Mesh tri;
  tri.V.resize(3, 3);
  tri.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  tri.F.resize(1, 3);
  tri.F << 0, 1, 2;
  TopologyReport r = check_topology(tri);
  EXPECT_EQ(r.boundary_edges, 3);
  EXPECT_EQ(r.boundary_loops, 1);
  EXPECT_THROW(center_of_mass(tri), oakink::InvalidInputError);  // encloses nothing
  tri.F(0, 2) = 5;
  EXPECT_THROW(check_topology(tri), oakink::InvalidInputError);
  EXPECT_THROW(surface_area(tri), oakink::InvalidInputError);
  TopologyReport empty = check_topology(Mesh{});
  EXPECT_FALSE(empty.watertight);
  EXPECT_EQ(empty.components, 0);
  MatX3d pts(2, 3);
  pts << 1, -2, 3, -1, 5, 0;
  AABB bb = bounding_box(pts);
  EXPECT_EQ(bb.min, Vec3(-1, -2, 0));
  EXPECT_EQ(bb.max, Vec3(1, 5, 3));
  EXPECT_FALSE(bounding_box(MatX3d()).valid());
}
