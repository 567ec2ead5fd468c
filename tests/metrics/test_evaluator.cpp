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

TEST(GraspEvaluator, BoxHalfInsideAndOneCentimetreDeep) {
  // Hand box from x = 3 cm to 7 cm: its inside corners are 1 cm from the +x face, and the
  // overlap is 1 x 3 x 3 = 9 cm^3.
  const geom::Mesh hand = testing::box(Vec3(0.03, 0.005, 0.005), Vec3(0.07, 0.035, 0.035));
  MetricsOptions o = fast_options();
  o.simulate = false;
  const GraspMetrics g = evaluate_grasp(hand, kObject, o);
  EXPECT_NEAR(g.penetration_depth_cm, 1.0, 1e-9);
  EXPECT_EQ(g.inside_vertices, 4);
  EXPECT_NEAR(g.intersection_volume_cm3, 9.0, 9.0 * 0.04);
  EXPECT_TRUE(g.in_contact);
  EXPECT_NEAR(g.min_distance_cm, -1.0, 1e-9);
  EXPECT_TRUE(std::isnan(g.sim_displacement_cm));
}

TEST(GraspEvaluator, OpenScanGetsAWatertightCopy) {
  geom::Mesh open = kObject;
  open.F.resize(10, 3);
  int r = 0;
  for (int f = 0; f < 12; ++f)
    if (f != 2 && f != 3) open.F.row(r++) = kObject.F.row(f);
  MetricsOptions o = fast_options();
  o.simulate = false;
  o.watertight.pitch_m = 0.001;
  const GraspEvaluator ev(open, o);
  EXPECT_FALSE(ev.report().input_watertight);
  const geom::Mesh hand = testing::box(Vec3(0.03, 0.005, 0.005), Vec3(0.07, 0.035, 0.035));
  const GraspMetrics g = ev.evaluate(hand);
  EXPECT_NEAR(g.penetration_depth_cm, 1.0, 1e-9);  // measured on the scan itself
  EXPECT_NEAR(g.intersection_volume_cm3, 9.0, 9.0 * 0.1);
}

TEST(GraspEvaluator, BatchEqualsOneByOneAndSummaryAggregates) {
  const GraspEvaluator ev(kObject, fast_options());
  std::vector<geom::Mesh> hands;
  for (int i = 0; i < 4; ++i)
    hands.push_back(testing::box(Vec3(0.035 + 0.005 * i, 0.005, 0.005), Vec3(0.07, 0.035, 0.035)));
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
