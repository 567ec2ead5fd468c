#include "oakink/gen/rotation6d.hpp"

namespace oakink::gen {
namespace {

// torch.nn.functional.normalize: v / max(|v|, eps).
Eigen::Vector3d normalize(const Eigen::Vector3d& v) { return v / std::max(v.norm(), 1e-12); }

}  // namespace

Eigen::Matrix3d rotation_from_6d(const double* a) {
  const Eigen::Vector3d c0(a[0], a[2], a[4]), c1(a[1], a[3], a[5]);
  const Eigen::Vector3d b1 = normalize(c0);
  const Eigen::Vector3d b2 = normalize(c1 - b1.dot(c1) * b1);
  Eigen::Matrix3d R;
  R << b1, b2, b1.cross(b2);
  return R;
}

void rotation_to_6d(const Eigen::Matrix3d& R, double* a) {
  for (int r = 0; r < 3; ++r) {
    a[2 * r] = R(r, 0);
    a[2 * r + 1] = R(r, 1);
  }
}

HandParams decode_pose(const Pose6d& pose6d, const Eigen::Vector3d& transl) {
  HandParams h;
  h.transl = transl;
  for (int j = 0; j < 16; ++j) {
    h.rotations[std::size_t(j)] = rotation_from_6d(pose6d.data() + 6 * j);
    h.pose.segment<3>(3 * j) = hand::axis_angle(h.rotations[std::size_t(j)]);
  }
  return h;
}

Pose6d encode_pose(const hand::Pose48& pose) {
  Pose6d out;
  for (int j = 0; j < 16; ++j) rotation_to_6d(hand::rodrigues(pose.segment<3>(3 * j)), out.data() + 6 * j);
  return out;
}

}  // namespace oakink::gen
