#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/geom/sampling.hpp"
#include "shapes.hpp"

using namespace oakink::geom;

namespace {

double min_pairwise_distance(const MatX3d& P) {
  const KdTree tree(P);
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> idx;
  std::vector<double> d2;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    tree.knn(P.row(i).transpose(), 2, idx, d2);
    best = std::min(best, std::sqrt(d2[1]));
  }
  return best;
}

MatX3d random_points(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  MatX3d P(n, 3);
  for (int i = 0; i < n; ++i) P.row(i) << u(rng), u(rng), 0.3 * u(rng);
  return P;
}

}  // namespace

TEST(Sampling, UniformPointsLieOnTheirFacesAndAreDeterministic) {
  const Mesh box = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 2, 3));
  const SurfaceSamples a = sample_uniform(box, 500, 7);
  const SurfaceSamples b = sample_uniform(box, 500, 7);
  const SurfaceSamples c = sample_uniform(box, 500, 8);
  ASSERT_EQ(a.points.rows(), 500);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
  const MatX3d fn = face_normals(box);
  for (int i = 0; i < 500; ++i) {
    const int f = a.faces[i];
    Vec3 p0, p1, p2;
    box.triangle(f, p0, p1, p2);
    const Vec3 w = a.barycentric.row(i).transpose();
    EXPECT_NEAR(w.sum(), 1.0, 1e-12);
    EXPECT_GE(w.minCoeff(), 0.0);
    EXPECT_LT((w[0] * p0 + w[1] * p1 + w[2] * p2 - a.points.row(i).transpose()).norm(), 1e-12);
    EXPECT_LT((a.normals.row(i) - fn.row(f)).norm(), 1e-12);
  }
}

TEST(Sampling, UniformIsAreaWeighted) {
  // Box 1 x 2 x 3: the z faces hold 2/22 of the area each, the x faces 6/22, the y faces 3/22.
  Mesh box = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 2, 3));
  // A zero-area sliver must never be sampled.
  box.F.conservativeResize(13, 3);
  box.F.row(12) << 0, 1, 1;
  const int n = 44000;
  const SurfaceSamples s = sample_uniform(box, n, 1);
  std::vector<int> per_face_pair(6, 0);
  for (int f : s.faces) {
    ASSERT_LT(f, 12);
    ++per_face_pair[f / 2];
  }
  const double expected[6] = {2, 2, 3, 3, 6, 6};
  for (int k = 0; k < 6; ++k) {
    const double p = expected[k] / 22.0;
    const double sigma = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(per_face_pair[k], n * p, 4 * sigma) << "face pair " << k;
  }
  // Within one face, the barycentric coordinates are uniform: mean 1/3 each.
  Vec3 mean = s.barycentric.colwise().mean().transpose();
  EXPECT_NEAR(mean[0], 1.0 / 3, 0.01);
  EXPECT_NEAR(mean[1], 1.0 / 3, 0.01);
}

TEST(Sampling, PoissonDiskHasLargeMinimumSpacing) {
  const Mesh sphere = shapes::make_uv_sphere(Vec3(0.1, 0, 0), 0.05, 40, 80);
  const int n = 1500;
  const SurfaceSamples p = sample_poisson_disk(sphere, n, 3);
  const SurfaceSamples u = sample_uniform(sphere, n, 3);
  ASSERT_EQ(p.points.rows(), n);
  double area = 0;
  for (int f = 0; f < sphere.num_faces(); ++f) {
    Vec3 a, b, c;
    sphere.triangle(f, a, b, c);
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  // Distance between neighbours of a hexagonal packing of n points on the area.
  const double hex = std::sqrt(2 * area / (std::sqrt(3.0) * n));
  const double dp = min_pairwise_distance(p.points), du = min_pairwise_distance(u.points);
  EXPECT_GT(dp, 0.6 * hex);
  EXPECT_LT(dp, hex);
  EXPECT_GT(dp, 10 * du);
  // Samples keep their surface data: each point is on its face.
  for (int i = 0; i < n; ++i) {
    Vec3 a, b, c;
    sphere.triangle(p.faces[i], a, b, c);
    const Vec3 w = p.barycentric.row(i).transpose();
    EXPECT_LT((w[0] * a + w[1] * b + w[2] * c - p.points.row(i).transpose()).norm(), 1e-12);
  }
  // Deterministic.
  EXPECT_EQ(sample_poisson_disk(sphere, n, 3).points, p.points);
  EXPECT_EQ(sample_poisson_disk(sphere, 0, 3).points.rows(), 0);
}

TEST(Sampling, RejectsBadInput) {
  const Mesh box = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_THROW(sample_uniform(box, -1), oakink::InvalidInputError);
  EXPECT_THROW(sample_uniform(Mesh{}, 10), oakink::InvalidInputError);
  Mesh flat = box;
  flat.V.col(2).setZero();
  flat.V.col(1).setZero();
  EXPECT_THROW(sample_poisson_disk(flat, 10), oakink::InvalidInputError);
}

TEST(KdTree, MatchesBruteForce) {
  const MatX3d P = random_points(3000, 11);
  const MatX3d Q = random_points(200, 12);
  const KdTree tree(P);
  std::vector<int> idx;
  std::vector<double> d2;
  for (Eigen::Index qi = 0; qi < Q.rows(); ++qi) {
    const Vec3 q = Q.row(qi).transpose();
    std::vector<std::pair<double, int>> all;
    for (Eigen::Index i = 0; i < P.rows(); ++i) all.push_back({(P.row(i).transpose() - q).squaredNorm(), int(i)});
    std::sort(all.begin(), all.end());
    double best2 = -1;
    EXPECT_EQ(tree.nearest(q, &best2), all[0].second);
    EXPECT_NEAR(best2, all[0].first, 1e-14);

    tree.knn(q, 9, idx, d2);
    ASSERT_EQ(idx.size(), 9u);
    for (int k = 0; k < 9; ++k) {
      EXPECT_EQ(idx[k], all[k].second);
      EXPECT_NEAR(d2[k], all[k].first, 1e-14);
    }

    const double r = 0.15;
    tree.radius(q, r, idx);
    std::vector<int> expect;
    for (const auto& [dist2, i] : all)
      if (dist2 < r * r) expect.push_back(i);
    std::sort(idx.begin(), idx.end());
    std::sort(expect.begin(), expect.end());
    EXPECT_EQ(idx, expect);
  }
}

TEST(KdTree, SmallAndEmptySets) {
  MatX3d two(2, 3);
  two << 0, 0, 0, 1, 0, 0;
  KdTree tree(two);
  std::vector<int> idx;
  std::vector<double> d2;
  tree.knn(Vec3(0.9, 0, 0), 5, idx, d2);
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(idx[0], 1);
  EXPECT_EQ(idx[1], 0);
  KdTree moved(std::move(tree));
  EXPECT_EQ(moved.nearest(Vec3(0.2, 0, 0)), 0);
  EXPECT_EQ(moved.points().rows(), 2);

  const KdTree empty{MatX3d(0, 3)};
  double dist2 = 0;
  EXPECT_EQ(empty.nearest(Vec3::Zero(), &dist2), -1);
  EXPECT_TRUE(std::isinf(dist2));
  empty.knn(Vec3::Zero(), 3, idx, d2);
  EXPECT_TRUE(idx.empty());
  empty.radius(Vec3::Zero(), 1.0, idx);
  EXPECT_TRUE(idx.empty());

  MatX3d bad = two;
  bad(1, 1) = std::nan("");
  EXPECT_THROW(KdTree{bad}, oakink::InvalidInputError);
}
