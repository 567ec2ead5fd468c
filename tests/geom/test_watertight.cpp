#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/watertight.hpp"
#include "shapes.hpp"
#include "testing/testing.hpp"

using namespace oakink::geom;

namespace {

// Removes the faces whose centroid lies within `radius` of `p` (punches a hole).
Mesh punch_hole(const Mesh& m, const Vec3& p, double radius) {
  Mesh out;
  out.V = m.V;
  std::vector<int> keep;
  for (int f = 0; f < m.num_faces(); ++f) {
    Vec3 a, b, c;
    m.triangle(f, a, b, c);
    if (((a + b + c) / 3 - p).norm() > radius) keep.push_back(f);
  }
  out.F.resize(Eigen::Index(keep.size()), 3);
  for (std::size_t r = 0; r < keep.size(); ++r) out.F.row(Eigen::Index(r)) = m.F.row(keep[r]);
  return out;
}

void expect_watertight_outward(const Mesh& m) {
  const TopologyReport t = check_topology(m);
  EXPECT_TRUE(t.watertight) << t.summary();
  EXPECT_TRUE(t.manifold) << t.summary();
  EXPECT_TRUE(t.oriented) << t.summary();
  EXPECT_TRUE(t.outward) << t.summary();
  EXPECT_EQ(t.degenerate_faces, 0) << t.summary();
}

}  // namespace

TEST(Watertight, ClosedSphereKeepsItsShape) {
  const Mesh sphere = shapes::make_uv_sphere(Vec3(0.01, 0.02, -0.01), 0.03, 48, 96);
  WatertightReport report;
  const Mesh w = make_watertight(sphere, {}, &report);
  expect_watertight_outward(w);
  EXPECT_EQ(check_topology(w).components, 1);
  EXPECT_DOUBLE_EQ(report.pitch_m, 0.002);
  EXPECT_DOUBLE_EQ(report.offset_m, 0.002);
  EXPECT_GT(report.interior_nodes, 0);
  EXPECT_NEAR(report.volume_m3, signed_volume(w), 1e-12);
  EXPECT_NEAR(signed_volume(w), signed_volume(sphere), 0.03 * signed_volume(sphere)) << report.summary();
  EXPECT_NEAR(surface_area(w), surface_area(sphere), 0.05 * surface_area(sphere));
  // Every output vertex is close to the input surface (within a fraction of a pitch).
  for (int v = 0; v < w.num_vertices(); ++v) EXPECT_NEAR((w.vertex(v) - Vec3(0.01, 0.02, -0.01)).norm(), 0.03, 0.001);
}

TEST(Watertight, SmallHoleIsClosed) {
  const Vec3 c(0, 0, 0);
  const Mesh sphere = shapes::make_uv_sphere(c, 0.03, 64, 128);
  // A hole of about 3 mm across (narrower than 2 * offset = 4 mm) at the equator.
  Mesh holed = punch_hole(sphere, Vec3(0.03, 0, 0), 0.0015);
  ASSERT_GT(check_topology(holed).boundary_edges, 0);
  flip_faces(holed);  // the input's orientation does not matter (unsigned distance)
  WatertightReport report;
  const Mesh w = make_watertight(holed, {}, &report);
  expect_watertight_outward(w);
  EXPECT_EQ(check_topology(w).components, 1);
  EXPECT_GT(report.interior_nodes, 0);
  EXPECT_NEAR(signed_volume(w), signed_volume(sphere), 0.03 * signed_volume(sphere)) << report.summary();
}

TEST(Watertight, LargeHoleLetsTheOutsideIn) {
  // A box missing its whole top face cannot be closed by flood fill: it is a sheet.
  Mesh box = shapes::make_box(Vec3(0, 0, 0), Vec3(0.04, 0.03, 0.02));
  Mesh open;
  open.V = box.V;
  open.F.resize(10, 3);
  int r = 0;
  for (int f = 0; f < 12; ++f)
    if (f != 2 && f != 3) open.F.row(r++) = box.F.row(f);  // drop the z = max face
  EXPECT_THROW(make_watertight(open), oakink::InvalidInputError);
  // A closing radius above half the opening's width caps it again; the cap sags into the
  // opening (a ball of radius 2 cm rolled over a 3 cm wide slot), so the volume is short.
  WatertightOptions wide;
  wide.offset_m = 0.02;
  wide.pitch_m = 0.0025;
  const Mesh w = make_watertight(open, wide);
  expect_watertight_outward(w);
  EXPECT_GT(signed_volume(w), 0.7 * 0.04 * 0.03 * 0.02);
  EXPECT_LT(signed_volume(w), 1.0 * 0.04 * 0.03 * 0.02);
}

TEST(Watertight, TorusKeepsGenusAndOverlapsMerge) {
  const Mesh torus = shapes::make_torus(0.03, 0.01, 96, 48);
  const Mesh w = make_watertight(torus);
  expect_watertight_outward(w);
  const TopologyReport t = check_topology(w);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.vertices - (3 * t.faces / 2) + t.faces, 0);  // Euler characteristic 0
  EXPECT_NEAR(signed_volume(w), signed_volume(torus), 0.04 * signed_volume(torus));

  // Two interpenetrating boxes (inner faces): the result is their union.
  const Mesh a = shapes::make_box(Vec3(0, 0, 0), Vec3(0.04, 0.02, 0.02));
  const Mesh b = shapes::make_box(Vec3(0.02, 0.01, 0.0), Vec3(0.06, 0.03, 0.02));
  const Mesh both = concatenate({&a, &b});
  const Mesh u = make_watertight(both);
  expect_watertight_outward(u);
  EXPECT_EQ(check_topology(u).components, 1);
  const double union_volume = 2 * 0.04 * 0.02 * 0.02 - 0.02 * 0.01 * 0.02;
  EXPECT_NEAR(signed_volume(u), union_volume, 0.05 * union_volume);
}

TEST(Watertight, PitchGrowsToFitTheGrid) {
  const Mesh sphere = shapes::make_uv_sphere(Vec3::Zero(), 0.05, 32, 64);
  WatertightOptions options;
  options.max_grid_cells = 40;
  WatertightReport report;
  const Mesh w = make_watertight(sphere, options, &report);
  EXPECT_LE(std::max({report.nx, report.ny, report.nz}), 40);
  EXPECT_GT(report.pitch_m, 0.002);
  EXPECT_GE(report.offset_m, report.pitch_m);
  expect_watertight_outward(w);
  EXPECT_NE(report.summary().find("grid"), std::string::npos);
}

TEST(Watertight, RejectsBadInput) {
  const Mesh box = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_THROW(make_watertight(Mesh{}), oakink::InvalidInputError);
  WatertightOptions bad;
  bad.pitch_m = 0;
  EXPECT_THROW(make_watertight(box, bad), oakink::InvalidInputError);
  bad = {};
  bad.offset_m = -1;
  EXPECT_THROW(make_watertight(box, bad), oakink::InvalidInputError);
}

TEST(Watertight, YcbScansBecomeWatertight) {
  // Two of the five scans keep the test short (~1-2 s each); the benchmark runs the drill too.
  for (const char* name : {"011_banana.obj", "035_power_drill.obj"}) {
    OAKINK_REQUIRE_YCB(path, name);
    const Mesh scan = read_mesh(path);
    WatertightReport report;
    const auto start = std::chrono::steady_clock::now();
    const Mesh w = make_watertight(scan, {}, &report);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    SCOPED_TRACE(std::string(name) + ": " + report.summary() + " in " + std::to_string(seconds) + " s");
    expect_watertight_outward(w);
    const double v0 = signed_volume(scan);
    ASSERT_GT(v0, 0);
    EXPECT_NEAR(report.volume_m3, v0, 0.1 * v0);
    EXPECT_GT(report.interior_nodes, 0);
  }
}
