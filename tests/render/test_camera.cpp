// Camera conventions: OpenCV axes, pixel-centre sampling, look-at and orbit framing.
#include <gtest/gtest.h>

#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/render/camera.hpp"
#include "oakink/render/raster.hpp"
#include "scenes.hpp"

namespace oakink::render {
namespace {

TEST(Camera, ProjectionFollowsOpenCvAxes) {
  Camera cam = test::identity_camera(100, 200, 100);
  EXPECT_TRUE(cam.project(Vec3(0, 0, 2)).isApprox(Eigen::Vector2d(100, 50)));
  // x right, y down.
  EXPECT_GT(cam.project(Vec3(0.1, 0, 1)).x(), 100);
  EXPECT_GT(cam.project(Vec3(0, 0.1, 1)).y(), 50);
  EXPECT_TRUE(cam.project(Vec3(0.3, -0.2, 2)).isApprox(Eigen::Vector2d(115, 40)));
  // The ray through a projected point passes through it.
  const Vec3 x(0.3, -0.2, 2);
  const Eigen::Vector2d p = cam.project(x);
  EXPECT_NEAR((cam.ray(p.x(), p.y()) - x.normalized()).norm(), 0, 1e-12);
  EXPECT_TRUE(cam.intrinsics.K().isApprox((Eigen::Matrix3d() << 100, 0, 100, 0, 100, 50, 0, 0, 1).finished()));
}

TEST(Camera, IntrinsicsFromFovAndScaling) {
  const Intrinsics in = intrinsics_from_fov(640, 480, 90);
  EXPECT_NEAR(in.fy, 240, 1e-9);
  EXPECT_EQ(in.fx, in.fy);
  EXPECT_EQ(in.cx, 320);
  EXPECT_EQ(in.cy, 240);
  const Intrinsics s = in.scaled(3);
  EXPECT_EQ(s.width, 1920);
  EXPECT_EQ(s.height, 1440);
  EXPECT_NEAR(s.fx, 720, 1e-9);
  EXPECT_EQ(s.cx, 960);
  EXPECT_THROW(intrinsics_from_fov(0, 10, 60), InvalidInputError);
  EXPECT_THROW(intrinsics_from_fov(10, 10, 180), InvalidInputError);
}

TEST(Camera, LookAtCentresTargetAndKeepsUpUpwards) {
  const Intrinsics in = intrinsics_from_fov(320, 240, 50);
  const Vec3 eye(0.4, -0.7, 0.3), target(0.05, 0.02, 0.1), up(0, 0, 1);
  const Camera cam = look_at(in, eye, target, up);
  EXPECT_NEAR((cam.R * cam.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(cam.R.determinant(), 1, 1e-12);
  EXPECT_NEAR((cam.center() - eye).norm(), 0, 1e-12);
  EXPECT_TRUE(cam.project(target).isApprox(Eigen::Vector2d(in.cx, in.cy), 1e-9));
  EXPECT_GT(cam.to_camera(target).z(), 0);
  // World up projects upwards (smaller v); the camera x axis is horizontal.
  EXPECT_LT(cam.project(target + 0.01 * up).y(), in.cy - 0.1);
  EXPECT_NEAR(cam.R.row(0).dot(up), 0, 1e-12);
  // Looking straight down along -up still gives a valid rotation.
  const Camera down = look_at(in, Vec3(0, 0, 2), Vec3::Zero(), up);
  EXPECT_NEAR(down.R.determinant(), 1, 1e-12);
  EXPECT_TRUE(down.project(Vec3::Zero()).isApprox(Eigen::Vector2d(in.cx, in.cy), 1e-9));
  EXPECT_THROW(look_at(in, eye, eye), InvalidInputError);
}

TEST(Camera, OrbitAzimuthAndElevationConventions) {
  const Intrinsics in = intrinsics_from_fov(200, 200, 40);
  const Sphere s{Vec3(1, 2, 3), 0.5};
  const Camera front = orbit_camera(in, s, 0, 0);
  const Vec3 d0 = (front.center() - s.center).normalized();
  EXPECT_NEAR((d0 - Vec3(0, -1, 0)).norm(), 0, 1e-12);  // azimuth 0: from -y
  const Vec3 d90 = (orbit_camera(in, s, 90, 0).center() - s.center).normalized();
  EXPECT_NEAR((d90 - Vec3(1, 0, 0)).norm(), 0, 1e-12);  // counter-clockwise seen from +z
  const Vec3 up30 = (orbit_camera(in, s, 0, 30).center() - s.center).normalized();
  EXPECT_NEAR(up30.z(), 0.5, 1e-12);
  const Camera top = orbit_camera(in, s, 0, 90);
  EXPECT_NEAR(top.R.determinant(), 1, 1e-12);
  EXPECT_TRUE(top.project(s.center).isApprox(Eigen::Vector2d(100, 100), 1e-9));
  // Seen from straight above after orbiting up from -y, +y is at the top of the picture
  // and +x on the right, as at elevation 89.
  for (double el : {89.0, 90.0}) {
    const Camera c = orbit_camera(in, s, 0, el);
    EXPECT_LT(c.project(s.center + Vec3(0, 0.1, 0)).y(), 100 - 1) << el;
    EXPECT_GT(c.project(s.center + Vec3(0.1, 0, 0)).x(), 100 + 1) << el;
  }
  // At elevation 0 the world up is the image up exactly (vertical image axis).
  const Camera side = orbit_camera(in, s, 37, 0);
  EXPECT_NEAR(side.R.row(1).dot(Vec3::UnitZ()), -1, 1e-12);
}

TEST(Camera, OrbitFramesTheBoundingSphereWithTheMargin) {
  const Intrinsics in = intrinsics_from_fov(240, 180, 35);
  const geom::Mesh sphere_mesh = test::uv_sphere(Vec3(0.3, -0.1, 0.05), 0.08, 32, 64);
  const geom::Mesh bar = test::box(Vec3(-0.2, -0.01, 0), Vec3(0.1, 0.02, 0.3));
  const Sphere bs = bounding_sphere({&sphere_mesh, &bar});
  for (int i = 0; i < sphere_mesh.num_vertices(); ++i)
    EXPECT_LE((sphere_mesh.vertex(i) - bs.center).norm(), bs.radius + 1e-12);
  OrbitOptions opt;
  opt.margin = 1.25;
  for (double az : {0.0, 45.0, 170.0, 300.0})
    for (double el : {-60.0, 0.0, 25.0, 89.0}) {
      const Camera cam = orbit_camera(in, bs, az, el, opt);
      // The bounding sphere projects to a disc of radius (short half side) / margin.
      const double d = (cam.center() - bs.center).norm();
      const double disc = in.fy * bs.radius / std::sqrt(d * d - bs.radius * bs.radius);
      EXPECT_NEAR(disc, 90 / 1.25, 1e-9);
      double reach = 0;
      for (const geom::Mesh* m : {&sphere_mesh, &bar})
        for (int i = 0; i < m->num_vertices(); ++i) {
          const Eigen::Vector2d p = cam.project(m->vertex(i));
          reach = std::max(reach, (p - Eigen::Vector2d(in.cx, in.cy)).norm());
        }
      EXPECT_LE(reach, disc + 1e-9);
      EXPECT_GT(reach, 0.5 * disc);  // framed, not tiny
    }
  // The rendered silhouette of a sphere seen by an orbit camera is the predicted disc.
  Scene scene;
  scene.add(sphere_mesh);
  const Camera cam = orbit_camera(in, bounding_sphere({&sphere_mesh}), 30, 20, opt);
  int n = 0;
  for (auto b : render_mask(scene, cam).data) n += b == 255;
  EXPECT_NEAR(n / (M_PI * 72 * 72), 1.0, 0.02);
}

TEST(Camera, OrbitCamerasSpreadAzimuthsEvenly) {
  const Intrinsics in = intrinsics_from_fov(64, 64, 40);
  const Sphere s{Vec3::Zero(), 1};
  const auto cams = orbit_cameras(in, s, 4, 0, 10);
  ASSERT_EQ(cams.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const double az = (10 + 90.0 * i) * M_PI / 180;
    const Vec3 want = std::cos(az) * Vec3(0, -1, 0) + std::sin(az) * Vec3(1, 0, 0);
    EXPECT_NEAR((cams[i].center().normalized() - want).norm(), 0, 1e-12);
  }
  EXPECT_THROW(orbit_cameras(in, s, 0, 0), InvalidInputError);
}

}  // namespace
}  // namespace oakink::render
