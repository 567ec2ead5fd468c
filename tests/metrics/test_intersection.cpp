#include <gtest/gtest.h>

#include <random>

#include "oakink/geom/winding.hpp"
#include "oakink/metrics/close_holes.hpp"
#include "oakink/metrics/intersection.hpp"
#include "shapes.hpp"

namespace oakink::metrics {
namespace {

using geom::Vec3;

TEST(Intersection, BoxHalfInsideAnotherBox) {
  // Object: a 4 cm cube. Hand: a 4 x 3 x 3 cm box half inside it: overlap 2 x 3 x 3 = 18 cm^3.
  const geom::Mesh object = testing::box(Vec3(0, 0, 0), Vec3(0.04, 0.04, 0.04));
  const geom::Mesh hand = testing::box(Vec3(0.02, 0.005, 0.005), Vec3(0.06, 0.035, 0.035));
  const SolidIntersection oakink(object);  // 128 voxels along 4 cm: pitch 0.3125 mm
  EXPECT_NEAR(oakink.volume_cm3(hand), 18.0, 18.0 * 0.03);
  EXPECT_NEAR(oakink.voxels().volume_m3() * 1e6, 64.0, 64.0 * 0.03);
  // ObMan's 5 mm pitch is coarse on a 4 cm cube but still close.
  IntersectionOptions obman;
  obman.pitch_m = 0.005;
  EXPECT_NEAR(intersection_volume_cm3(hand, object, obman), 18.0, 18.0 * 0.35);
  // Orientation does not matter (nonzero winding).
  geom::Mesh flipped = hand;
  geom::flip_faces(flipped);
  EXPECT_DOUBLE_EQ(oakink.volume_cm3(flipped), oakink.volume_cm3(hand));
}

TEST(Intersection, FarHandHasNoVolume) {
  const geom::Mesh object = testing::box(Vec3(0, 0, 0), Vec3(0.04, 0.04, 0.04));
  const geom::Mesh far = testing::box(Vec3(0.2, 0.2, 0.2), Vec3(0.3, 0.3, 0.3));
  std::int64_t n = -1;
  EXPECT_EQ(SolidIntersection(object).volume_cm3(far, &n), 0.0);
  EXPECT_EQ(n, 0);
}

TEST(Intersection, TieRuleCountsColumnsThroughEdgesAndVerticesOnce) {
  // Grid of unit pitch at integer centres; a box whose vertical edges, faces and top diagonal
  // pass exactly through columns. Half-open ownership keeps (0, 2] x (0, 2] of the 3 x 3
  // columns of [0, 2]^2: four columns, each with the two centres z = 1, 2 in [0.5, 2.5).
  const geom::Mesh b = testing::box(Vec3(0, 0, 0.5), Vec3(2, 2, 2.5));
  const auto runs = inside_runs(b, Vec3(0, 0, 0), 1.0, 4, 4, 4);
  int voxels = 0;
  for (const auto& r : runs) {
    EXPECT_GT(r.i, 0);
    EXPECT_GT(r.j, 0);
    EXPECT_EQ(r.k_begin, 1);
    EXPECT_EQ(r.k_end, 3);
    voxels += r.k_end - r.k_begin;
  }
  EXPECT_EQ(runs.size(), 4u);
  EXPECT_EQ(voxels, 8);
}

// Brute force: exact winding number at every voxel centre.
std::int64_t brute_force_inside(const geom::Mesh& m, const Vec3& o, double h, int nx, int ny, int nz) {
  std::int64_t n = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        n += std::abs(geom::winding_number_exact(m, o + h * Vec3(i, j, k))) > 0.5;
  return n;
}

TEST(Intersection, ColumnScanMatchesExactWindingNumbers) {
  // Two overlapping spheres (a self-intersecting closed surface, like touching fingers) and a
  // rotated box, against brute force on a 24^3 grid.
  geom::Mesh a = testing::sphere(Vec3(0.0, 0.0, 0.0), 0.03, 2);
  geom::Mesh b = testing::sphere(Vec3(0.025, 0.01, 0.005), 0.025, 2);
  geom::Mesh c = testing::box(Vec3(-0.02, -0.035, -0.01), Vec3(0.01, -0.015, 0.03));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  geom::transform(c, R, Vec3(0.001, 0.002, 0.003));
  const geom::Mesh both = geom::concatenate({&a, &b, &c});
  const Vec3 o(-0.045, -0.05, -0.04);
  const double h = 0.0039;
  const int n = 24;
  std::int64_t scan = 0;
  for (const auto& r : inside_runs(both, o, h, n, n, n)) scan += r.k_end - r.k_begin;
  EXPECT_EQ(scan, brute_force_inside(both, o, h, n, n, n));
  EXPECT_GT(scan, 1000);
}

TEST(Intersection, OpenHandIsClosedByTheFan) {
  // A hand-like open surface: the hand box without its -x face (the "wrist").
  const geom::Mesh object = testing::box(Vec3(0, 0, 0), Vec3(0.04, 0.04, 0.04));
  const geom::Mesh hand = testing::box(Vec3(0.02, 0.005, 0.005), Vec3(0.06, 0.035, 0.035));
  geom::Mesh open = hand;
  open.F.resize(10, 3);
  int r = 0;
  for (int f = 0; f < 12; ++f)
    if (f != 8 && f != 9) open.F.row(r++) = hand.F.row(f);
  const SolidIntersection si(object, IntersectionOptions{32, 0});
  EXPECT_DOUBLE_EQ(si.volume_cm3(close_holes_fan(open)), si.volume_cm3(hand));
}

}  // namespace
}  // namespace oakink::metrics
