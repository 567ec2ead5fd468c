#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "geom/shapes.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/geom/io.hpp"
#include "testing/testing.hpp"

using namespace oakink::geom;

namespace {

Vec3 random_point(std::mt19937& rng, const Vec3& lo, const Vec3& hi) {
  std::uniform_real_distribution<double> u(0, 1);
  return lo + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo);
}

Vec3 random_direction(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Vec3(n(rng), n(rng), n(rng)).normalized();
}

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Independent reference: projection onto the plane when it falls inside, else the nearest edge.
double reference_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  double best = std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
  const Vec3 n = (b - a).cross(c - a);
  if (n.norm() > 1e-12 * (b - a).squaredNorm()) {
    const Vec3 un = n.normalized();
    const Vec3 q = p - un.dot(p - a) * un;
    const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                        (a - c).cross(q - c).dot(n) >= 0;
    if (inside) best = std::min(best, (p - q).norm());
  }
  return best;
}

double brute_force_distance(const Mesh& m, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 a, b, c;
  for (int f = 0; f < m.num_faces(); ++f) {
    m.triangle(f, a, b, c);
    best = std::min(best, reference_triangle_distance(p, a, b, c));
  }
  return best;
}

// Moller-Trumbore, two-sided: the first hit with t in [t_min, t_max] over all triangles.
double brute_force_ray(const Mesh& m, const Vec3& o, const Vec3& d, double t_min, double t_max) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 a, b, c;
  for (int f = 0; f < m.num_faces(); ++f) {
    m.triangle(f, a, b, c);
    const Vec3 e1 = b - a, e2 = c - a, pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-300) continue;
    const Vec3 tv = o - a;
    const double u = tv.dot(pv) / det;
    const Vec3 qv = tv.cross(e1);
    const double v = d.dot(qv) / det;
    const double t = e2.dot(qv) / det;
    if (u >= 0 && v >= 0 && u + v <= 1 && t >= t_min && t <= t_max) best = std::min(best, t);
  }
  return best;
}

void expect_on_face(const Mesh& m, const ClosestPoint& cp) {
  ASSERT_GE(cp.face, 0);
  Vec3 a, b, c;
  m.triangle(cp.face, a, b, c);
  const Vec3 q = cp.barycentric[0] * a + cp.barycentric[1] * b + cp.barycentric[2] * c;
  EXPECT_LT((q - cp.point).norm(), 1e-12);
  EXPECT_NEAR(cp.barycentric.sum(), 1.0, 1e-12);
  EXPECT_GE(cp.barycentric.minCoeff(), -1e-12);
}

// Inside the analytic torus: |(rho - R, z)| < r.
bool torus_inside(const Vec3& p, double R, double r) {
  const double rho = std::hypot(p.x(), p.y());
  return std::hypot(rho - R, p.z()) < r;
}

}  // namespace

TEST(BvhTriangle, ClosestPointMatchesIndependentReference) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 a = random_point(rng, Vec3::Constant(-1), Vec3::Constant(1));
    const Vec3 b = random_point(rng, Vec3::Constant(-1), Vec3::Constant(1));
    const Vec3 c = random_point(rng, Vec3::Constant(-1), Vec3::Constant(1));
    const Vec3 p = random_point(rng, Vec3::Constant(-2), Vec3::Constant(2));
    const ClosestPoint cp = closest_point_on_triangle(p, a, b, c);
    EXPECT_NEAR(cp.distance, reference_triangle_distance(p, a, b, c), 1e-12);
    const Vec3 q = cp.barycentric[0] * a + cp.barycentric[1] * b + cp.barycentric[2] * c;
    EXPECT_LT((q - cp.point).norm(), 1e-12);
    EXPECT_GE(cp.barycentric.minCoeff(), -1e-12);
    EXPECT_NEAR((p - cp.point).norm(), cp.distance, 1e-15);
  }
}

TEST(BvhTriangle, RegionsGiveExactWeights) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  ClosestPoint cp = closest_point_on_triangle(Vec3(-1, -1, 0.5), a, b, c);  // corner a
  EXPECT_EQ(cp.barycentric, Vec3(1, 0, 0));
  EXPECT_DOUBLE_EQ(cp.distance, std::sqrt(2.25));
  cp = closest_point_on_triangle(Vec3(2, -0.5, 0), a, b, c);  // corner b
  EXPECT_EQ(cp.barycentric, Vec3(0, 1, 0));
  cp = closest_point_on_triangle(Vec3(0.3, -2, 1), a, b, c);  // edge ab
  EXPECT_EQ(cp.barycentric[2], 0.0);
  EXPECT_NEAR(cp.barycentric[1], 0.3, 1e-15);
  EXPECT_NEAR(cp.distance, std::sqrt(5.0), 1e-15);
  cp = closest_point_on_triangle(Vec3(1, 1, 0), a, b, c);  // edge bc
  EXPECT_EQ(cp.barycentric[0], 0.0);
  EXPECT_NEAR(cp.barycentric[1], 0.5, 1e-15);
  cp = closest_point_on_triangle(Vec3(0.2, 0.3, -0.7), a, b, c);  // interior
  EXPECT_LT((cp.point - Vec3(0.2, 0.3, 0)).norm(), 1e-15);
  EXPECT_NEAR(cp.distance, 0.7, 1e-15);
  EXPECT_NEAR(cp.barycentric[0], 0.5, 1e-15);
}

TEST(BvhTriangle, DegenerateTrianglesAreTheirEdges) {
  std::mt19937 rng(2);
  const Vec3 a(0, 0, 0), b(1, 1, 1), mid(0.25, 0.25, 0.25), far_end(2, 2, 2);
  const Vec3 sliver_c = 0.5 * (a + b) + Vec3(1e-14, -1e-14, 0);
  struct Case {
    Vec3 a, b, c;
  };
  const Case cases[] = {{a, b, mid}, {a, mid, far_end}, {a, a, b}, {b, a, a}, {a, a, a}, {a, b, sliver_c}};
  for (const Case& t : cases)
    for (int trial = 0; trial < 200; ++trial) {
      const Vec3 p = random_point(rng, Vec3::Constant(-1), Vec3::Constant(3));
      const ClosestPoint cp = closest_point_on_triangle(p, t.a, t.b, t.c);
      ASSERT_TRUE(cp.point.allFinite() && cp.barycentric.allFinite());
      const double expected = std::min({segment_distance(p, t.a, t.b), segment_distance(p, t.b, t.c),
                                        segment_distance(p, t.c, t.a)});
      EXPECT_NEAR(cp.distance, expected, 1e-12);
      EXPECT_NEAR(cp.barycentric.sum(), 1.0, 1e-12);
      const Vec3 q = cp.barycentric[0] * t.a + cp.barycentric[1] * t.b + cp.barycentric[2] * t.c;
      EXPECT_LT((q - cp.point).norm(), 1e-12);
    }
}

TEST(Bvh, ClosestPointMatchesBruteForce) {
  const Mesh shapes_to_test[] = {shapes::make_torus(0.1, 0.03, 48, 24),
                                 shapes::make_uv_sphere(Vec3(0.01, -0.02, 0.03), 0.05, 16, 32),
                                 shapes::make_box(Vec3(-0.1, -0.05, 0), Vec3(0.1, 0.05, 0.02))};
  std::mt19937 rng(3);
  for (const Mesh& m : shapes_to_test) {
    const Bvh bvh(m);
    const AABB box = bvh.bounds();
    const Vec3 pad = 0.5 * box.extent();
    for (int i = 0; i < 500; ++i) {
      const Vec3 p = random_point(rng, box.min - pad, box.max + pad);
      const ClosestPoint cp = bvh.closest_point(p);
      EXPECT_NEAR(cp.distance, brute_force_distance(m, p), 1e-12);
      expect_on_face(m, cp);
    }
  }
}

TEST(Bvh, MaxDistanceCullsFartherFaces) {
  const Mesh m = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const Bvh bvh(m);
  const Vec3 p(0.5, 0.5, 3);  // 2 m above the top face
  const ClosestPoint none = bvh.closest_point(p, 1.5);
  EXPECT_EQ(none.face, -1);
  EXPECT_TRUE(std::isinf(none.distance));
  const ClosestPoint found = bvh.closest_point(p, 2.5);
  ASSERT_GE(found.face, 0);
  EXPECT_NEAR(found.distance, 2.0, 1e-15);
  EXPECT_GT(m.V(m.F(found.face, 0), 2), 0.5);  // a triangle of the top face
  EXPECT_EQ(bvh.closest_point(p, 2.0).face, found.face);  // the bound itself is inclusive
}

TEST(Bvh, RayFirstHitMatchesBruteForce) {
  const Mesh m = shapes::make_torus(0.1, 0.03, 40, 20);
  const Bvh bvh(m);
  std::mt19937 rng(4);
  int hits = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 o = random_point(rng, Vec3(-0.2, -0.2, -0.1), Vec3(0.2, 0.2, 0.1));
    const Vec3 d = random_direction(rng) * (0.5 + i % 3);  // non-unit directions too
    const double expected = brute_force_ray(m, o, d, 0, 10);
    const RayHit hit = bvh.intersect(o, d, 0, 10);
    ASSERT_EQ(hit.hit, std::isfinite(expected)) << i;
    if (!hit.hit) continue;
    ++hits;
    EXPECT_NEAR(hit.t, expected, 1e-12);
    Vec3 a, b, c;
    m.triangle(hit.face, a, b, c);
    const Vec3 q = hit.barycentric[0] * a + hit.barycentric[1] * b + hit.barycentric[2] * c;
    EXPECT_LT((q - (o + hit.t * d)).norm(), 1e-12);
  }
  EXPECT_GT(hits, 100);
}

TEST(Bvh, RayRespectsParameterRange) {
  const Mesh m = shapes::make_box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const Bvh bvh(m);
  const Vec3 o(-3, 0.1, 0.2), d(2, 0, 0);  // enters at t = 1, leaves at t = 2
  RayHit hit = bvh.intersect(o, d);
  ASSERT_TRUE(hit.hit);
  EXPECT_DOUBLE_EQ(hit.t, 1.0);
  hit = bvh.intersect(o, d, 1.5);
  ASSERT_TRUE(hit.hit);
  EXPECT_DOUBLE_EQ(hit.t, 2.0);
  EXPECT_FALSE(bvh.intersect(o, d, 0, 0.9).hit);
  EXPECT_FALSE(bvh.intersect(o, d, 2.1).hit);
  EXPECT_TRUE(bvh.intersect(o, d, 1.0, 1.0).hit);  // inclusive ends
  EXPECT_FALSE(bvh.intersect(o, -d).hit);
  EXPECT_EQ(bvh.count_intersections(o, d), 2);
  EXPECT_EQ(bvh.count_intersections(o, -d), 0);
  EXPECT_EQ(bvh.count_intersections(Vec3(0, 0, 0), Vec3(0, 0, 1)), 1);
}

// Rays exactly through shared edges and vertices: each crossing counted once (watertight).
TEST(Bvh, ParityIsExactThroughEdgesAndVertices) {
  const Mesh box = shapes::make_box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const Bvh bvh(box);
  const Vec3 centre = Vec3::Zero();
  for (int v = 0; v < box.num_vertices(); ++v) {  // through each corner
    EXPECT_EQ(bvh.count_intersections(centre, box.vertex(v)), 1) << "corner " << v;
    const RayHit hit = bvh.intersect(centre, box.vertex(v));
    ASSERT_TRUE(hit.hit);
    EXPECT_DOUBLE_EQ(hit.t, 1.0);
  }
  for (int f = 0; f < box.num_faces(); ++f)  // through each edge midpoint (incl. face diagonals)
    for (int k = 0; k < 3; ++k) {
      const Vec3 mid = 0.5 * (box.vertex(box.F(f, k)) + box.vertex(box.F(f, (k + 1) % 3)));
      EXPECT_EQ(bvh.count_intersections(centre, mid), 1) << "face " << f << " edge " << k;
    }
  // From outside through two corners / two edges: enters and leaves.
  EXPECT_EQ(bvh.count_intersections(Vec3(2, 2, 2), Vec3(-1, -1, -1)), 2);
  EXPECT_EQ(bvh.count_intersections(Vec3(2, 2, 0), Vec3(-1, -1, 0)), 2);
  // Grazing a corner from outside: an even count.
  EXPECT_EQ(bvh.count_intersections(Vec3(2, 0, 2), Vec3(-1, 1, -1)) % 2, 0);

  // Sphere and torus: rays from an inside point through every vertex cross an odd number of times.
  const Mesh sphere = shapes::make_uv_sphere(Vec3(0.1, 0.2, 0.3), 0.5, 12, 20);
  const Bvh sbvh(sphere);
  for (int v = 0; v < sphere.num_vertices(); ++v)
    EXPECT_EQ(sbvh.count_intersections(Vec3(0.1, 0.2, 0.3), sphere.vertex(v) - Vec3(0.1, 0.2, 0.3)), 1);
  const Mesh torus = shapes::make_torus(1.0, 0.25, 24, 12);
  const Bvh tbvh(torus);
  const Vec3 in_tube(1, 0, 0);
  for (int v = 0; v < torus.num_vertices(); ++v)
    EXPECT_EQ(tbvh.count_intersections(in_tube, torus.vertex(v) - in_tube) % 2, 1) << "vertex " << v;
}

TEST(Bvh, ParityClassifiesTorusPoints) {
  const double R = 0.1, r = 0.03;
  const Mesh m = shapes::make_torus(R, r, 64, 32);
  const Bvh bvh(m);
  // The tessellation lies within (R + r)(1 - cos(pi / 64)) + r (1 - cos(pi / 32)) ~ 0.3 mm of
  // the torus: points within 1 mm of it are skipped.
  std::mt19937 rng(5);
  int tested = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p = random_point(rng, Vec3(-0.15, -0.15, -0.05), Vec3(0.15, 0.15, 0.05));
    const double rho = std::hypot(p.x(), p.y());
    if (std::abs(std::hypot(rho - R, p.z()) - r) < 1e-3) continue;
    ++tested;
    EXPECT_EQ(bvh.count_intersections(p, random_direction(rng)) % 2 == 1, torus_inside(p, R, r));
  }
  EXPECT_GT(tested, 1500);
}

TEST(Bvh, ConcurrentQueriesMatchSerial) {
  const Mesh m = shapes::make_torus(0.1, 0.03, 48, 24);
  const Bvh bvh(m);
  std::mt19937 rng(6);
  std::vector<Vec3> points(2000), dirs(2000);
  for (int i = 0; i < 2000; ++i) {
    points[i] = random_point(rng, Vec3(-0.2, -0.2, -0.1), Vec3(0.2, 0.2, 0.1));
    dirs[i] = random_direction(rng);
  }
  std::vector<double> serial(2000), parallel(2000);
  std::vector<int> serial_count(2000), parallel_count(2000);
  for (int i = 0; i < 2000; ++i) {
    serial[i] = bvh.closest_point(points[i]).distance;
    serial_count[i] = bvh.count_intersections(points[i], dirs[i]);
  }
  auto work = [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      parallel[i] = bvh.closest_point(points[i]).distance;
      parallel_count[i] = bvh.count_intersections(points[i], dirs[i]);
    }
  };
  std::thread t1(work, 0, 1000), t2(work, 1000, 2000);
  t1.join();
  t2.join();
  EXPECT_EQ(serial, parallel);
  EXPECT_EQ(serial_count, parallel_count);
}

TEST(Bvh, BoundsAndInvalidInput) {
  const Mesh m = shapes::make_box(Vec3(-1, -2, -3), Vec3(4, 5, 6));
  const Bvh bvh(m);
  EXPECT_EQ(bvh.bounds().min, Vec3(-1, -2, -3));
  EXPECT_EQ(bvh.bounds().max, Vec3(4, 5, 6));
  EXPECT_EQ(bvh.faces().rows(), 12);
  // Every face appears in exactly one leaf; leaves hold at most 4 faces.
  std::vector<int> seen(12, 0);
  for (const auto& node : bvh.nodes())
    if (node.count > 0) {
      EXPECT_LE(node.count, 4);
      for (int i = node.first; i < node.first + node.count; ++i) ++seen[bvh.leaf_faces()[i]];
    }
  EXPECT_EQ(seen, std::vector<int>(12, 1));
  Mesh empty;
  empty.V = m.V;
  EXPECT_THROW(Bvh{empty}, oakink::InvalidInputError);
  Mesh bad = m;
  bad.F(3, 1) = 8;
  EXPECT_THROW(Bvh{bad}, oakink::InvalidInputError);
}

TEST(Bvh, YcbScanMatchesBruteForce) {
  OAKINK_REQUIRE_YCB(path, "011_banana.obj");
  const Mesh m = read_mesh(path);
  const Bvh bvh(m);
  const AABB box = bvh.bounds();
  std::mt19937 rng(7);
  for (int i = 0; i < 40; ++i) {
    const Vec3 p = random_point(rng, box.min - 0.2 * box.extent(), box.max + 0.2 * box.extent());
    const ClosestPoint cp = bvh.closest_point(p);
    EXPECT_NEAR(cp.distance, brute_force_distance(m, p), 1e-12);
    expect_on_face(m, cp);
    const Vec3 d = random_direction(rng);
    const double expected = brute_force_ray(m, p, d, 0, 1);
    const RayHit hit = bvh.intersect(p, d, 0, 1);
    ASSERT_EQ(hit.hit, std::isfinite(expected));
    if (hit.hit) {
      EXPECT_NEAR(hit.t, expected, 1e-12);
    }
  }
}
