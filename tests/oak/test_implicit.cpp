// Implicit primitives against analytic distances, combination labels, meshing accuracy and
// the decimator's guarantees.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/oak/decimate.hpp"
#include "oakink/oak/implicit.hpp"

namespace oak = oakink::oak;
namespace geom = oakink::geom;
using geom::Vec3;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Vec3> random_points(int n, double half, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half, half);
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) out.emplace_back(u(rng), u(rng), u(rng));
  return out;
}

int euler(const geom::Mesh& m) {
  std::set<std::pair<int, int>> e;
  for (int f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      e.insert({std::min(a, b), std::max(a, b)});
    }
  return m.num_vertices() - int(e.size()) + m.num_faces();
}

}  // namespace

TEST(Implicit, PrimitivesGiveExactDistances) {
  const Vec3 c(0.01, -0.02, 0.03);
  auto sphere = oak::capsule(c, c, 0.05, 0);
  auto box = oak::rounded_box(oak::Frame::at(c), Vec3(0.03, 0.02, 0.01), 0, 0);
  auto cyl = oak::capped_cylinder(Vec3(0, 0, -0.04), Vec3(0, 0, 0.04), 0.03, 0, 0);
  auto tor = oak::torus(oak::Frame{}, 0.05, 0.01, 0);
  // Lathe of a rectangle = the same cylinder.
  auto lat = oak::lathe(oak::Frame{}, {{0, -0.04}, {0.03, -0.04}, {0.03, 0.04}, {0, 0.04}}, 0);
  auto cn = oak::cone(Vec3(0, 0, -0.04), Vec3(0, 0, 0.04), 0.03, 0.03, 0);  // a cylinder too
  auto rc = oak::round_cone(Vec3(0, 0, 0), Vec3(0.05, 0, 0), 0.02, 0.02, 0);  // a capsule
  for (const Vec3& p : random_points(400, 0.1, 1)) {
    EXPECT_NEAR(sphere->eval(p).distance, (p - c).norm() - 0.05, 2e-9);  // a == b: 1 nm segment
    Vec3 q = (p - c).cwiseAbs() - Vec3(0.03, 0.02, 0.01);
    double dbox = q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    EXPECT_NEAR(box->eval(p).distance, dbox, 1e-12);
    double dr = std::hypot(p.x(), p.y()) - 0.03, dz = std::abs(p.z()) - 0.04;
    double dcyl = std::min(std::max(dr, dz), 0.0) + std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
    EXPECT_NEAR(cyl->eval(p).distance, dcyl, 1e-12);
    EXPECT_NEAR(lat->eval(p).distance, dcyl, 1e-12);
    EXPECT_NEAR(cn->eval(p).distance, dcyl, 1e-9);
    EXPECT_NEAR(tor->eval(p).distance, std::hypot(std::hypot(p.x(), p.y()) - 0.05, p.z()) - 0.01, 1e-12);
    double t = std::clamp(p.x() / 0.05, 0.0, 1.0);
    EXPECT_NEAR(rc->eval(p).distance, (p - Vec3(0.05 * t, 0, 0)).norm() - 0.02, 1e-9);
  }
  // An ellipsoid with equal radii is a sphere (its approximate distance is then exact).
  auto ell = oak::ellipsoid(oak::Frame::at(c), Vec3(0.04, 0.04, 0.04), 0);
  for (const Vec3& p : random_points(100, 0.1, 2)) EXPECT_NEAR(ell->eval(p).distance, (p - c).norm() - 0.04, 1e-12);
  // Bounds contain the inside.
  for (const auto& s : {sphere, box, cyl, tor, lat, cn, rc, ell}) {
    geom::AABB b = s->bounds();
    for (const Vec3& p : random_points(2000, 0.1, 3))
      if (s->eval(p).distance < 0) {
        EXPECT_EQ(b.squared_distance(p), 0.0);
      }
  }
}

TEST(Implicit, FramesPlaceAndOrientPrimitives) {
  // A box rotated 90 degrees about z swaps its x and y extents.
  auto b = oak::rounded_box(oak::Frame::rotate(Vec3::UnitZ(), kPi / 2, Vec3(0.1, 0, 0)), Vec3(0.03, 0.01, 0.01), 0, 0);
  EXPECT_LT(b->eval(Vec3(0.1, 0.025, 0)).distance, 0);
  EXPECT_GT(b->eval(Vec3(0.125, 0, 0)).distance, 0);
  oak::Frame f = oak::Frame::along(Vec3(0, 0, 0), Vec3(1, 1, 0));
  EXPECT_NEAR((f.R.col(2) - Vec3(1, 1, 0).normalized()).norm(), 0, 1e-12);
  EXPECT_NEAR((f.R.transpose() * f.R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_THROW(oak::Frame::along(Vec3(1, 2, 3), Vec3(1, 2, 3)), oakink::InvalidInputError);
  EXPECT_THROW(oak::capsule(Vec3::Zero(), Vec3::UnitX(), -1, 0), oakink::InvalidInputError);
  EXPECT_THROW(oak::lathe(oak::Frame{}, {{-0.1, 0}, {1, 0}, {1, 1}}, 0), oakink::InvalidInputError);
}

TEST(Implicit, CombinationsKeepThePartOfTheDominantPrimitive) {
  auto a = oak::capsule(Vec3(-0.05, 0, 0), Vec3(-0.05, 0, 0), 0.04, 1);
  auto b = oak::capsule(Vec3(0.05, 0, 0), Vec3(0.05, 0, 0), 0.04, 2);
  auto u = oak::unite({a, b});
  EXPECT_EQ(u->eval(Vec3(-0.09, 0, 0)).part, 1);
  EXPECT_EQ(u->eval(Vec3(0.09, 0, 0)).part, 2);
  for (const Vec3& p : random_points(300, 0.12, 4))
    EXPECT_NEAR(u->eval(p).distance, std::min(a->eval(p).distance, b->eval(p).distance), 1e-12);
  // Smooth union lies below the sharp one by at most k / 4 and equals it away from the seam.
  auto s = oak::unite({a, b}, 0.01);
  for (const Vec3& p : random_points(300, 0.12, 5)) {
    double sharp = u->eval(p).distance, smooth = s->eval(p).distance;
    EXPECT_LE(smooth, sharp + 1e-15);
    EXPECT_GE(smooth, sharp - 0.01 / 4 - 1e-15);
  }
  // A cavity: the cut surface takes the cutter's part.
  auto cup = oak::subtract(oak::capped_cylinder(Vec3(0, 0, 0), Vec3(0, 0, 0.1), 0.04, 0, 3),
                           oak::capped_cylinder(Vec3(0, 0, 0.01), Vec3(0, 0, 0.2), 0.035, 0, 4));
  EXPECT_GT(cup->eval(Vec3(0, 0, 0.05)).distance, 0);  // inside the cavity = outside the solid
  EXPECT_LT(cup->eval(Vec3(0.0375, 0, 0.05)).distance, 0);
  EXPECT_EQ(cup->eval(Vec3(0.036, 0, 0.05)).part, 4);
  EXPECT_EQ(cup->eval(Vec3(0.0395, 0, 0.05)).part, 3);
  auto painted = oak::paint(a, oak::rounded_box(oak::Frame::at(Vec3(-0.05, 0, 0.05)), Vec3(0.1, 0.1, 0.05), 0, 7), 7);
  EXPECT_EQ(painted->eval(Vec3(-0.05, 0, 0.04)).part, 7);
  EXPECT_EQ(painted->eval(Vec3(-0.05, 0, -0.04)).part, 1);
  EXPECT_EQ(painted->eval(Vec3(-0.05, 0, 0.04)).distance, a->eval(Vec3(-0.05, 0, 0.04)).distance);
}

TEST(Implicit, MeshingASphereIsClosedAndAccurate) {
  const double r = 0.04;
  auto s = oak::capsule(Vec3(0.001, 0.002, 0.003), Vec3(0.001, 0.002, 0.003), r, 0);
  oak::MeshingOptions opt;
  opt.target_vertices = 3000;
  oak::MeshingReport report;
  geom::Mesh m = oak::mesh_implicit(*s, opt, &report);
  auto topo = geom::check_topology(m);
  EXPECT_TRUE(topo.watertight) << topo.summary();
  EXPECT_TRUE(topo.outward);
  EXPECT_EQ(euler(m), 2);
  EXPECT_NEAR(m.num_vertices(), 3000, 300) << report.summary();
  EXPECT_GT(report.raw_vertices, m.num_vertices());
  EXPECT_NEAR(geom::signed_volume(m), 4.0 / 3.0 * kPi * r * r * r, 0.02 * 4.0 / 3.0 * kPi * r * r * r);
  double worst = 0;
  for (int v = 0; v < m.num_vertices(); ++v) worst = std::max(worst, std::abs((m.vertex(v) - Vec3(0.001, 0.002, 0.003)).norm() - r));
  EXPECT_LT(worst, 0.25 * report.pitch_m + 1e-4);
  ASSERT_EQ(int(m.labels.size()), m.num_vertices());
}

TEST(Implicit, ThinSlabsSurviveWithAMinimumFeature) {
  // A 2 mm plate 10 cm wide: without min_feature the pitch would be far coarser than 2 mm.
  auto plate = oak::rounded_box(oak::Frame{}, Vec3(0.05, 0.05, 0.001), 0.0004, 0);
  oak::MeshingOptions opt;
  opt.target_vertices = 2000;
  opt.min_feature_m = 0.002;
  oak::MeshingReport report;
  geom::Mesh m = oak::mesh_implicit(*plate, opt, &report);
  EXPECT_LE(report.pitch_m, 0.001 + 1e-12);
  auto topo = geom::check_topology(m);
  EXPECT_TRUE(topo.watertight) << topo.summary();
  EXPECT_EQ(euler(m), 2);  // no holes punched through the plate
  EXPECT_NEAR(geom::signed_volume(m), 0.1 * 0.1 * 0.002, 0.1 * 0.1 * 0.002 * 0.08);
}

TEST(Decimate, KeepsClosedManifoldsClosedAndPartsApart) {
  // Two labelled halves of a torus, finely meshed, then decimated.
  auto t = oak::paint(oak::torus(oak::Frame{}, 0.05, 0.02, 0),
                      oak::rounded_box(oak::Frame::at(Vec3(0.1, 0, 0)), Vec3(0.1, 0.2, 0.2), 0, 1), 1);
  oak::MeshingOptions opt;
  opt.target_vertices = 20000;
  opt.oversample = 1;
  geom::Mesh fine = oak::mesh_implicit(*t, opt);
  ASSERT_GT(fine.num_vertices(), 15000);
  oak::DecimateOptions d;
  d.target_vertices = 2000;
  oak::DecimateReport report;
  geom::Mesh coarse = oak::decimate(fine, d, &report);
  EXPECT_LE(coarse.num_vertices(), 2000);
  EXPECT_GE(coarse.num_vertices(), 1900);
  auto topo = geom::check_topology(coarse);
  EXPECT_TRUE(topo.watertight) << topo.summary();
  EXPECT_TRUE(topo.outward) << topo.summary();
  EXPECT_EQ(topo.components, 1);
  EXPECT_EQ(euler(coarse), 0);  // still a torus
  EXPECT_EQ(topo.degenerate_faces, 0);
  EXPECT_NEAR(geom::signed_volume(coarse), geom::signed_volume(fine), 0.01 * geom::signed_volume(fine));
  EXPECT_LT(report.max_error_m, 0.002);
  // Labels stay on their side of x = 0 (edges across the boundary never collapse).
  for (int v = 0; v < coarse.num_vertices(); ++v) {
    if (coarse.labels[std::size_t(v)] == 1) {
      EXPECT_GT(coarse.V(v, 0), -0.003);
    } else {
      EXPECT_LT(coarse.V(v, 0), 0.003);
    }
  }
  EXPECT_THROW(oak::decimate(fine, oak::DecimateOptions{2, true, 60, 16}), oakink::InvalidInputError);
}
