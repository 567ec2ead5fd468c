// Handover check: the receiving hand must not touch the giving hand.
#include <gtest/gtest.h>

#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/ink/handover.hpp"

using namespace oakink::ink;
using oakink::geom::Mesh;

namespace {

// Axis-aligned closed box [lo, hi], outward faces.
Mesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh m;
  m.V.resize(8, 3);
  for (int k = 0; k < 8; ++k)
    m.V.row(k) << (k & 1 ? hi.x() : lo.x()), (k & 2 ? hi.y() : lo.y()), (k & 4 ? hi.z() : lo.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  return m;
}

const oakink::hand::HandLayer& right_layer() {
  static const oakink::hand::HandLayer layer(oakink::hand::open_hand(Side::Right));
  return layer;
}

}  // namespace

TEST(Handover, BoxesApartTouchingAndInside) {
  const Mesh a = box({0, 0, 0}, {0.02, 0.02, 0.02});
  // 30 mm gap along x: the nearest vertex of one box is 30 mm from the other's face.
  const HandoverCheck apart = check_hands_apart(a, box({0.05, 0, 0}, {0.07, 0.02, 0.02}));
  EXPECT_FALSE(apart.hands_touch);
  EXPECT_FALSE(apart.interpenetrating);
  EXPECT_NEAR(apart.min_distance_m, 0.03, 1e-12);
  EXPECT_NE(apart.summary().find("30.0 mm"), std::string::npos) << apart.summary();
  // 2 mm gap: closer than the 5 mm clearance.
  const HandoverCheck close = check_hands_apart(a, box({0.022, 0, 0}, {0.04, 0.02, 0.02}));
  EXPECT_TRUE(close.hands_touch);
  EXPECT_NEAR(close.min_distance_m, 0.002, 1e-12);
  HandoverCheckOptions loose;
  loose.clearance_m = 0.001;
  EXPECT_FALSE(check_hands_apart(a, box({0.022, 0, 0}, {0.04, 0.02, 0.02}), loose).hands_touch);
  // A small box deep inside a big one: surfaces 40 mm apart, yet inside.
  const HandoverCheck inside = check_hands_apart(box({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}),
                                                 box({-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}));
  EXPECT_TRUE(inside.interpenetrating);
  EXPECT_TRUE(inside.hands_touch);
  EXPECT_NEAR(inside.min_distance_m, 0.04, 1e-12);
  EXPECT_THROW(check_hands_apart(Mesh{}, a), oakink::InvalidInputError);
}

TEST(Handover, OpenHandsOnOneObject) {
  const auto& layer = right_layer();
  HandLayers layers{&layer, nullptr};
  auto grasp = [](const std::string& id, Intent intent) {
    Interaction i;
    i.id = id;
    i.object_id = "A16013";
    i.intent = intent;
    return i;
  };
  const Interaction giver = grasp("giver", Intent::HandOut);
  Interaction receiver = grasp("receiver", Intent::Receive);
  // Same pose: the hands coincide.
  const HandoverCheck same = check_handover(layers, giver, receiver);
  EXPECT_TRUE(same.hands_touch);
  EXPECT_NEAR(same.min_distance_m, 0.0, 1e-12);
  // The receiver 30 cm further along z (the open hand is about 10 cm wide): apart, at least
  // the shift minus the hand's z extent, at most the shift.
  receiver.hand.tsl = Eigen::Vector3d(0, 0, 0.3);
  const Mesh g = hand_mesh(layer, giver.hand);
  const double width = g.V.col(2).maxCoeff() - g.V.col(2).minCoeff();
  ASSERT_LT(width, 0.2);
  const HandoverCheck apart = check_handover(layers, giver, receiver);
  EXPECT_FALSE(apart.hands_touch);
  EXPECT_GE(apart.min_distance_m, 0.3 - width - 1e-9);
  EXPECT_LE(apart.min_distance_m, 0.3 + 1e-9);
  // Preconditions name the problem.
  Interaction hold = receiver;
  hold.intent = Intent::Hold;
  EXPECT_THROW(check_handover(layers, giver, hold), oakink::InvalidInputError);
  Interaction other = receiver;
  other.object_id = "B00001";
  EXPECT_THROW(check_handover(layers, giver, other), oakink::InvalidInputError);
  Interaction left = receiver;
  left.hand.side = Side::Left;
  EXPECT_THROW(check_handover(layers, giver, left), oakink::InvalidInputError);
}
