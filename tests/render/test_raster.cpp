// Rasteriser checks against analytic projections and brute-force ray casting.
#include <gtest/gtest.h>

#include <cstring>
#include <cmath>
#include <numbers>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/render/raster.hpp"
#include "scenes.hpp"

namespace oakink::render {
namespace {

using test::identity_camera;

int count_set(const Image& mask) {
  int n = 0;
  for (auto b : mask.data) n += b == 255;
  return n;
}

// Unit ray direction through the centre of pixel (u, v) of a camera at the origin.
Vec3 pixel_ray(const Camera& cam, int u, int v) {
  return Vec3((u + 0.5 - cam.intrinsics.cx) / cam.intrinsics.fx, (v + 0.5 - cam.intrinsics.cy) / cam.intrinsics.fy, 1)
      .normalized();
}

TEST(RenderMask, SphereSilhouetteMatchesAnalyticDiscArea) {
  const double f = 400, d = 0.5, r = 0.1;
  const Camera cam = identity_camera(f, 256, 256);
  const geom::Mesh sphere = test::uv_sphere(Vec3(0, 0, d), r, 64, 128);
  Scene scene;
  scene.add(sphere);
  const Image mask = render_mask(scene, cam);
  ASSERT_EQ(mask.channels, 1);
  // On-axis sphere: a disc of radius f tan(a), sin(a) = r / d.
  const double rho = f * r / std::sqrt(d * d - r * r);
  const double expected = std::numbers::pi * rho * rho;
  EXPECT_NEAR(count_set(mask) / expected, 1.0, 0.01) << "pixels " << count_set(mask) << " expected " << expected;
  for (auto b : mask.data) ASSERT_TRUE(b == 0 || b == 255);
}

TEST(RenderMask, OffAxisRotatedSphereMatchesRayCasting) {
  const Camera cam = identity_camera(300, 200, 160);
  const Vec3 c(0.12, -0.08, 0.6);
  const double r = 0.1;
  geom::Mesh sphere = test::uv_sphere(Vec3::Zero(), r, 64, 128);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  geom::transform(sphere, rot, c);
  Scene scene;
  scene.add(sphere);
  const Image mask = render_mask(scene, cam);
  const DepthMap depth = render_depth(scene, cam);
  int inside = 0, mismatched = 0;
  for (int v = 0; v < cam.intrinsics.height; ++v)
    for (int u = 0; u < cam.intrinsics.width; ++u) {
      const Vec3 ray = pixel_ray(cam, u, v);
      const double along = c.dot(ray);
      const double dist = (c - along * ray).norm();
      const bool hit = dist < r;
      inside += hit;
      const bool rendered = mask.pixel(u, v)[0] == 255;
      EXPECT_EQ(rendered, depth.at(u, v) > 0);
      if (rendered != hit) {
        ++mismatched;
        // The inscribed polyhedron differs from the sphere by < 0.2% of r.
        EXPECT_GT(dist, r * (1 - 2e-3)) << "pixel " << u << "," << v;
      }
      if (hit && dist < 0.8 * r) {
        const double t = along - std::sqrt(r * r - dist * dist);
        EXPECT_NEAR(depth.at(u, v), t * ray.z(), 3e-4) << "pixel " << u << "," << v;
      }
    }
  EXPECT_GT(inside, 5000);
  EXPECT_LT(mismatched, inside / 50);
}

TEST(RenderDepth, CentrePixelIsDistanceMinusRadius) {
  const Camera cam = identity_camera(400, 256, 256);
  const geom::Mesh sphere = test::uv_sphere(Vec3(0, 0, 0.5), 0.1, 64, 128);
  Scene scene;
  scene.add(sphere);
  const DepthMap depth = render_depth(scene, cam);
  EXPECT_NEAR(depth.at(128, 128), 0.5 - 0.1, 1e-4);
  EXPECT_EQ(depth.at(0, 0), 0.0f);
}

TEST(RenderMask, BoxFaceOnFillsExactPixelRectangle) {
  // Front face z = 1, x in [-0.4, 0.4], y in [-0.2, 0.3]: with f = 100, c = 100 it spans
  // image x in [60, 140], y in [80, 130], so exactly pixels u 60..139, v 80..129.
  const Camera cam = identity_camera(100, 200, 200);
  const geom::Mesh b = test::box(Vec3(-0.4, -0.2, 1), Vec3(0.4, 0.3, 2));
  Scene scene;
  scene.add(b);
  const Image mask = render_mask(scene, cam);
  const DepthMap depth = render_depth(scene, cam);
  for (int v = 0; v < 200; ++v)
    for (int u = 0; u < 200; ++u) {
      const bool expected = u >= 60 && u < 140 && v >= 80 && v < 130;
      ASSERT_EQ(mask.pixel(u, v)[0] == 255, expected) << u << "," << v;
      if (expected) {
        ASSERT_FLOAT_EQ(depth.at(u, v), 1.0f);
      }
    }
}

TEST(RenderMask, EdgesThroughPixelCentresLeaveNoHolesAndNoDoubleCoverage) {
  // A quad at z = 1 tessellated with interior grid lines and diagonals through pixel
  // centres; its outline lies on pixel boundaries (image x, y in [60, 140]).
  const double f = 100, c = 100;
  std::vector<double> lines = {60};
  for (double x = 70.5; x < 140; x += 10) lines.push_back(x);
  lines.push_back(140);
  const int n = int(lines.size());
  geom::Mesh m;
  m.V.resize(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) m.V.row(j * n + i) << (lines[i] - c) / f, (lines[j] - c) / f, 1.0;
  m.F.resize(2 * (n - 1) * (n - 1), 3);
  int k = 0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, d = a + n, e = d + 1;
      if ((i + j) % 2) {
        m.F.row(k++) << a, b, e;
        m.F.row(k++) << a, e, d;
      } else {
        m.F.row(k++) << a, b, d;
        m.F.row(k++) << b, e, d;
      }
    }
  const Camera cam = identity_camera(f, 200, 200);
  Scene scene;
  scene.add(m);
  const GeometryBuffers g = render_geometry(scene, cam);
  for (int v = 0; v < 200; ++v)
    for (int u = 0; u < 200; ++u) {
      const bool expected = u >= 60 && u < 140 && v >= 60 && v < 140;
      ASSERT_EQ(g.face[v * 200 + u] >= 0, expected) << u << "," << v;
    }
  // Each face alone: the coverage counts add up to the union, so no pixel is hit twice.
  long total = 0;
  for (int fi = 0; fi < m.num_faces(); ++fi) {
    geom::Mesh one;
    one.V = m.V;
    one.F = m.F.row(fi);
    Scene s;
    s.add(one);
    total += count_set(render_mask(s, cam));
  }
  EXPECT_EQ(total, 80L * 80L);
}

TEST(RenderGeometry, NearerSurfaceWinsInEitherDrawingOrder) {
  const Camera cam = identity_camera(100, 100, 100);
  const geom::Mesh near_quad = test::quad(Vec3(-1, -1, 1), Vec3(1, -1, 1), Vec3(1, 1, 1), Vec3(-1, 1, 1));
  const geom::Mesh far_quad = test::quad(Vec3(-2, -2, 2), Vec3(2, -2, 2), Vec3(2, 2, 2), Vec3(-2, 2, 2));
  for (int order = 0; order < 2; ++order) {
    Scene scene;
    scene.add(order ? near_quad : far_quad);
    scene.add(order ? far_quad : near_quad);
    const GeometryBuffers g = render_geometry(scene, cam);
    const int near_index = order ? 0 : 1;
    for (std::size_t i = 0; i < g.object.size(); ++i) {
      ASSERT_EQ(g.object[i], near_index);
      ASSERT_FLOAT_EQ(g.depth.z[i], 1.0f);
    }
  }
}

// Random triangles, some crossing the camera plane and the near plane, against a brute-force
// ray caster: visible face and depth must agree wherever the answer is not a near tie.
TEST(RenderGeometry, RandomTrianglesWithNearClippingMatchRayCasting) {
  const Camera cam = identity_camera(40, 64, 48);
  const double near_m = 0.2;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-1.5, 1.5), z(-0.6, 2.5);
  long compared = 0, covered = 0;
  for (int trial = 0; trial < 6; ++trial) {
    geom::Mesh a, b;
    a.V.resize(36, 3);
    a.F.resize(12, 3);
    for (int i = 0; i < 36; ++i) a.V.row(i) << xy(rng), xy(rng), z(rng);
    for (int i = 0; i < 12; ++i) a.F.row(i) << 3 * i, 3 * i + 1, 3 * i + 2;
    b = a;
    b.V.col(2).array() += 0.37;  // a second object, shifted in depth
    b.V.col(0).array() *= -1;
    Scene scene;
    scene.add(a);
    scene.add(b);
    const GeometryBuffers g = render_geometry(scene, cam, near_m);
    for (int v = 0; v < cam.intrinsics.height; ++v)
      for (int u = 0; u < cam.intrinsics.width; ++u) {
        // Ray with z component 1: its parameter is the camera depth.
        const Vec3 d((u + 0.5 - cam.intrinsics.cx) / cam.intrinsics.fx, (v + 0.5 - cam.intrinsics.cy) / cam.intrinsics.fy,
                     1);
        double best = std::numeric_limits<double>::infinity(), second = best;
        int best_obj = -1, best_face = -1;
        bool robust = true;
        for (int o = 0; o < 2; ++o) {
          const geom::Mesh& m = o ? b : a;
          for (int fi = 0; fi < m.num_faces(); ++fi) {
            Vec3 p0, p1, p2;
            m.triangle(fi, p0, p1, p2);
            double margin = 0;
            auto t = test::ray_triangle(Vec3::Zero(), d, p0, p1, p2, margin);
            if (std::abs(margin) < 1e-6) robust = false;
            if (!t) continue;
            if (std::abs(*t - near_m) < 1e-6) robust = false;
            if (*t < near_m) continue;
            if (*t < best) {
              second = best;
              best = *t;
              best_obj = o;
              best_face = fi;
            } else {
              second = std::min(second, *t);
            }
          }
        }
        if (!robust || second - best < 1e-5) continue;
        ++compared;
        const std::size_t idx = std::size_t(v) * g.width + u;
        ASSERT_EQ(g.object[idx], best_obj) << "trial " << trial << " pixel " << u << "," << v;
        if (best_obj < 0) continue;
        ++covered;
        ASSERT_EQ(g.face[idx], best_face) << "trial " << trial << " pixel " << u << "," << v;
        ASSERT_NEAR(g.depth.z[idx], best, 1e-5 * best);
        // The barycentrics reproduce the hit point on the original (unclipped) face.
        const geom::Mesh& m = best_obj ? b : a;
        Vec3 p0, p1, p2;
        m.triangle(best_face, p0, p1, p2);
        const double b1 = g.bary1[idx], b2 = g.bary2[idx];
        const Vec3 p = (1 - b1 - b2) * p0 + b1 * p1 + b2 * p2;
        ASSERT_NEAR((p - best * d).norm(), 0.0, 1e-4 * (1 + (p1 - p0).norm() + (p2 - p0).norm()));
      }
  }
  EXPECT_GT(compared, 6L * 64 * 48 * 9 / 10);
  EXPECT_GT(covered, 2000);
}

TEST(RenderGeometry, CameraInsideClosedSphereSeesItEverywhere) {
  const Camera cam = identity_camera(60, 120, 90);
  const geom::Mesh sphere = test::uv_sphere(Vec3::Zero(), 1.0, 32, 64);
  Scene scene;
  scene.add(sphere);
  const DepthMap depth = render_depth(scene, cam, 0.01);
  for (int v = 0; v < 90; ++v)
    for (int u = 0; u < 120; ++u) {
      const Vec3 ray = pixel_ray(cam, u, v);
      // Inscribed polyhedron of a unit sphere: hit distance in [cos-deviation, 1].
      ASSERT_NEAR(depth.at(u, v), ray.z(), 0.01 * ray.z()) << u << "," << v;
    }
  // Camera exactly on a vertex of the surface (the near plane cuts faces at that vertex).
  Camera on_surface = look_at(cam.intrinsics, Vec3(0, 0, -1), Vec3(0, 0, 0), Vec3(0, 1, 0));
  const DepthMap d2 = render_depth(scene, on_surface, 1e-3);
  int hits = 0;
  for (float z : d2.z) {
    ASSERT_TRUE(std::isfinite(z));
    ASSERT_TRUE(z == 0 || z >= 1e-3f * 0.999f);
    hits += z > 0;
  }
  EXPECT_GT(hits, int(d2.z.size()) * 9 / 10);
}

TEST(RenderGeometry, GeometryBehindCameraIsInvisible) {
  const Camera cam = identity_camera(60, 64, 64);
  const geom::Mesh behind = test::quad(Vec3(-5, -5, -1), Vec3(5, -5, -1), Vec3(5, 5, -0.5), Vec3(-5, 5, -0.5));
  Scene scene;
  scene.add(behind);
  EXPECT_EQ(count_set(render_mask(scene, cam)), 0);
  const Image color = render(scene, cam);
  for (auto b : color.data) ASSERT_EQ(b, 255);
}

TEST(Render, HeadlightLambertShadingFollowsCosine) {
  const Camera cam = identity_camera(100, 200, 200);
  // Counter-clockwise in the picture (y down) means a normal along +z: facing away.
  const geom::Mesh back = test::quad(Vec3(-3, -3, 1), Vec3(3, -3, 1), Vec3(3, 3, 1), Vec3(-3, 3, 1));
  geom::Mesh front = back;
  geom::flip_faces(front);
  RenderOptions opt;
  for (int variant = 0; variant < 4; ++variant) {
    Scene scene;
    scene.add(variant % 2 == 0 ? front : back, Coloring::Uniform).color = Color(0.8f, 0.6f, 0.4f);
    opt.two_sided = variant < 2;
    const Image img = render(scene, cam, opt);
    for (int u : {100, 150, 199}) {
      const int v = 120;
      // Direction to the eye vs the wall normal: cos = 1 / |(x, y, 1)|.
      const Vec3 ray = pixel_ray(cam, u, v);
      const double visible = variant == 3 ? 0.0 : ray.z();  // one-sided: back face gets ambient only
      const double shade = opt.ambient + opt.diffuse * visible;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(img.pixel(u, v)[k], std::lround(255 * shade * scene.objects[0].color[k]), 1);
    }
  }
}

TEST(Render, LabelsMapToPaletteColours) {
  // Six separate face-on quads, labelled 0, 1, 2, 3, 25, -1, drawn unlit.
  const int labels[6] = {0, 1, 2, 3, 25, -1};
  geom::Mesh m;
  m.V.resize(24, 3);
  m.F.resize(12, 3);
  for (int q = 0; q < 6; ++q) {
    const double x0 = -0.6 + 0.2 * q, x1 = x0 + 0.18;
    m.V.row(4 * q + 0) << x0, -0.5, 1;
    m.V.row(4 * q + 1) << x1, -0.5, 1;
    m.V.row(4 * q + 2) << x1, 0.5, 1;
    m.V.row(4 * q + 3) << x0, 0.5, 1;
    m.F.row(2 * q) << 4 * q, 4 * q + 1, 4 * q + 2;
    m.F.row(2 * q + 1) << 4 * q, 4 * q + 2, 4 * q + 3;
    for (int k = 0; k < 4; ++k) m.labels.push_back(labels[q]);
  }
  const Camera cam = identity_camera(100, 140, 120);
  Scene scene;
  scene.add(m);  // Auto -> Label
  RenderOptions opt;
  opt.shading = false;
  const Image img = render(scene, cam, opt);
  for (int q = 0; q < 6; ++q) {
    const int u = int(70 + 100 * (-0.6 + 0.2 * q + 0.09));
    const Color want = palette_color(labels[q]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(img.pixel(u, 60)[k], to_byte(want[k])) << "label " << labels[q];
  }
  EXPECT_EQ(palette_color(25), palette_color(1));
  // Labels must not blend: a quad whose corners carry different labels shows only palette colours.
  geom::Mesh mixed = test::quad(Vec3(-0.5, -0.5, 1), Vec3(0.5, -0.5, 1), Vec3(0.5, 0.5, 1), Vec3(-0.5, 0.5, 1));
  mixed.labels = {4, 5, 6, 7};
  Scene s2;
  s2.add(mixed, Coloring::Label);
  const Image img2 = render(s2, cam, opt);
  for (int v = 0; v < img2.height; ++v)
    for (int u = 0; u < img2.width; ++u) {
      const std::uint8_t* p = img2.pixel(u, v);
      bool known = p[0] == 255 && p[1] == 255 && p[2] == 255;
      for (int l = 4; l <= 7; ++l) {
        const Color c = palette_color(l);
        known = known || (p[0] == to_byte(c[0]) && p[1] == to_byte(c[1]) && p[2] == to_byte(c[2]));
      }
      ASSERT_TRUE(known) << u << "," << v;
    }
}

TEST(Render, VertexColoursArePerspectiveCorrect) {
  // Slanted quad on the plane z = 2 + x, red channel = (x + 1) / 2.
  geom::Mesh m = test::quad(Vec3(-1, -1, 1), Vec3(1, -1, 3), Vec3(1, 1, 3), Vec3(-1, 1, 1));
  m.colors.resize(4, 3);
  m.colors << 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 0;
  const Camera cam = identity_camera(100, 200, 200);
  Scene scene;
  scene.add(m);  // Auto -> Vertex
  RenderOptions opt;
  opt.shading = false;
  const Image img = render(scene, cam, opt);
  double worst_affine = 0;
  int checked = 0;
  for (int u = 0; u < 200; u += 7) {
    const double a = (u + 0.5 - 100) / 100;
    const double z = 2 / (1 - a), x = a * z;  // ray (a, b, 1) meets z = 2 + x
    if (x < -0.98 || x > 0.98) continue;
    const int v = 100;
    const double want = (x + 1) / 2;
    EXPECT_NEAR(img.pixel(u, v)[0], 255 * want, 1.0) << "u " << u;
    // What screen-space (affine) interpolation would give: linear in image x.
    const double sx_left = 100 - 100, sx_right = 100 + 100.0 / 3;
    worst_affine = std::max(worst_affine, std::abs((u + 0.5 - sx_left) / (sx_right - sx_left) - want));
    ++checked;
  }
  EXPECT_GT(checked, 5);
  EXPECT_GT(worst_affine, 0.1);  // the check above distinguishes the two
}

TEST(Render, ScalarsGoThroughTheColormap) {
  geom::Mesh m = test::quad(Vec3(-1, -1, 1), Vec3(1, -1, 1), Vec3(1, 1, 1), Vec3(-1, 1, 1));
  const Camera cam = identity_camera(50, 100, 100);
  Scene scene;
  SceneObject& o = scene.add(m, Coloring::Scalar);
  o.scalar = {10, 30, 30, 10};  // linear in x: 10 at x = -1, 30 at x = 1
  o.colormap = Colormap::Hot;
  RenderOptions opt;
  opt.shading = false;
  const Image img = render(scene, cam, opt);
  for (int u : {5, 30, 50, 77, 94}) {
    const double x = (u + 0.5 - 50) / 50;
    const Color want = colormap(Colormap::Hot, (x + 1) / 2);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(img.pixel(u, 50)[k], 255 * want[k], 1.5) << "u " << u;
  }
  o.scalar_min = 0, o.scalar_max = 40;  // explicit range
  const Image img2 = render(scene, cam, opt);
  for (int u : {5, 50, 94}) {
    const double value = 20 + 10 * (u + 0.5 - 50) / 50;
    const Color want = colormap(Colormap::Hot, value / 40);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(img2.pixel(u, 50)[k], 255 * want[k], 1.5) << "u " << u;
  }
}

TEST(Render, AntialiasingChangesEdgePixelsOnly) {
  const Camera cam = identity_camera(300, 160, 160);
  const geom::Mesh sphere = test::uv_sphere(Vec3(0.01, 0.02, 0.6), 0.1, 32, 64);
  Scene scene;
  scene.add(sphere, Coloring::Uniform).color = Color(0.9f, 0.1f, 0.1f);
  RenderOptions opt;
  opt.shading = false;
  const Image hard = render(scene, cam, opt);
  opt.supersample = 3;
  const Image soft = render(scene, cam, opt);
  const Image mask = render_mask(scene, cam);
  int changed = 0, edge = 0;
  for (int v = 0; v < 160; ++v)
    for (int u = 0; u < 160; ++u) {
      bool any_in = false, any_out = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = std::clamp(u + du, 0, 159), vv = std::clamp(v + dv, 0, 159);
          (mask.pixel(uu, vv)[0] ? any_in : any_out) = true;
        }
      const bool is_edge = any_in && any_out;
      edge += is_edge;
      const bool differs = std::memcmp(hard.pixel(u, v), soft.pixel(u, v), 3) != 0;
      changed += differs;
      if (differs) {
        ASSERT_TRUE(is_edge) << u << "," << v;
        // A blend of the fill and the background.
        EXPECT_GE(soft.pixel(u, v)[0], to_byte(0.9f) - 1);
        EXPECT_LE(soft.pixel(u, v)[1], 255);
      }
    }
  EXPECT_GT(changed, edge / 4);
}

TEST(Render, AlphaIsCoverage) {
  const Camera cam = identity_camera(300, 120, 120);
  const geom::Mesh sphere = test::uv_sphere(Vec3(0, 0, 0.6), 0.1, 32, 64);
  Scene scene;
  scene.add(sphere);
  RenderOptions opt;
  opt.alpha = true;
  opt.supersample = 2;
  const Image img = render(scene, cam, opt);
  ASSERT_EQ(img.channels, 4);
  EXPECT_EQ(img.pixel(60, 60)[3], 255);
  EXPECT_EQ(img.pixel(0, 0)[3], 0);
  int partial = 0;
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 120; ++u) partial += img.pixel(u, v)[3] > 0 && img.pixel(u, v)[3] < 255;
  EXPECT_GT(partial, 50);
}

TEST(Render, RejectsInconsistentInput) {
  const Camera cam = identity_camera(100, 50, 50);
  geom::Mesh m = test::quad(Vec3(-1, -1, 1), Vec3(1, -1, 1), Vec3(1, 1, 1), Vec3(-1, 1, 1));
  Scene scene;
  scene.add(m, Coloring::Vertex);
  EXPECT_THROW(render(scene, cam), InvalidInputError);
  scene.objects[0].coloring = Coloring::Label;
  EXPECT_THROW(render(scene, cam), InvalidInputError);
  scene.objects[0].coloring = Coloring::Scalar;
  EXPECT_THROW(render(scene, cam), InvalidInputError);
  scene.objects[0].coloring = Coloring::Uniform;
  RenderOptions opt;
  opt.supersample = 0;
  EXPECT_THROW(render(scene, cam, opt), InvalidInputError);
  m.F(0, 2) = 7;
  EXPECT_THROW(render_mask(scene, cam), InvalidInputError);
  Scene empty_pointer;
  empty_pointer.objects.emplace_back();
  EXPECT_THROW(render_depth(empty_pointer, cam), InvalidInputError);
}

}  // namespace
}  // namespace oakink::render
