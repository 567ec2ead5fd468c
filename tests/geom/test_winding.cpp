#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "geom/shapes.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/winding.hpp"
#include "testing/testing.hpp"

using namespace oakink::geom;

namespace {

Vec3 random_point(std::mt19937& rng, const Vec3& lo, const Vec3& hi) {
  std::uniform_real_distribution<double> u(0, 1);
  return lo + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo);
}

// Largest gap between a sphere and its inscribed tessellation: r - min distance centre-to-mesh.
double sphere_tessellation_gap(const Mesh& m, const Vec3& centre, double r) {
  double nearest = r;
  Vec3 a, b, c;
  for (int f = 0; f < m.num_faces(); ++f) {
    m.triangle(f, a, b, c);
    nearest = std::min(nearest, closest_point_on_triangle(centre, a, b, c).distance);
  }
  return r - nearest;
}

Mesh keep_faces(const Mesh& m, const std::vector<bool>& keep) {
  Mesh out;
  out.V = m.V;
  std::vector<int> rows;
  for (int f = 0; f < m.num_faces(); ++f)
    if (keep[f]) rows.push_back(f);
  out.F.resize(Eigen::Index(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) out.F.row(Eigen::Index(i)) = m.F.row(rows[i]);
  return out;
}

// Distance from p to the disk of radius a centred at (0, 0, z0) in the plane z = z0.
double disk_distance(const Vec3& p, double z0, double a) {
  const double rho = std::hypot(p.x(), p.y());
  return std::hypot(std::max(0.0, rho - a), p.z() - z0);
}

}  // namespace

TEST(Winding, OctantTriangleIsOneEighth) {
  Mesh m;
  m.V.resize(3, 3);
  m.V << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  // Seen from the origin the triangle covers one octant of directions: 4 pi / 8 steradians.
  EXPECT_NEAR(winding_number_exact(m, Vec3::Zero()), 1.0 / 8, 1e-15);
  flip_faces(m);
  EXPECT_NEAR(winding_number_exact(m, Vec3::Zero()), -1.0 / 8, 1e-15);
  EXPECT_NEAR(winding_number_exact(m, Vec3(2, -1, 0)), 0.0, 1e-15);  // in the plane, off the face
}

TEST(Winding, ClosedShapesMatchAnalyticInsideOutside) {
  std::mt19937 rng(11);
  const Vec3 c(0.01, 0.02, -0.01);
  const double r = 0.05;
  const Mesh sphere = shapes::make_uv_sphere(c, r, 16, 32);
  const double gap = sphere_tessellation_gap(sphere, c, r);
  const Mesh box = shapes::make_box(Vec3(-0.03, -0.02, -0.01), Vec3(0.03, 0.02, 0.01));
  const double R = 0.1, rt = 0.025;
  const Mesh torus = shapes::make_torus(R, rt, 64, 32);
  struct Case {
    const Mesh* mesh;
    std::function<double(const Vec3&)> analytic_sdf;  // < 0 inside
    double margin;                                    // tessellation error
  };
  const Case cases[] = {
      {&sphere, [&](const Vec3& p) { return (p - c).norm() - r; }, gap + 1e-9},
      {&box, [](const Vec3& p) {
         const Vec3 q = p.cwiseAbs() - Vec3(0.03, 0.02, 0.01);
         return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
       }, 1e-9},
      {&torus, [&](const Vec3& p) { return std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) - rt; }, 3e-3},
  };
  for (const Case& k : cases) {
    const WindingNumber fast(*k.mesh);
    AABB box_of;
    for (int i = 0; i < k.mesh->num_vertices(); ++i) box_of.extend(k.mesh->vertex(i));
    const Vec3 pad = 0.3 * box_of.extent();
    int inside = 0, tested = 0;
    for (int i = 0; i < 400; ++i) {
      const Vec3 p = random_point(rng, box_of.min - pad, box_of.max + pad);
      const double s = k.analytic_sdf(p);
      if (std::abs(s) < k.margin) continue;
      ++tested;
      const double expected = s < 0 ? 1.0 : 0.0;
      inside += s < 0;
      EXPECT_NEAR(winding_number_exact(*k.mesh, p), expected, 1e-10);
      EXPECT_NEAR(fast(p), expected, 1e-2);
      EXPECT_EQ(fast.inside(p), s < 0);
    }
    EXPECT_GT(inside, 20);
    EXPECT_GT(tested, 300);
  }
}

TEST(Winding, OpenSphereWithCapRemoved) {
  const double r = 1.0;
  const int n_lat = 24, bands = 3;  // remove the 3 northern bands: a hole at polar angle 22.5 deg
  const Mesh sphere = shapes::make_uv_sphere(Vec3::Zero(), r, n_lat, 36);
  const double theta = std::numbers::pi * bands / n_lat, z0 = r * std::cos(theta);
  std::vector<bool> keep(sphere.num_faces()), removed(sphere.num_faces());
  for (int f = 0; f < sphere.num_faces(); ++f) {
    bool cap = true;
    for (int k = 0; k < 3; ++k) cap = cap && sphere.V(sphere.F(f, k), 2) >= z0 - 1e-12;
    removed[f] = cap;
    keep[f] = !cap;
  }
  const Mesh open = keep_faces(sphere, keep), cap = keep_faces(sphere, removed);
  ASSERT_EQ(cap.num_faces(), 36 * (2 * bands - 1));
  const WindingNumber fast(open);
  const Vec3 centre = Vec3::Zero();
  // The removed faces carry exactly the missing solid angle.
  EXPECT_NEAR(winding_number_exact(open, centre) + winding_number_exact(cap, centre), 1.0, 1e-12);
  // ~ 1 - (1 - cos theta) / 2 for a round hole; the polygonal hole is slightly smaller.
  const double round_hole = 1 - (1 - std::cos(theta)) / 2;
  EXPECT_NEAR(winding_number_exact(open, centre), round_hole, 2e-3);
  EXPECT_GT(winding_number_exact(open, centre), round_hole);
  EXPECT_NEAR(fast(centre), winding_number_exact(open, centre), 5e-3);
  for (const Vec3& far : {Vec3(100, 0, 0), Vec3(0, 0, 100), Vec3(0, -60, -80)}) {
    EXPECT_LT(std::abs(winding_number_exact(open, far)), 1e-4);
    EXPECT_LT(std::abs(fast(far)), 1e-4);
  }
  // Classification away from the hole; the tessellation gap of the sphere is kept out as well.
  const double gap = sphere_tessellation_gap(sphere, centre, r);
  std::mt19937 rng(12);
  int tested = 0, inside = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 p = random_point(rng, Vec3::Constant(-1.5), Vec3::Constant(1.5));
    if (disk_distance(p, z0, r * std::sin(theta)) < 0.2 * r) continue;
    if (std::abs(p.norm() - r) < gap + 1e-9) continue;
    ++tested;
    inside += p.norm() < r;
    EXPECT_EQ(fast.inside(p), p.norm() < r) << p.transpose() << " w " << fast(p);
  }
  EXPECT_GT(tested, 800);
  EXPECT_GT(inside, 100);
}

TEST(Winding, OpenBoxMissingOneFace) {
  const Mesh box = shapes::make_box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  std::vector<bool> keep(12, true);
  for (int f = 0; f < 12; ++f) {  // drop the top face z = 1
    bool top = true;
    for (int k = 0; k < 3; ++k) top = top && box.V(box.F(f, k), 2) == 1.0;
    keep[f] = !top;
  }
  const Mesh open = keep_faces(box, keep);
  ASSERT_EQ(open.num_faces(), 10);
  const WindingNumber fast(open);
  EXPECT_NEAR(winding_number_exact(open, Vec3::Zero()), 5.0 / 6, 1e-14);  // 5 of 6 faces
  EXPECT_NEAR(fast(Vec3::Zero()), 5.0 / 6, 1e-3);
  EXPECT_LT(std::abs(winding_number_exact(open, Vec3(0, 0, 200))), 1e-4);
  EXPECT_LT(std::abs(fast(Vec3(150, -20, 10))), 1e-4);
  std::mt19937 rng(13);
  int tested = 0, inside = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 p = random_point(rng, Vec3::Constant(-2), Vec3::Constant(2));
    // Distance to the missing square z = 1, |x|, |y| <= 1.
    const Vec3 on_hole(std::clamp(p.x(), -1.0, 1.0), std::clamp(p.y(), -1.0, 1.0), 1.0);
    if ((p - on_hole).norm() < 0.3) continue;
    ++tested;
    const bool truth = p.cwiseAbs().maxCoeff() < 1;
    inside += truth;
    EXPECT_EQ(fast.inside(p), truth) << p.transpose() << " w " << fast(p);
  }
  EXPECT_GT(tested, 800);
  EXPECT_GT(inside, 50);
}

TEST(Winding, FastAgreesWithExactOnRandomPoints) {
  const Mesh meshes[] = {shapes::make_torus(0.1, 0.03, 64, 32),
                         shapes::make_uv_sphere(Vec3(0, 0, 0), 0.05, 24, 48)};
  std::mt19937 rng(14);
  for (const Mesh& m : meshes) {
    const WindingNumber fast(m);
    const AABB box = Bvh(m).bounds();
    double worst = 0;
    for (int i = 0; i < 300; ++i) {
      const Vec3 p = random_point(rng, box.min - box.extent(), box.max + box.extent());
      worst = std::max(worst, std::abs(fast(p) - winding_number_exact(m, p)));
    }
    EXPECT_LT(worst, 1e-2);
  }
}

TEST(Winding, FastAgreesWithExactOnYcbScan) {
  OAKINK_REQUIRE_YCB(path, "011_banana.obj");
  const Mesh m = read_mesh(path);
  const WindingNumber fast(m);
  const AABB box = Bvh(m).bounds();
  std::mt19937 rng(15);
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec3 p = random_point(rng, box.min - 0.3 * box.extent(), box.max + 0.3 * box.extent());
    worst = std::max(worst, std::abs(fast(p) - winding_number_exact(m, p)));
  }
  EXPECT_LT(worst, 1e-2);
  const double beyond = fast(box.max + 10 * box.extent());
  EXPECT_LT(std::abs(beyond), 1e-3);
}

TEST(Winding, RejectsBadInput) {
  const Mesh box = shapes::make_box(Vec3::Zero(), Vec3::Ones());
  EXPECT_THROW(WindingNumber(box, 0.0), oakink::InvalidInputError);
  EXPECT_THROW(WindingNumber(box, -1.0), oakink::InvalidInputError);
  Mesh empty;
  EXPECT_THROW(WindingNumber{empty}, oakink::InvalidInputError);
  Mesh bad = box;
  bad.F(0, 0) = -1;
  EXPECT_THROW(winding_number_exact(bad, Vec3::Zero()), oakink::InvalidInputError);
}
