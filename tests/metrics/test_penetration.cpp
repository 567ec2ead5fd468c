#include <gtest/gtest.h>

#include <random>

#include "oakink/geom/bvh.hpp"
#include "oakink/geom/winding.hpp"
#include "oakink/metrics/contact.hpp"
#include "oakink/metrics/penetration.hpp"
#include "shapes.hpp"

namespace oakink::metrics {
namespace {

using geom::Vec3;

// Object: a 10 cm box. Hand: a box pushed 1 cm into its +x face, away from the other faces.
const geom::Mesh kObject = testing::box(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.1));
const geom::Mesh kPushedIn = testing::box(Vec3(0.09, 0.03, 0.03), Vec3(0.12, 0.07, 0.07));

TEST(Penetration, BoxPushedOneCentimetreIn) {
  const auto r = ObjectProximity(kObject).penetration(kPushedIn.V);
  EXPECT_NEAR(r.depth_cm, 1.0, 1e-9);
  EXPECT_EQ(r.inside_vertices, 4);  // the four corners at x = 9 cm
  ASSERT_GE(r.deepest_vertex, 0);
  EXPECT_NEAR(kPushedIn.V(r.deepest_vertex, 0), 0.09, 1e-12);
  EXPECT_NEAR(penetration_depth_cm(kPushedIn, kObject), 1.0, 1e-9);
}

TEST(Penetration, OakInkVariantMeasuresToTheNearestObjectVertex) {
  // The inside corners (9, 3|7, 3|7) cm: the nearest object vertex is a corner of the +x face,
  // sqrt(1 + 9 + 9) cm away.
  const double d = penetration_depth_cm(kPushedIn, kObject, PenetrationMethod::NearestObjectVertex);
  EXPECT_NEAR(d, std::sqrt(19.0), 1e-9);
}

TEST(Penetration, FarHandHasNone) {
  const geom::Mesh far = testing::box(Vec3(0.3, 0.3, 0.3), Vec3(0.4, 0.4, 0.4));
  const auto r = ObjectProximity(kObject).penetration(far.V);
  EXPECT_EQ(r.depth_cm, 0.0);
  EXPECT_EQ(r.inside_vertices, 0);
  EXPECT_EQ(r.deepest_vertex, -1);
  EXPECT_FALSE(hand_in_contact(far, kObject));
}

TEST(Penetration, WorksOnOpenScans) {
  // The box without its top face: the winding number at an inside point is still ~5/6.
  geom::Mesh open = kObject;
  open.F.resize(10, 3);
  int r = 0;
  for (int f = 0; f < 12; ++f)
    if (f != 2 && f != 3) open.F.row(r++) = kObject.F.row(f);
  EXPECT_NEAR(penetration_depth_cm(kPushedIn, open), 1.0, 1e-9);
}

TEST(Penetration, SignedDistancesMatchBruteForce) {
  const geom::Mesh object = testing::sphere(Vec3(0.01, -0.02, 0.03), 0.05, 2);
  const ObjectProximity prox(object);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.08, 0.1);
  geom::MatX3d P(300, 3);
  for (int i = 0; i < P.rows(); ++i) P.row(i) << u(rng), u(rng), u(rng);
  const Eigen::VectorXd sd = prox.signed_distances(P);
  const Eigen::VectorXd cut = prox.signed_distances(P, 0.005);
  for (int i = 0; i < P.rows(); ++i) {
    const Vec3 p = P.row(i).transpose();
    double best = std::numeric_limits<double>::infinity();
    for (int f = 0; f < object.num_faces(); ++f) {
      Vec3 a, b, c;
      object.triangle(f, a, b, c);
      best = std::min(best, geom::closest_point_on_triangle(p, a, b, c).distance);
    }
    const bool inside = geom::winding_number_exact(object, p) > 0.5;
    EXPECT_NEAR(sd[i], inside ? -best : best, 1e-9) << "point " << i;
    // Beyond the cutoff the value is a lower bound that stays beyond the cutoff.
    if (cut[i] != sd[i]) {
      EXPECT_GT(cut[i], 0.005);
      EXPECT_LE(cut[i], sd[i] + 1e-12);
    }
  }
}

TEST(Contact, ThresholdIsInclusiveOfInsideAndNearVertices) {
  const geom::Mesh near = testing::box(Vec3(0.104, 0.03, 0.03), Vec3(0.12, 0.07, 0.07));   // 4 mm gap
  const geom::Mesh apart = testing::box(Vec3(0.106, 0.03, 0.03), Vec3(0.12, 0.07, 0.07));  // 6 mm gap
  EXPECT_TRUE(hand_in_contact(near, kObject));
  EXPECT_FALSE(hand_in_contact(apart, kObject));
  EXPECT_TRUE(hand_in_contact(apart, kObject, 0.007));
  EXPECT_TRUE(hand_in_contact(kPushedIn, kObject));
  EXPECT_DOUBLE_EQ(contact_ratio({true, false, true, true}), 0.75);
  EXPECT_EQ(contact_ratio({}), 0.0);
}

}  // namespace
}  // namespace oakink::metrics
