// Anatomical angles, limits, cost gradient and violation reports.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "testing/jacobian_check.hpp"

using namespace oakink::hand;
using oakink::testing::check_jacobian;

namespace {
constexpr double kDeg = M_PI / 180.0;

const HandModel& right_hand() {
  static const HandModel m = open_hand(Side::Right);
  return m;
}
const HandModel& left_hand() {
  static const HandModel m = open_hand(Side::Left);
  return m;
}

Pose48 pose_with(const Anatomy& a, int joint, double twist_deg, double spread_deg, double bend_deg) {
  Pose48 p = Pose48::Zero();
  p.segment<3>(3 * joint) = a.rotation(joint, twist_deg * kDeg, spread_deg * kDeg, bend_deg * kDeg);
  return p;
}
}  // namespace

TEST(Anatomy, LimitsAreManotorchs) {
  const auto L = default_joint_limits();
  EXPECT_EQ(L[13].twist_lo, -45);
  EXPECT_EQ(L[13].twist_hi, 45);
  EXPECT_EQ(L[13].spread_lo, -15);
  EXPECT_EQ(L[13].spread_hi, 45);
  EXPECT_EQ(L[13].bend_lo, 0);
  EXPECT_EQ(L[13].bend_hi, 45);
  EXPECT_EQ(L[14].spread_lo, -10);
  EXPECT_EQ(L[14].bend_hi, 90);
  EXPECT_EQ(L[15].spread_hi, 0);
  for (int f : {1, 4, 7, 10}) {
    EXPECT_EQ(L[f].spread_lo, -5);
    EXPECT_EQ(L[f].spread_hi, 5);
    EXPECT_EQ(L[f].twist_hi, 0);
    EXPECT_EQ(L[f].bend_hi, 90);
    EXPECT_EQ(L[f + 1].spread_hi, 0);
    EXPECT_EQ(L[f + 2].bend_hi, 90);
    EXPECT_EQ(L[f + 2].bend_lo, 0);
  }
  EXPECT_EQ(joint_name(13), "thumb CMC");
  EXPECT_EQ(joint_name(7), "little MCP");
}

TEST(Anatomy, FramesAreRotationsWithTheBoneAsTwistAxis) {
  const HandModel& m = right_hand();
  const Anatomy a(m);
  const Mat16x3 J = m.J_regressor * m.v_template;
  for (int j = 1; j < 16; ++j) {
    const Eigen::Matrix3d& A = a.frame(j);
    EXPECT_LT((A.transpose() * A - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(A.determinant(), 1.0, 1e-12);
  }
  // Index MCP twist axis points from the MCP to the PIP.
  const Eigen::Vector3d bone = (J.row(2) - J.row(1)).transpose().normalized();
  EXPECT_GT(a.frame(1).col(0).dot(bone), 0.999999);
  // Fingers: up = back of the hand (+y in MANO's right-hand frame).
  EXPECT_GT(a.frame(5).col(1).y(), 0.99);
}

TEST(Anatomy, PositiveBendCurlsTowardsThePalm) {
  for (Side side : {Side::Right, Side::Left}) {
    const HandModel& m = side == Side::Right ? right_hand() : left_hand();
    const Anatomy a(m);
    const HandLayer layer(m);
    HandOutput rest = layer.make_output(), bent = layer.make_output();
    layer.forward(Pose48::Zero().eval().data(), nullptr, nullptr, rest);
    // Palm normal of MANO-frame hands: -y for both sides (mirroring x keeps y).
    for (int j : {1, 2, 4, 7, 10, 14, 15}) {
      const Pose48 p = pose_with(a, j, 0, 0, 40);
      layer.forward(p.data(), nullptr, nullptr, bent);
      const int tip = j >= 13 ? 4 : j <= 3 ? 8 : j <= 6 ? 12 : j <= 9 ? 20 : 16;
      const double dy = bent.keypoints(tip, 1) - rest.keypoints(tip, 1);
      EXPECT_LT(dy, -0.005) << joint_name(j) << (side == Side::Right ? " right" : " left");
    }
  }
}

TEST(Anatomy, SingleAxisRotationsAndRoundTrip) {
  const Anatomy a(right_hand());
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int j = 1; j < 16; ++j) {
    // A rotation about the bend axis u x t is a pure bend.
    const Eigen::Vector3d b = a.frame(j).col(1).cross(a.frame(j).col(0));
    const Eigen::Vector3d ang = a.angles(j, 0.7 * b);
    EXPECT_NEAR(ang[2], 0.7, 1e-12);
    EXPECT_NEAR(ang[0], 0.0, 1e-12);
    EXPECT_NEAR(ang[1], 0.0, 1e-12);
    EXPECT_NEAR(a.angles(j, 0.3 * a.frame(j).col(0))[0], 0.3, 1e-12);  // twist
    EXPECT_NEAR(a.angles(j, 0.2 * a.frame(j).col(1))[1], 0.2, 1e-12);  // spread
    for (int t = 0; t < 10; ++t) {
      const double tw = 1.0 * U(rng), sp = 1.2 * U(rng), be = 2.5 * U(rng);
      const Eigen::Vector3d r = a.rotation(j, tw, sp, be);
      const Eigen::Vector3d back = a.angles(j, r);
      EXPECT_LT((back - Eigen::Vector3d(tw, sp, be)).norm(), 1e-10);
    }
  }
  EXPECT_THROW(a.angles(0, Eigen::Vector3d::Zero()), oakink::InvalidInputError);
}

TEST(Anatomy, LeftHandAnglesMirrorTheRightHand) {
  const Anatomy ar(right_hand()), al(left_hand());
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> U(-1, 1);
  Pose48 p;
  for (int i = 0; i < 48; ++i) p[i] = 0.8 * U(rng);
  const auto a_r = ar.pose_angles(p), a_l = al.pose_angles(mirror_pose(p));
  EXPECT_LT((a_r - a_l).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Anatomy, AngleJacobianMatchesFiniteDifferences) {
  const Anatomy a(right_hand());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int j = 1; j < 16; ++j)
    for (double scale : {0.0, 0.3, 1.5}) {
      const Eigen::Vector3d r(scale * U(rng), scale * U(rng), scale * U(rng));
      Eigen::Matrix3d Jac;
      a.angles(j, r, &Jac);
      auto f = [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(a.angles(j, Eigen::Vector3d(x))); };
      const auto res = check_jacobian(f, Eigen::VectorXd(r), Jac);
      EXPECT_LT(res.max_abs_error, 1e-8) << joint_name(j) << ": " << res.summary();
    }
}

TEST(Anatomy, CostGradientMatchesFiniteDifferences) {
  for (Side side : {Side::Right, Side::Left}) {
    const Anatomy a(side == Side::Right ? right_hand() : left_hand());
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> U(-1, 1);
    for (int t = 0; t < 4; ++t) {
      Pose48 p;
      for (int i = 0; i < 48; ++i) p[i] = 0.9 * U(rng);
      Pose48 g;
      const double c = a.cost(p, &g);
      EXPECT_GT(c, 0.0);  // random poses violate some limit
      auto f = [&](const Eigen::VectorXd& x) {
        Eigen::VectorXd out(1);
        out[0] = a.cost(Pose48(x));
        return out;
      };
      const auto res = check_jacobian(f, Eigen::VectorXd(p), Eigen::MatrixXd(g.transpose()));
      EXPECT_LT(res.max_abs_error, 1e-7) << res.summary();
      EXPECT_EQ(g.head<3>().norm(), 0.0);  // the wrist is unlimited
    }
  }
}

TEST(Anatomy, FistPassesAndBadFingersAreReported) {
  for (Side side : {Side::Right, Side::Left}) {
    const Anatomy a(side == Side::Right ? right_hand() : left_hand());
    const Pose48 fist = a.fist_pose();
    const AnatomyReport ok = a.check(fist);
    EXPECT_TRUE(ok.ok()) << ok.summary();
    EXPECT_EQ(ok.summary(), "within limits");
    EXPECT_NEAR(a.cost(fist), 0.0, 1e-20);
    EXPECT_GT(fist.tail<45>().norm(), 3.0);  // really closed

    // Hyper-extended index PIP (bent backwards 20 degrees).
    Pose48 p = fist;
    p.segment<3>(3 * 2) = a.rotation(2, 0, 0, -20 * kDeg);
    AnatomyReport r = a.check(p);
    ASSERT_EQ(r.violations.size(), 1u) << r.summary();
    EXPECT_EQ(r.violations[0].joint, 2);
    EXPECT_EQ(r.violations[0].angle, "bend");
    EXPECT_NEAR(r.violations[0].excess_deg, 20.0, 1e-6);
    EXPECT_NE(r.summary().find("index PIP bend -20.0 deg < 0.0 (by 20.0)"), std::string::npos) << r.summary();
    EXPECT_NEAR(a.cost(p), std::pow(20 * kDeg, 2), 1e-12);

    // Sideways-twisted middle finger: 15 degrees of twist and 12 of spread at the MCP.
    p = fist;
    p.segment<3>(3 * 4) = a.rotation(4, 15 * kDeg, 12 * kDeg, 30 * kDeg);
    r = a.check(p);
    ASSERT_EQ(r.violations.size(), 2u) << r.summary();
    EXPECT_EQ(r.violations[0].angle, "twist");
    EXPECT_NEAR(r.violations[0].excess_deg, 15.0, 1e-6);
    EXPECT_EQ(r.violations[1].angle, "spread");
    EXPECT_NEAR(r.violations[1].excess_deg, 7.0, 1e-6);
    EXPECT_NEAR(r.max_excess_deg, 15.0, 1e-6);
    EXPECT_NE(r.summary().find("middle MCP twist"), std::string::npos);

    // Thumb CMC limits are asymmetric in spread (+45 / -15).
    p = Pose48::Zero();
    p.segment<3>(3 * 13) = a.rotation(13, 0, 40 * kDeg, 10 * kDeg);
    EXPECT_TRUE(a.check(p).ok()) << a.check(p).summary();
    p.segment<3>(3 * 13) = a.rotation(13, 0, -25 * kDeg, 10 * kDeg);
    r = a.check(p);
    ASSERT_EQ(r.violations.size(), 1u);
    EXPECT_NEAR(r.violations[0].excess_deg, 10.0, 1e-6);
  }
}
