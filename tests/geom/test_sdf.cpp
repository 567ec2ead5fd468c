#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geom/shapes.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/sdf.hpp"
#include "testing/testing.hpp"

using namespace oakink::geom;

namespace {

Vec3 random_point(std::mt19937& rng, const Vec3& lo, const Vec3& hi) {
  std::uniform_real_distribution<double> u(0, 1);
  return lo + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo);
}

double box_sdf(const Vec3& p, const Vec3& half) {
  const Vec3 q = p.cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double brute_force_distance(const Mesh& m, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 a, b, c;
  for (int f = 0; f < m.num_faces(); ++f) {
    m.triangle(f, a, b, c);
    best = std::min(best, closest_point_on_triangle(p, a, b, c).distance);
  }
  return best;
}

double sphere_tessellation_gap(const Mesh& m, const Vec3& centre, double r) {
  double nearest = r;
  Vec3 a, b, c;
  for (int f = 0; f < m.num_faces(); ++f) {
    m.triangle(f, a, b, c);
    nearest = std::min(nearest, closest_point_on_triangle(centre, a, b, c).distance);
  }
  return r - nearest;
}

const SignMethod kMethods[] = {SignMethod::WindingNumber, SignMethod::PseudoNormal};

const char* name(SignMethod m) { return m == SignMethod::WindingNumber ? "winding" : "pseudo-normal"; }

}  // namespace

TEST(SignedDistance, BoxMatchesAnalyticForEachSignMethod) {
  const Vec3 half(0.1, 0.05, 0.025);
  const Mesh box = shapes::make_box(-half, half);
  std::mt19937 rng(21);
  for (SignMethod method : kMethods) {
    const SignedDistance sdf(box, method);
    for (int i = 0; i < 2000; ++i) {
      const Vec3 p = random_point(rng, -3 * half, 3 * half);  // many closest corners and edges
      EXPECT_NEAR(sdf(p), box_sdf(p, half), 1e-12) << name(method) << " at " << p.transpose();
    }
    // Just outside/inside next to a corner and an edge, and on the surface.
    EXPECT_GT(sdf(Vec3(0.1001, 0.0501, 0.0251)), 0) << name(method);
    EXPECT_LT(sdf(Vec3(0.0999, 0.0499, 0.0249)), 0) << name(method);
    EXPECT_GT(sdf(Vec3(0.1001, 0.0501, 0.0)), 0) << name(method);
    EXPECT_LT(sdf(Vec3(0.0999, 0.0499, 0.0)), 0) << name(method);
    EXPECT_NEAR(sdf(Vec3(0.1, 0.01, 0.02)), 0.0, 1e-15) << name(method);  // on the surface
    // A face diagonal (an edge shared by two coplanar triangles) from inside.
    EXPECT_NEAR(sdf(Vec3(0.0, 0.0, -0.02)), -0.005, 1e-15) << name(method);
  }
}

TEST(SignedDistance, SphereWithinTessellationErrorOfAnalytic) {
  const Vec3 c(0.02, -0.01, 0.03);
  const double r = 0.05;
  const Mesh sphere = shapes::make_uv_sphere(c, r, 24, 48);
  const double gap = sphere_tessellation_gap(sphere, c, r);
  ASSERT_GT(gap, 0);
  ASSERT_LT(gap, 0.01 * r);
  std::mt19937 rng(22);
  for (SignMethod method : kMethods) {
    const SignedDistance sdf(sphere, method);
    for (int i = 0; i < 1000; ++i) {
      const Vec3 p = random_point(rng, c - Vec3::Constant(2 * r), c + Vec3::Constant(2 * r));
      EXPECT_NEAR(sdf(p), (p - c).norm() - r, gap + 1e-12) << name(method);
    }
  }
}

TEST(SignedDistance, TorusMatchesBruteForceDistanceAndAnalyticSign) {
  const double R = 0.1, rt = 0.03;
  const Mesh torus = shapes::make_torus(R, rt, 48, 24);
  std::mt19937 rng(23);
  for (SignMethod method : kMethods) {
    const SignedDistance sdf(torus, method);
    int inside = 0;
    for (int i = 0; i < 500; ++i) {
      const Vec3 p = random_point(rng, Vec3(-0.15, -0.15, -0.05), Vec3(0.15, 0.15, 0.05));
      ClosestPoint cp;
      const double s = sdf.query(p, &cp);
      EXPECT_NEAR(std::abs(s), brute_force_distance(torus, p), 1e-12);
      EXPECT_NEAR((p - cp.point).norm(), std::abs(s), 1e-15);
      const double analytic = std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) - rt;
      if (std::abs(analytic) > 4e-3) {  // beyond the tessellation error
        EXPECT_EQ(s < 0, analytic < 0) << name(method) << " at " << p.transpose();
        inside += analytic < 0;
      }
    }
    EXPECT_GT(inside, 30);
  }
}

TEST(SignedDistance, BatchedMatchesSingleQueries) {
  const Mesh torus = shapes::make_torus(0.1, 0.03, 32, 16);
  std::mt19937 rng(24);
  MatX3d P(3000, 3);
  for (int i = 0; i < P.rows(); ++i)
    P.row(i) = random_point(rng, Vec3(-0.15, -0.15, -0.05), Vec3(0.15, 0.15, 0.05)).transpose();
  for (SignMethod method : kMethods) {
    const SignedDistance sdf(torus, method);
    const Eigen::VectorXd batched = sdf(P);
    const Eigen::VectorXd one_shot = signed_distance(torus, P, method);
    ASSERT_EQ(batched.size(), P.rows());
    for (int i = 0; i < P.rows(); ++i) {
      const double single = sdf(Vec3(P.row(i).transpose()));
      EXPECT_EQ(batched[i], single);
      EXPECT_EQ(one_shot[i], single);
    }
  }
  EXPECT_EQ(SignedDistance(torus)(MatX3d(0, 3)).size(), 0);
}

TEST(SignedDistance, YcbScanDistanceMatchesBruteForce) {
  OAKINK_REQUIRE_YCB(path, "011_banana.obj");
  const Mesh m = read_mesh(path);
  const SignedDistance sdf(m);
  const AABB box = sdf.bvh().bounds();
  std::mt19937 rng(25);
  for (int i = 0; i < 30; ++i) {
    const Vec3 p = random_point(rng, box.min - 0.2 * box.extent(), box.max + 0.2 * box.extent());
    const double s = sdf(p);
    EXPECT_NEAR(std::abs(s), brute_force_distance(m, p), 1e-12);
    EXPECT_EQ(s < 0, winding_number_exact(m, p) > 0.5);
  }
}

TEST(SignedDistance, RejectsEmptyMesh) {
  EXPECT_THROW(SignedDistance{Mesh{}}, oakink::InvalidInputError);
  EXPECT_THROW(SignedDistance(Mesh{}, SignMethod::PseudoNormal), oakink::InvalidInputError);
}

namespace {
struct SphereGrid {
  Vec3 c{0.01, 0.0, -0.02};
  double r = 0.05;
  Mesh mesh = shapes::make_uv_sphere(c, r, 24, 48);
  SignedDistance sdf{mesh};
  double pitch = 0.008;
  SdfGrid grid{sdf, sdf.bvh().bounds(), pitch, 0.02};
};
const SphereGrid& sphere_grid() {
  static const SphereGrid g;
  return g;
}
}  // namespace

TEST(SdfGrid, CoversPaddedBoundsAndNodesEqualExact) {
  const SphereGrid& s = sphere_grid();
  const Grid3& g = s.grid.grid();
  const AABB box = s.sdf.bvh().bounds();
  EXPECT_LT((g.origin - (box.min - Vec3::Constant(0.02))).norm(), 1e-15);
  for (int k = 0; k < 3; ++k) {
    const int n = k == 0 ? g.nx : (k == 1 ? g.ny : g.nz);
    const double top = g.origin[k] + g.pitch * (n - 1);
    EXPECT_GE(top, box.max[k] + 0.02 - 1e-12);
    EXPECT_LT(top, box.max[k] + 0.02 + g.pitch);
  }
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Vec3 p = g.point(i, j, k);
        ASSERT_NEAR(s.grid.value(p), s.sdf(p), 1e-12);
      }
}

TEST(SdfGrid, GradientMatchesFiniteDifferencesInsideAndOutside) {
  const SphereGrid& s = sphere_grid();
  const Grid3& g = s.grid.grid();
  const Vec3 lo = g.origin, hi = g.point(g.nx - 1, g.ny - 1, g.nz - 1);
  std::mt19937 rng(26);
  const double h = 1e-7;
  for (int i = 0; i < 500; ++i) {
    // A third of the points beyond the grid box, where the extension holds.
    const Vec3 p = random_point(rng, lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo));
    Vec3 grad;
    const double v = s.grid.value_and_gradient(p, &grad);
    EXPECT_EQ(v, s.grid.value(p));
    for (int k = 0; k < 3; ++k) {
      Vec3 e = Vec3::Zero();
      e[k] = h;
      const double fd = (s.grid.value(p + e) - s.grid.value(p - e)) / (2 * h);
      EXPECT_NEAR(grad[k], fd, 1e-5) << "axis " << k << " at " << p.transpose();
    }
  }
}

// Interpolating the gradient of a field whose level sets have curvature 1 / d errs by about
// pitch / d; the value errs by a fraction of the pitch (most near the kink at the centre).
TEST(SdfGrid, SphereGradientIsRadialUnitAndErrorBelowPitch) {
  const SphereGrid& s = sphere_grid();
  std::mt19937 rng(27);
  double worst_error = 0, worst_error_away = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p = random_point(rng, s.c - Vec3::Constant(1.3 * s.r), s.c + Vec3::Constant(1.3 * s.r));
    Vec3 grad;
    const double v = s.grid.value_and_gradient(p, &grad);
    const double d = (p - s.c).norm(), error = std::abs(v - s.sdf(p));
    worst_error = std::max(worst_error, error);
    if (d < 2 * s.pitch) continue;
    if (d > 4 * s.pitch) worst_error_away = std::max(worst_error_away, error);
    const double tolerance = s.pitch / d + 0.02;
    EXPECT_NEAR(grad.norm(), 1.0, tolerance) << p.transpose();
    EXPECT_LT(std::acos(std::min(1.0, grad.normalized().dot((p - s.c) / d))), tolerance) << p.transpose();
  }
  EXPECT_LT(worst_error, s.pitch);
  EXPECT_LT(worst_error_away, 0.1 * s.pitch);
}

TEST(SdfGrid, OutsideTheGridAddsTheDistanceToTheBox) {
  const SphereGrid& s = sphere_grid();
  const Grid3& g = s.grid.grid();
  const Vec3 hi = g.point(g.nx - 1, g.ny - 1, g.nz - 1);
  const Vec3 q(hi.x(), 0.5 * (g.origin.y() + hi.y()) + 0.0013, hi.z());  // on an edge of the box
  const Vec3 p = q + Vec3(0.03, 0, 0.04);                                 // 5 cm beyond it
  Vec3 grad;
  EXPECT_NEAR(s.grid.value_and_gradient(p, &grad), s.grid.value(q) + 0.05, 1e-14);
  Vec3 grad_q;
  s.grid.value_and_gradient(q, &grad_q);
  EXPECT_NEAR(grad.x(), 0.6, 1e-14);
  EXPECT_NEAR(grad.z(), 0.8, 1e-14);
  EXPECT_NEAR(grad.y(), grad_q.y(), 1e-12);  // unclamped axis: the interpolant's slope
}

TEST(SdfGrid, LinearFieldIsReproducedExactly) {
  Grid3 g;
  g.origin = Vec3(-1, 0.5, 2);
  g.pitch = 0.25;
  g.nx = 5;
  g.ny = 4;
  g.nz = 3;
  const Vec3 a(0.3, -1.2, 2.0);
  auto f = [&](const Vec3& p) { return a.dot(p) + 0.7; };
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) g.values.push_back(f(g.point(i, j, k)));
  const SdfGrid grid(g);
  std::mt19937 rng(28);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p = random_point(rng, g.origin, g.point(g.nx - 1, g.ny - 1, g.nz - 1));
    Vec3 grad;
    EXPECT_NEAR(grid.value_and_gradient(p, &grad), f(p), 1e-12);
    EXPECT_LT((grad - a).norm(), 1e-12);
  }
}

TEST(SdfGrid, RejectsBadInput) {
  const SphereGrid& s = sphere_grid();
  const AABB box = s.sdf.bvh().bounds();
  EXPECT_THROW(SdfGrid(s.sdf, box, 0.0), oakink::InvalidInputError);
  EXPECT_THROW(SdfGrid(s.sdf, box, -1.0), oakink::InvalidInputError);
  EXPECT_THROW(SdfGrid(s.sdf, box, 0.01, -0.1), oakink::InvalidInputError);
  EXPECT_THROW(SdfGrid(s.sdf, AABB{}, 0.01), oakink::InvalidInputError);
  EXPECT_THROW(SdfGrid(s.sdf, box, 1e-7), oakink::InvalidInputError);  // ~1e15 nodes
  Grid3 g;
  g.nx = g.ny = g.nz = 2;
  g.pitch = 1;
  g.values.assign(7, 0.0);
  EXPECT_THROW(SdfGrid{g}, oakink::InvalidInputError);
  g.values.assign(8, 0.0);
  g.pitch = 0;
  EXPECT_THROW(SdfGrid{g}, oakink::InvalidInputError);
  g.pitch = 1;
  g.nx = 1;
  EXPECT_THROW(SdfGrid{g}, oakink::InvalidInputError);
  EXPECT_THROW(SdfGrid().value(Vec3::Zero()), oakink::InvalidInputError);
}
