// Points under the posed hand's skin (hand/interior.hpp): found inside, not outside, and the
// depth's derivative with respect to the hand's vertices.
#include <gtest/gtest.h>

#include "oakink/core/errors.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/hand/interior.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"

using namespace oakink;
using namespace oakink::hand;

namespace {

geom::Mesh flat_hand() {
  const HandLayer layer(open_hand(Side::Right));
  HandOutput out = layer.make_output(false);
  const Pose48 pose = Pose48::Zero();
  const Eigen::VectorXd shape = Eigen::VectorXd::Zero(layer.num_shape());
  const Eigen::Vector3d tsl = Eigen::Vector3d::Zero();
  layer.forward(pose.data(), shape.data(), tsl.data(), out);
  geom::Mesh m;
  m.V = out.verts;
  m.F = layer.model().faces;
  return m;
}

}  // namespace

TEST(HandInterior, PointsInsideAreFoundWithTheirDepthAndOutsideOnesAreNot) {
  const geom::Mesh hand = flat_hand();
  // The mean vertex lies in the palm's flesh; a point 3 cm off the back of the hand does not.
  geom::MatX3d points(3, 3);
  points.row(0) = hand.V.colwise().mean();
  const Eigen::Vector3d lo = hand.V.colwise().minCoeff().transpose(), hi = hand.V.colwise().maxCoeff().transpose();
  points.row(1) = (0.5 * (lo + hi) + Eigen::Vector3d(0, 0, hi.z() - lo.z() + 0.03)).transpose();
  points.row(2) = (hi + Eigen::Vector3d::Constant(0.05)).transpose();  // outside the box
  const double exact = geom::signed_distance(hand, points.topRows(1))[0];
  ASSERT_LT(exact, -0.003) << "the test needs the mean vertex a few mm inside the hand";
  const auto inside = points_inside_hand(hand, points);
  ASSERT_EQ(inside.size(), 1u);
  EXPECT_EQ(inside[0].index, 0);
  EXPECT_LT(inside[0].depth, 0.0);
  EXPECT_NEAR(inside[0].depth, exact, 0.004) << "the depth under the skin, from the nearby vertices' planes";
  EXPECT_TRUE(inside[0].d_vertex.empty()) << "derivatives only when asked for";
  EXPECT_THROW(points_inside_hand(geom::Mesh{}, points), InvalidInputError);
}

TEST(HandInterior, TheDepthsDerivativeMatchesAMovedHand) {
  // Moving every vertex by t leaves the normals as they are, so the change of the depth is
  // sum_k d depth / d v_k . t to first order (the derivative holds the normals fixed).
  geom::Mesh hand = flat_hand();
  geom::MatX3d points(1, 3);
  points.row(0) = hand.V.colwise().mean();
  const auto at = points_inside_hand(hand, points, true);
  ASSERT_EQ(at.size(), 1u);
  ASSERT_FALSE(at[0].d_vertex.empty());
  for (const Eigen::Vector3d t : {Eigen::Vector3d(1e-6, 0, 0), Eigen::Vector3d(0, 1e-6, 0), Eigen::Vector3d(0, 0, 1e-6)}) {
    geom::Mesh moved = hand;
    moved.V.rowwise() += t.transpose();
    const auto after = points_inside_hand(moved, points);
    ASSERT_EQ(after.size(), 1u);
    double predicted = 0;
    for (const auto& [v, d] : at[0].d_vertex) predicted += d.dot(t);
    EXPECT_NEAR(after[0].depth - at[0].depth, predicted, 1e-9);
    EXPECT_TRUE(std::isfinite(predicted));
  }
}
