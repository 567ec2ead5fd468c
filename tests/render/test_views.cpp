// Multi-view tiles, captions, and a real YCB scan rendered end to end.
#include <gtest/gtest.h>

#include <cstring>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/render/render.hpp"
#include "scenes.hpp"
#include "testing/testing.hpp"

namespace oakink::render {
namespace {

TEST(Views, TilesOneViewPerCameraWithTitles) {
  const geom::Mesh b = test::box(Vec3(-0.05, -0.03, 0), Vec3(0.05, 0.03, 0.12));
  Scene scene;
  scene.add(b);
  const Intrinsics in = intrinsics_from_fov(96, 80, 35);
  const auto cams = orbit_cameras(in, bounding_sphere(scene.meshes()), 4, 20);
  const Image plain = render_views(scene, cams, {}, {}, 2, 3);
  EXPECT_EQ(plain.width, 2 * 96 + 3);
  EXPECT_EQ(plain.height, 2 * 80 + 3);
  // Each cell equals the single-view render.
  const Image second = render(scene, cams[1]);
  for (int v = 0; v < 80; ++v)
    for (int u = 0; u < 96; ++u)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(plain.pixel(96 + 3 + u, v)[k], second.pixel(u, v)[k]);
  // Titles only touch the top-left corner of each view.
  const Image titled = render_views(scene, cams, {}, {"a", "b", "c", "d"}, 2, 3);
  int changed = 0;
  for (int v = 0; v < plain.height; ++v)
    for (int u = 0; u < plain.width; ++u)
      if (std::memcmp(plain.pixel(u, v), titled.pixel(u, v), 3) != 0) {
        ++changed;
        const int cu = u % (96 + 3), cv = v % (80 + 3);
        EXPECT_LT(cu, 4 + kGlyphAdvance);
        EXPECT_LT(cv, 4 + kLineAdvance);
      }
  EXPECT_GT(changed, 4 * 5);
  EXPECT_THROW(render_views(scene, cams, {}, {"only one"}), InvalidInputError);
}

TEST(Views, CaptionBandAbovePicture) {
  const Image img = Image::filled(100, 50, Color(0, 0, 1));
  const Image out = add_caption(img, "drill\nfront");
  EXPECT_EQ(out.width, 100);
  EXPECT_EQ(out.height, 50 + text_height("drill\nfront") + 6);
  EXPECT_EQ(out.pixel(10, out.height - 1)[2], 255);
  EXPECT_EQ(out.pixel(10, out.height - 1)[0], 0);
}

TEST(Views, YcbDrillIsFramedUprightAndShaded) {
  OAKINK_REQUIRE_YCB(path, "035_power_drill.obj");
  const geom::Mesh drill = geom::read_mesh(path);
  Scene scene;
  scene.add(drill);
  const Intrinsics in = intrinsics_from_fov(256, 256, 30);
  const Camera cam = orbit_camera(in, bounding_sphere(scene.meshes()), 0, 20);
  const Image mask = render_mask(scene, cam);
  int covered = 0, border = 0;
  for (int v = 0; v < 256; ++v)
    for (int u = 0; u < 256; ++u)
      if (mask.pixel(u, v)[0]) {
        ++covered;
        border += u == 0 || v == 0 || u == 255 || v == 255;
      }
  EXPECT_EQ(border, 0);                 // fits with a margin
  EXPECT_GT(covered, 256 * 256 / 10);   // and fills a good part of the picture
  // z-up scan: the highest vertex projects above the lowest one.
  Eigen::Index top, bottom;
  drill.V.col(2).maxCoeff(&top);
  drill.V.col(2).minCoeff(&bottom);
  EXPECT_LT(cam.project(drill.vertex(int(top))).y(), cam.project(drill.vertex(int(bottom))).y());
  // Shading varies over the surface and nothing is left black.
  const Image color = render(scene, cam);
  int lo = 255, hi = 0;
  for (int v = 0; v < 256; ++v)
    for (int u = 0; u < 256; ++u)
      if (mask.pixel(u, v)[0]) {
        lo = std::min<int>(lo, color.pixel(u, v)[1]);
        hi = std::max<int>(hi, color.pixel(u, v)[1]);
      }
  EXPECT_GT(hi - lo, 60);
  EXPECT_GE(lo, int(0.75 * 0.3 * 255) - 2);
}

}  // namespace
}  // namespace oakink::render
