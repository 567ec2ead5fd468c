#pragma once
// The continuous 6D rotation representation (Zhou et al., CVPR 2019) as GrabNet's networks
// output it, and the decode of a 96-value network pose into MANO axis-angle
// (GENERATION.md section 1 "Output layout"; GN:grabnet/models/models.py#L204-218 parms_decode,
// GN:grabnet/tools/utils.py#L80-90 CRot2rotmat).
//
// One joint's 6 values are R[:, :2] row-major: (R00, R01, R10, R11, R20, R21). Decoding is
// Gram-Schmidt on the columns (a0, a2, a4) and (a1, a3, a5): b1 = col0 / |col0|,
// b2 = normalise(col1 - (b1 . col1) b1), b3 = b1 x b2, R = [b1 b2 b3]; a norm is clamped at
// 1e-12 like torch.nn.functional.normalize. 96 values = 16 joints in MANO full-pose order:
// the global orientation, then the 15 finger joints.
#include <array>

#include <Eigen/Dense>

#include "oakink/hand/layer.hpp"

namespace oakink::gen {

constexpr int kPose6dSize = 96;
using Pose6d = Eigen::Matrix<double, kPose6dSize, 1>;

// The rotation of one joint's 6 values (a0..a5).
Eigen::Matrix3d rotation_from_6d(const double* a);
// R[:, :2] row-major into a[0..5].
void rotation_to_6d(const Eigen::Matrix3d& R, double* a);

// One hand as the networks' decode gives it (parms_decode): MANO parameters in the object
// frame, right hand, flat hand mean, no PCA, zero shape.
struct HandParams {
  hand::Pose48 pose = hand::Pose48::Zero();           // 16 x 3 axis-angle (rad), global first
  Eigen::Vector3d transl = Eigen::Vector3d::Zero();   // m; its meaning depends on the checkpoint family (distances.hpp)
  std::array<Eigen::Matrix3d, 16> rotations;          // the 16 rotation matrices (fullpose)
};

// 96 network values + translation -> MANO parameters (6D -> rotation matrix -> axis-angle;
// angles in [0, pi], hand::axis_angle).
HandParams decode_pose(const Pose6d& pose6d, const Eigen::Vector3d& transl);
// MANO axis-angle -> the 96 values RefineNet starts from (aa -> rotation matrix -> R[:, :2]),
// as GN's inference rebuilds them from CoarseNet's output (grab_new_objects.py#L47-58).
Pose6d encode_pose(const hand::Pose48& pose);

}  // namespace oakink::gen
