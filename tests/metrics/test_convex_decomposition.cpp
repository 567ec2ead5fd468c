#include <gtest/gtest.h>

#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/winding.hpp"
#include "oakink/metrics/convex_decomposition.hpp"
#include "oakink/metrics/convex_hull.hpp"
#include "shapes.hpp"

namespace oakink::metrics {
namespace {

using geom::Vec3;

// Inside a closed convex mesh: behind every face plane.
bool inside_convex(const geom::Mesh& m, const Vec3& p, double tol = 0) {
  for (int f = 0; f < m.num_faces(); ++f) {
    Vec3 a, b, c;
    m.triangle(f, a, b, c);
    const Vec3 n = (b - a).cross(c - a);
    if (n.norm() == 0) continue;
    if (n.normalized().dot(p - a) > tol) return false;
  }
  return true;
}

TEST(ConvexHull, CubeCornersAndInteriorPoints) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  geom::MatX3d P(8 + 50, 3);
  for (int i = 0; i < 8; ++i) P.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  for (int i = 8; i < P.rows(); ++i) P.row(i) << u(rng), u(rng), u(rng);
  const auto s = convex_hull_summary(P);
  EXPECT_EQ(s.vertices.rows(), 8);
  EXPECT_NEAR(s.volume_m3, 1.0, 1e-12);
  const geom::Mesh m = convex_hull(P);
  const auto topo = geom::check_topology(m);
  EXPECT_TRUE(topo.watertight);
  EXPECT_TRUE(topo.outward);
  EXPECT_NEAR(geom::signed_volume(m), 1.0, 1e-12);
  EXPECT_TRUE(convex_hull(P.topRows(3)).empty());  // no volume
}

TEST(ConvexDecomposition, ConvexObjectStaysOnePart) {
  const geom::Mesh b = testing::box(Vec3(0, 0, 0), Vec3(0.08, 0.05, 0.03));
  const auto d = convex_decomposition(b);
  ASSERT_EQ(d.parts.size(), 1u);
  // Shrinkwrap moves the voxel hull's corners onto the box surface.
  EXPECT_NEAR(geom::signed_volume(d.parts[0]), 0.08 * 0.05 * 0.03, 0.08 * 0.05 * 0.03 * 0.02);
  EXPECT_TRUE(d.center_of_mass.isApprox(Vec3(0.04, 0.025, 0.015), 1e-2));
  // Inertia of a uniform box per kg: (b^2 + c^2) / 12, ...
  EXPECT_NEAR(d.inertia_per_kg(0, 0), (0.05 * 0.05 + 0.03 * 0.03) / 12, 2e-6);
  EXPECT_NEAR(d.inertia_per_kg(2, 2), (0.08 * 0.08 + 0.05 * 0.05) / 12, 2e-6);
  EXPECT_NEAR(d.inertia_per_kg(0, 1), 0.0, 1e-9);
}

// Fraction of grid points of the object's box inside the object that are inside some part,
// and the fraction of points inside some part that lie outside the object.
void union_coverage(const geom::Mesh& object, const std::vector<geom::Mesh>& parts, double* covered,
                    double* spill) {
  const geom::WindingNumber wn(object);
  const geom::AABB box = [&] {
    geom::AABB b;
    for (int v = 0; v < object.num_vertices(); ++v) b.extend(object.vertex(v));
    return b;
  }();
  const int n = 40;
  int in_object = 0, in_both = 0, in_parts = 0, parts_only = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vec3 p = box.min + box.extent().cwiseProduct(Vec3(i + 0.5, j + 0.5, k + 0.5) / n);
        const bool obj = wn.inside(p);
        bool part = false;
        for (const auto& m : parts) part = part || inside_convex(m, p);
        in_object += obj;
        in_parts += part;
        in_both += obj && part;
        parts_only += part && !obj;
      }
  *covered = double(in_both) / in_object;
  *spill = double(parts_only) / in_parts;
}

TEST(ConvexDecomposition, CupKeepsItsCavityOpen) {
  testing::CupShape cup;
  const geom::Mesh mesh = testing::cup_mesh(cup);
  ASSERT_TRUE(geom::check_topology(mesh).watertight);
  ConvexDecompositionOptions options;
  const auto d = convex_decomposition(mesh, options);
  SCOPED_TRACE(d.report.summary());
  EXPECT_GT(d.parts.size(), 4u);
  EXPECT_LE(int(d.parts.size()), options.max_parts);
  for (const auto& p : d.parts) EXPECT_TRUE(geom::check_topology(p).outward);
  // The cavity's centre, and points half-way to the inner wall, are in no part.
  for (const Vec3& p : {cup.cavity_centre(), Vec3(0.017, 0, 0.06), Vec3(0, -0.017, 0.03), Vec3(-0.012, 0.012, 0.08)})
    for (const auto& part : d.parts) EXPECT_FALSE(inside_convex(part, p)) << p.transpose();
  // The parts cover the solid and spill little out of it; a single hull would fill the cavity.
  double covered = 0, spill = 0;
  union_coverage(mesh, d.parts, &covered, &spill);
  EXPECT_GT(covered, 0.85);  // 0.93 measured: most of the solid, not a number to the last %
  EXPECT_LT(spill, 0.15);
  const double solid = cup.body_volume();
  EXPECT_NEAR(d.report.object_volume_m3, solid, 0.05 * solid);
  EXPECT_GT(d.report.single_hull_volume_m3, 2.5 * solid);
  const auto hull = single_convex_hull(mesh, options);
  ASSERT_EQ(hull.parts.size(), 1u);
  EXPECT_TRUE(inside_convex(hull.parts[0], cup.cavity_centre()));
}

TEST(ConvexDecomposition, IsDeterministic) {
  testing::CupShape cup;
  cup.handle = true;
  const geom::Mesh mesh = testing::cup_mesh(cup, 0.003);
  ConvexDecompositionOptions options;
  options.resolution = 32;
  const auto a = convex_decomposition(mesh, options);
  const auto b = convex_decomposition(mesh, options);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (std::size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].V, b.parts[i].V);
    EXPECT_EQ(a.parts[i].F, b.parts[i].F);
  }
  EXPECT_EQ(a.center_of_mass, b.center_of_mass);
}

TEST(ConvexDecomposition, RejectsOpenOrEmptyInput) {
  EXPECT_THROW(convex_decomposition(geom::Mesh{}), InvalidInputError);
}

}  // namespace
}  // namespace oakink::metrics
