#include <gtest/gtest.h>

#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/sampling.hpp"
#include "shapes.hpp"

using namespace oakink::geom;

namespace {

// A sphere with three Gaussian bumps (no rotational symmetry), as a mesh.
Mesh bumpy_sphere() {
  Mesh m = shapes::make_uv_sphere(Vec3::Zero(), 0.05, 48, 96);
  const Vec3 bumps[3] = {Vec3(1, 0, 0), Vec3(0, 0.6, 0.8), Vec3(-0.6, -0.8, 0)};
  const double height[3] = {0.012, 0.008, 0.005};
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3 d = m.V.row(v).transpose().normalized();
    double r = 0.05;
    for (int b = 0; b < 3; ++b) r += height[b] * std::exp(-(d - bumps[b]).squaredNorm() / 0.08);
    m.V.row(v) = (r * d).transpose();
  }
  return m;
}

struct Problem {
  MatX3d source, target, target_normals;
  Eigen::Matrix3d R;
  Vec3 t;
};

// target = R * source + t exactly, for a small known (R, t).
Problem make_problem(const Mesh& mesh, int n, double angle_rad = 0.12) {
  const SurfaceSamples s = sample_poisson_disk(mesh, n, 5);
  Problem p;
  p.target = s.points;
  p.target_normals = s.normals;
  p.R = Eigen::AngleAxisd(angle_rad, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  p.t = angle_rad / 0.12 * Vec3(0.004, -0.006, 0.003);
  p.source = ((p.target.rowwise() - p.t.transpose()) * p.R).eval();  // R^T (x - t), row-wise
  return p;
}

}  // namespace

TEST(Icp, PointToPointRecoversKnownTransform) {
  // ICP is local: a 3.4 deg, 4 mm motion (at 6.9 deg point-to-point stalls in a local
  // minimum of the bumpy sphere at 2 mm RMS; point-to-plane still converges, below).
  for (const Mesh& mesh : {bumpy_sphere(), shapes::make_box(Vec3(0, 0, 0), Vec3(0.08, 0.05, 0.03))}) {
    const Problem p = make_problem(mesh, 1500, 0.06);
    const IcpResult r = icp(p.source, p.target, {});
    EXPECT_TRUE(r.converged) << r.summary();
    EXPECT_LT((r.R - p.R).norm(), 1e-6) << r.summary();
    EXPECT_LT((r.t - p.t).norm(), 1e-6) << r.summary();
    EXPECT_LT(r.rms_m, 1e-8);
    EXPECT_EQ(r.correspondences, 1500);
    EXPECT_NEAR(r.R.determinant(), 1.0, 1e-12);
  }
}

TEST(Icp, PointToPlaneRecoversKnownTransform) {
  for (const Mesh& mesh : {bumpy_sphere(), shapes::make_box(Vec3(0, 0, 0), Vec3(0.08, 0.05, 0.03))}) {
    const Problem p = make_problem(mesh, 1500);
    IcpOptions options;
    options.method = IcpMethod::PointToPlane;
    const IcpResult r = icp(p.source, p.target, options, &p.target_normals);
    EXPECT_TRUE(r.converged) << r.summary();
    EXPECT_LT((r.R - p.R).norm(), 1e-6) << r.summary();
    EXPECT_LT((r.t - p.t).norm(), 1e-6) << r.summary();
    EXPECT_LT(r.rms_m, 1e-8);
  }
}

TEST(Icp, PointToPlaneConvergesInFewerIterations) {
  const Problem p = make_problem(bumpy_sphere(), 1500);
  IcpOptions plane;
  plane.method = IcpMethod::PointToPlane;
  const IcpResult a = icp(p.source, p.target, {});
  const IcpResult b = icp(p.source, p.target, plane, &p.target_normals);
  EXPECT_LE(b.iterations, a.iterations) << a.summary() << "\n" << b.summary();
}

TEST(Icp, ReportsNonConvergenceAndFiltersPairs) {
  const Problem p = make_problem(bumpy_sphere(), 800);
  IcpOptions options;
  options.max_iterations = 1;
  const IcpResult r = icp(p.source, p.target, options);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_NE(r.summary().find("did not converge"), std::string::npos);
  EXPECT_NE(r.summary().find("max_iterations"), std::string::npos);

  options = {};
  options.max_correspondence_m = 1e-9;  // nothing pairs up
  const IcpResult none = icp(p.source, p.target, options);
  EXPECT_FALSE(none.converged);
  EXPECT_EQ(none.iterations, 0);
  EXPECT_TRUE(none.R.isIdentity());
}

TEST(Icp, RejectsBadInput) {
  const Problem p = make_problem(bumpy_sphere(), 100);
  IcpOptions plane;
  plane.method = IcpMethod::PointToPlane;
  EXPECT_THROW(icp(p.source, p.target, plane), oakink::InvalidInputError);
  EXPECT_THROW(icp(p.source.topRows(2), p.target), oakink::InvalidInputError);
  EXPECT_THROW(icp(p.source, MatX3d(0, 3)), oakink::InvalidInputError);
}
