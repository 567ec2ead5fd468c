#include <gtest/gtest.h>

#include "oakink/geom/checks.hpp"
#include "oakink/metrics/close_holes.hpp"
#include "shapes.hpp"

namespace oakink::metrics {
namespace {

// The unit box with its top (z = hi) face removed: one square hole.
geom::Mesh open_box() {
  geom::Mesh b = testing::box(geom::Vec3(0, 0, 0), geom::Vec3(1, 2, 3));
  geom::Mesh m = b;
  m.F.resize(10, 3);
  int r = 0;
  for (int f = 0; f < 12; ++f)
    if (f != 2 && f != 3) m.F.row(r++) = b.F.row(f);
  return m;
}

TEST(CloseHoles, OpenBoxHasOneLoopOfFourVertices) {
  const auto loops = boundary_loops(open_box());
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_EQ(loops[0].size(), 4u);
  for (int v : loops[0]) EXPECT_GE(v, 4);  // the top vertices 4..7
}

TEST(CloseHoles, FanClosesTheBoxWithTheRightVolumeAndOrientation) {
  const geom::Mesh open = open_box();
  const geom::Mesh closed = close_holes_fan(open);
  EXPECT_EQ(closed.num_vertices(), open.num_vertices() + 1);
  EXPECT_EQ(closed.num_faces(), open.num_faces() + 4);
  const auto topo = geom::check_topology(closed);
  EXPECT_TRUE(topo.watertight);
  EXPECT_TRUE(topo.oriented);
  EXPECT_TRUE(topo.outward);
  EXPECT_NEAR(geom::signed_volume(closed), 6.0, 1e-12);
  // The fan vertex is the centroid of the hole.
  EXPECT_TRUE(closed.vertex(8).isApprox(geom::Vec3(0.5, 1, 3)));
}

TEST(CloseHoles, InwardOrientedSurfaceStaysInward) {
  geom::Mesh open = open_box();
  geom::flip_faces(open);
  const geom::Mesh closed = close_holes_fan(open);
  EXPECT_TRUE(geom::check_topology(closed).oriented);
  EXPECT_NEAR(geom::signed_volume(closed), -6.0, 1e-12);
}

TEST(CloseHoles, TubeGetsTwoCaps) {
  // A cylinder side without caps: two boundary circles of 16 vertices.
  const int n = 16;
  geom::Mesh tube;
  tube.V.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    tube.V.row(i) << std::cos(a), std::sin(a), 0;
    tube.V.row(n + i) << std::cos(a), std::sin(a), 2;
  }
  tube.F.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    tube.F.row(2 * i) << i, j, n + j;
    tube.F.row(2 * i + 1) << i, n + j, n + i;
  }
  EXPECT_EQ(boundary_loops(tube).size(), 2u);
  const geom::Mesh closed = close_holes_fan(tube);
  EXPECT_EQ(closed.num_faces(), 4 * n);
  EXPECT_TRUE(geom::check_topology(closed).outward);
  // Regular 16-gon prism: area n/2 sin(2 pi / n) times the height.
  EXPECT_NEAR(geom::signed_volume(closed), n / 2.0 * std::sin(2 * M_PI / n) * 2, 1e-12);
}

TEST(CloseHoles, ClosedMeshIsUnchangedAndAttributesStayAligned) {
  const geom::Mesh b = testing::box(geom::Vec3(0, 0, 0), geom::Vec3(1, 1, 1));
  EXPECT_TRUE(boundary_loops(b).empty());
  const geom::Mesh same = close_holes_fan(b);
  EXPECT_EQ(same.F, b.F);
  EXPECT_EQ(same.V, b.V);

  geom::Mesh open = open_box();
  open.labels.assign(8, 3);
  open.colors = geom::MatX3d::Constant(8, 3, 0.5);
  geom::compute_normals(open);
  const geom::Mesh closed = close_holes_fan(open);
  ASSERT_EQ(closed.labels.size(), 9u);
  EXPECT_EQ(closed.labels[8], -1);
  EXPECT_EQ(closed.colors.rows(), 9);
  EXPECT_NEAR(closed.colors(8, 0), 0.5, 1e-12);
  ASSERT_EQ(closed.N.rows(), 9);
  EXPECT_TRUE(closed.N.row(8).transpose().isApprox(geom::Vec3(0, 0, 1)));
}

}  // namespace
}  // namespace oakink::metrics
