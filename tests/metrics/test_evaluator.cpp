#include <gtest/gtest.h>

#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "shapes.hpp"

namespace oakink::metrics {
namespace {

using geom::Vec3;

MetricsOptions fast_options() {
  MetricsOptions o;
  o.intersection.resolution = 64;
  o.decomposition.resolution = 32;
  return o;
}

const geom::Mesh kObject = testing::box(Vec3(0, 0, 0), Vec3(0.04, 0.04, 0.04));

TEST(GraspEvaluator, FarHandScoresZeroAndTheObjectFalls) {
  const GraspEvaluator ev(kObject, fast_options());
  EXPECT_TRUE(ev.report().input_watertight);
  const geom::Mesh far = testing::box(Vec3(0.3, 0.3, 0.3), Vec3(0.4, 0.4, 0.4));
  const GraspMetrics g = ev.evaluate(far);
  EXPECT_EQ(g.penetration_depth_cm, 0.0);
  EXPECT_EQ(g.intersection_volume_cm3, 0.0);
  EXPECT_FALSE(g.in_contact);
  EXPECT_NEAR(g.sim_displacement_cm, free_fall_displacement_cm(), 1e-6);
  EXPECT_GT(g.total_ms, 0.0);
}

// Hand box from x = 3 cm to 7 cm, y and z in [1.1, 2.9] cm: its inside corners are 1 cm from
// the +x face (and farther from the others); the overlap is 1 x 1.8 x 1.8 = 3.24 cm^3.
const geom::Mesh kHand = testing::box(Vec3(0.03, 0.011, 0.011), Vec3(0.07, 0.029, 0.029));

TEST(GraspEvaluator, BoxHalfInsideAndOneCentimetreDeep) {
  const geom::Mesh& hand = kHand;
  MetricsOptions o = fast_options();
  o.simulate = false;
  const GraspMetrics g = evaluate_grasp(hand, kObject, o);
  EXPECT_NEAR(g.penetration_depth_cm, 1.0, 1e-9);
  EXPECT_EQ(g.inside_vertices, 4);
  // 64 voxels along 4 cm: each of the overlap's faces can gain or lose a layer of 0.625 mm.
  EXPECT_NEAR(g.intersection_volume_cm3, 3.24, 3.24 * 0.08);
  EXPECT_TRUE(g.in_contact);
  EXPECT_NEAR(g.min_distance_cm, -1.0, 1e-9);
  EXPECT_TRUE(std::isnan(g.sim_displacement_cm));
}

TEST(GraspEvaluator, OpenScanGetsAWatertightCopy) {
  // A "scan": a 2 cm sphere missing one small triangle on its -x side.
  const geom::Mesh closed = testing::sphere(Vec3(0.02, 0.02, 0.02), 0.02, 4);
  Eigen::Index hole = 0;
  geom::MatX3d centres(closed.num_faces(), 3);
  for (int f = 0; f < closed.num_faces(); ++f)
    centres.row(f) = (closed.V.row(closed.F(f, 0)) + closed.V.row(closed.F(f, 1)) + closed.V.row(closed.F(f, 2))) / 3;
  centres.col(0).minCoeff(&hole);
  geom::Mesh scan = closed;
  scan.F.resize(closed.num_faces() - 1, 3);
  for (int f = 0, r = 0; f < closed.num_faces(); ++f)
    if (f != hole) scan.F.row(r++) = closed.F.row(f);
  MetricsOptions o = fast_options();
  o.simulate = false;
  const GraspEvaluator from_scan(scan, o);
  const GraspEvaluator from_closed(closed, o);
  EXPECT_FALSE(from_scan.report().input_watertight);
  EXPECT_TRUE(from_closed.report().input_watertight);
  const geom::Mesh hand = testing::box(Vec3(0.03, 0.012, 0.012), Vec3(0.07, 0.028, 0.028));
  const GraspMetrics a = from_scan.evaluate(hand), b = from_closed.evaluate(hand);
  // Penetration is measured on the scan itself (winding number), far from the hole.
  EXPECT_GT(b.penetration_depth_cm, 0.4);
  EXPECT_NEAR(a.penetration_depth_cm, b.penetration_depth_cm, 1e-9);
  // The volume uses the watertight copy.
  EXPECT_GT(b.intersection_volume_cm3, 0.3);
  EXPECT_NEAR(a.intersection_volume_cm3, b.intersection_volume_cm3, 0.15 * b.intersection_volume_cm3);
}

TEST(GraspEvaluator, BatchEqualsOneByOneAndSummaryAggregates) {
  const GraspEvaluator ev(kObject, fast_options());
  std::vector<geom::Mesh> hands;
  for (int i = 0; i < 4; ++i)
    hands.push_back(testing::box(Vec3(0.035 + 0.005 * i, 0.011, 0.011), Vec3(0.07, 0.029, 0.029)));
  const auto batch = ev.evaluate(hands, 2);
  ASSERT_EQ(batch.size(), hands.size());
  for (std::size_t i = 0; i < hands.size(); ++i) {
    const auto one = ev.evaluate(hands[i]);
    EXPECT_EQ(batch[i].penetration_depth_cm, one.penetration_depth_cm);
    EXPECT_EQ(batch[i].intersection_volume_cm3, one.intersection_volume_cm3);
    EXPECT_EQ(batch[i].sim_displacement_cm, one.sim_displacement_cm);
    EXPECT_EQ(batch[i].in_contact, one.in_contact);
  }
  // Hands 0 (5 mm in) and 1 (touching) are in contact; 2 (5 mm away) is at the threshold,
  // 3 (10 mm away) is not.
  EXPECT_TRUE(batch[0].in_contact);
  EXPECT_TRUE(batch[1].in_contact);
  EXPECT_FALSE(batch[3].in_contact);
  const auto s = summarize(batch);
  EXPECT_EQ(s.grasps, 4);
  double pen = 0;
  for (const auto& g : batch) pen += g.penetration_depth_cm;
  EXPECT_NEAR(s.penetration_depth_cm_mean, pen / 4, 1e-12);
  EXPECT_NEAR(s.penetration_depth_cm_mean, 0.5 / 4, 1e-9);
  EXPECT_GE(s.sim_displacement_cm_std, 0.0);
  EXPECT_FALSE(s.summary().empty());
}

TEST(GraspEvaluator, RejectsBadInput) {
  EXPECT_THROW(GraspEvaluator(geom::Mesh{}), InvalidInputError);
  const GraspEvaluator ev(kObject, fast_options());
  geom::Mesh bad = kObject;
  bad.F(0, 0) = 99;
  EXPECT_THROW(ev.evaluate(bad), InvalidInputError);
}

}  // namespace
}  // namespace oakink::metrics
