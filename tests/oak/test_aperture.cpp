// The opening of a loop-shaped part (oak::part_aperture): a mug's and a teapot's handle have
// one; a knife's handle, a bottle's body and a mug's body do not.
#include <gtest/gtest.h>

#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/oak/aperture.hpp"
#include "oakink/oak/library.hpp"

using namespace oakink;

namespace {

bool inside(const geom::Bvh& bvh, const geom::Vec3& p) {
  return bvh.count_intersections(p, geom::Vec3(0.31, 0.52, 0.79).normalized()) % 2 == 1;
}

}  // namespace

TEST(Aperture, AMugHandleHasAnOpeningTheSizeOfItsGenerator) {
  for (std::uint64_t seed : {0, 1, 2, 3}) {
    const oak::Object mug = oak::generate_object("mug", seed, {.id = "", .target_vertices = 5500});
    const int handle = oak::find_part(mug, "handle");
    const oak::Aperture ap = oak::part_aperture(mug, handle);
    ASSERT_TRUE(ap.found) << "seed " << seed;
    // The handle is a torus arc about an axis along y (library.cpp): the way through is
    // horizontal, and the opening lies between the arc and the body.
    EXPECT_GT(std::abs(ap.axis.y()), 0.95) << "seed " << seed;
    const double R = mug.provenance.params.at("handle_radius_m"), r = mug.provenance.params.at("handle_thickness_m");
    // The farthest rim point is the arc's inner side (R - r from the torus axis, which is
    // 0.3 R outside the body): between R - r and 1.3 R - r from the opening's middle.
    EXPECT_GT(ap.extent_m, 0.8 * (R - r)) << "seed " << seed;
    EXPECT_LT(ap.extent_m, 1.3 * R - r + 0.003) << "seed " << seed;
    EXPECT_GE(ap.radius_m, 0.006);
    EXPECT_LE(ap.radius_m, ap.extent_m);
    EXPECT_GE(ap.span_m, ap.extent_m);
    EXPECT_LE(ap.span_m, 2 * ap.extent_m);
    const geom::Bvh bvh(mug.mesh);
    EXPECT_FALSE(inside(bvh, ap.centre)) << "the opening's middle is in the air";
    EXPECT_GT(ap.centre.x(), 0) << "the handle is on +x";
    ASSERT_EQ(ap.rim_m.size(), 16u);
    // The inner face: handle vertices facing the middle, a good share of the handle but not all.
    ASSERT_FALSE(ap.inner_vertices.empty());
    EXPECT_LT(ap.inner_vertices.size(), mug.parts[std::size_t(handle)].vertices.size() / 2);
    for (int v : ap.inner_vertices)
      EXPECT_TRUE(std::binary_search(mug.parts[std::size_t(handle)].vertices.begin(),
                                     mug.parts[std::size_t(handle)].vertices.end(), v));
  }
  const oak::Object teapot = oak::generate_object("teapot", 0, {.id = "", .target_vertices = 5000});
  EXPECT_TRUE(oak::part_aperture(teapot, oak::find_part(teapot, "handle")).found);
}

TEST(Aperture, SolidPartsAndOpenArcsHaveNone) {
  const oak::Object knife = oak::generate_object("knife", 0, {.id = "", .target_vertices = 3000});
  EXPECT_FALSE(oak::part_aperture(knife, oak::find_part(knife, "handle")).found);
  const oak::Object mug = oak::generate_object("mug", 0, {.id = "", .target_vertices = 5500});
  EXPECT_FALSE(oak::part_aperture(mug, oak::find_part(mug, "body")).found) << "the cup's cavity opens upwards";
  const oak::Object bottle = oak::generate_object("cylinder bottle", 0, {.id = "", .target_vertices = 3000});
  for (std::size_t p = 0; p < bottle.parts.size(); ++p)
    EXPECT_FALSE(oak::part_aperture(bottle, int(p)).found) << bottle.parts[p].name;
  // A ray that may not reach the loop's far side finds an open side: none.
  oak::ApertureOptions near;
  near.reach_m = 0.004;
  EXPECT_FALSE(oak::part_aperture(mug, oak::find_part(mug, "handle"), near).found);
  // A hole narrower than asked: none.
  oak::ApertureOptions wide;
  wide.min_radius_m = 0.05;
  EXPECT_FALSE(oak::part_aperture(mug, oak::find_part(mug, "handle"), wide).found);
  EXPECT_THROW(oak::part_aperture(mug, 7), InvalidInputError);
  oak::ApertureOptions bad;
  bad.rays = 2;
  EXPECT_THROW(oak::part_aperture(mug, 0, bad), InvalidInputError);
}

TEST(Aperture, ASegmentPassesThroughOnlyInsideTheRim) {
  const oak::Object mug = oak::generate_object("mug", 2, {.id = "", .target_vertices = 5500});
  const oak::Aperture ap = oak::part_aperture(mug, oak::find_part(mug, "handle"));
  ASSERT_TRUE(ap.found);
  const geom::Vec3 c = ap.centre, n = ap.axis;
  const geom::Vec3 v = n.cross(ap.u);
  EXPECT_TRUE(oak::passes_through(ap, c - 0.02 * n, c + 0.02 * n));
  EXPECT_TRUE(oak::passes_through(ap, c + 0.02 * n + 0.3 * ap.radius_m * v, c - 0.01 * n));
  // Not crossing the plane, or crossing it outside the rim (beyond the handle, in the body).
  EXPECT_FALSE(oak::passes_through(ap, c + 0.001 * n, c + 0.02 * n));
  EXPECT_FALSE(oak::passes_through(ap, c - 0.02 * n + 0.06 * ap.u, c + 0.02 * n + 0.06 * ap.u));
  EXPECT_FALSE(oak::passes_through(ap, c - 0.02 * n - 0.06 * v, c + 0.02 * n - 0.06 * v));
  // Within the rim, but not by the margin asked.
  EXPECT_FALSE(oak::passes_through(ap, c - 0.02 * n, c + 0.02 * n, ap.radius_m + 0.001));
  EXPECT_FALSE(oak::passes_through(oak::Aperture{}, c - 0.02 * n, c + 0.02 * n));
}
