// The 6D layout and Gram-Schmidt of GrabNet's decode (CRot2rotmat), and the axis-angle round
// trip RefineNet's start state goes through.
#include <gtest/gtest.h>

#include <random>

#include "oakink/gen/rotation6d.hpp"

namespace oakink::gen {
namespace {

TEST(Rotation6d, LayoutIsTheFirstTwoColumnsRowMajor) {
  const Eigen::Matrix3d R = hand::rodrigues(Eigen::Vector3d(0.3, -1.1, 0.7));
  double a[6];
  rotation_to_6d(R, a);
  // view(3, 2) of R[:, :2]: (R00, R01, R10, R11, R20, R21)
  EXPECT_EQ(a[0], R(0, 0));
  EXPECT_EQ(a[1], R(0, 1));
  EXPECT_EQ(a[2], R(1, 0));
  EXPECT_EQ(a[3], R(1, 1));
  EXPECT_EQ(a[4], R(2, 0));
  EXPECT_EQ(a[5], R(2, 1));
  EXPECT_TRUE(rotation_from_6d(a).isApprox(R, 1e-14));
}

TEST(Rotation6d, GramSchmidtOfArbitraryValues) {
  // col0 = (2, 0, 0) -> b1 = x; col1 = (1, 3, 0) -> b2 = y; b3 = z.
  const double a[6] = {2, 1, 0, 3, 0, 0};
  EXPECT_TRUE(rotation_from_6d(a).isApprox(Eigen::Matrix3d::Identity(), 1e-15));
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int t = 0; t < 100; ++t) {
    double v[6];
    for (double& x : v) x = n(rng);
    const Eigen::Matrix3d R = rotation_from_6d(v);
    EXPECT_TRUE((R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    EXPECT_NEAR(R.determinant(), 1, 1e-12);
    // b1 is col0 normalised; b2 lies in the plane of col0 and col1.
    const Eigen::Vector3d c0(v[0], v[2], v[4]), c1(v[1], v[3], v[5]);
    EXPECT_TRUE(R.col(0).isApprox(c0.normalized(), 1e-12));
    EXPECT_NEAR(R.col(2).dot(c1), 0, 1e-12);
    EXPECT_GT(R.col(1).dot(c1), 0);
  }
}

TEST(Rotation6d, DecodeAndEncodeRoundTrip) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> n(0, 0.8);
  hand::Pose48 pose;
  for (int i = 0; i < 48; ++i) pose[i] = n(rng);
  const Pose6d six = encode_pose(pose);
  const HandParams h = decode_pose(six, Eigen::Vector3d(0.01, -0.02, 0.3));
  EXPECT_EQ(h.transl, Eigen::Vector3d(0.01, -0.02, 0.3));
  for (int j = 0; j < 16; ++j) {
    EXPECT_TRUE(h.rotations[std::size_t(j)].isApprox(hand::rodrigues(pose.segment<3>(3 * j)), 1e-12)) << j;
    // the same rotation, angle in [0, pi]
    EXPECT_TRUE(hand::rodrigues(h.pose.segment<3>(3 * j)).isApprox(h.rotations[std::size_t(j)], 1e-12)) << j;
    EXPECT_LE(h.pose.segment<3>(3 * j).norm(), M_PI + 1e-12);
  }
  EXPECT_TRUE(encode_pose(h.pose).isApprox(six, 1e-12));
}

}  // namespace
}  // namespace oakink::gen
