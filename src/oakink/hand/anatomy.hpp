#pragma once
// Anatomical joint angles and limits (manotorch's axis layer and anatomy loss, FACTS.md 4).
//
// Each non-root joint j gets an orthonormal frame from the model's rest pose (zero pose,
// zero shape):
//   twist axis t = unit(child - J_j), along the bone it moves (child = next joint, or the
//                  fingertip vertex for the last joint of a finger);
//   up u        = the "up" direction orthogonalised against t: the back of the hand
//                  (dorsal palm normal) for the fingers; for the thumb, halfway between the
//                  dorsal normal and the radial direction (index side), like a thumb nail;
//   bend axis b = u x t, so a positive bend turns the bone towards -u: towards the palm.
// The local rotation R_j (axis-angle pose[3j:3j+3], in the rest frame, as in the layer) is
// decomposed in the frame A = [t, u, t x u] as A^T R_j A = Rz(-bend) Ry(spread) Rx(twist)
// (bend about the fixed bend axis first, then spread, then twist about the bone); spread is
// the middle angle because it is the small one (the decomposition degenerates only at
// |spread| = 90 degrees). Sign conventions (degrees, both hands alike: the left hand is
// the mirror image):
//   bend   > 0: curling towards the palm (flexion); < 0: hyper-extension;
//   spread > 0: towards the radial (thumb) side; for the thumb, abduction away from the index;
//   twist  > 0: right-handed about the bone direction for the right hand (mirrored for the left).
// Twist and spread flip sign between mirrored hands when computed from the raw frames; the
// left hand negates them so that the same anatomical motion gives the same angles.
#include <array>
#include <string>
#include <vector>

#include "oakink/hand/layer.hpp"
#include "oakink/hand/model.hpp"

namespace oakink::hand {

// Lower and upper limits (degrees) of one joint's twist, spread and bend.
struct JointLimits {
  double twist_lo = 0, twist_hi = 0;
  double spread_lo = 0, spread_hi = 0;
  double bend_lo = 0, bend_hi = 0;
};

// manotorch's limits for joints 1..15 (joint 0, the wrist, is unlimited):
// thumb CMC +-45 / +45 -15 / +45 -0; thumb MCP 0 / +-10 / +90 -0; thumb IP 0 / 0 / +90 -0;
// finger MCP 0 / +-5 / +90 -0; finger PIP, DIP 0 / 0 / +90 -0 (twist / spread / bend).
std::array<JointLimits, 16> default_joint_limits();

// MANO joint names: "wrist", "index MCP", ..., "thumb IP".
const std::string& joint_name(int joint);

struct AngleViolation {
  int joint = 0;
  std::string angle;      // "twist", "spread" or "bend"
  double value_deg = 0;   // the decomposed angle
  double limit_deg = 0;   // the limit it passes
  double excess_deg = 0;  // by how much (> 0)
};

// Which joints violate which limit by how much.
struct AnatomyReport {
  std::vector<AngleViolation> violations;  // sorted by joint, then twist / spread / bend
  double max_excess_deg = 0;
  bool ok() const { return violations.empty(); }
  // e.g. "2 limit violations: index PIP bend -20.0 deg < -0 (by 20.0); ..." or "within limits".
  std::string summary() const;
};

class Anatomy {
 public:
  // Frames from the model's rest pose; limits default_joint_limits().
  explicit Anatomy(const HandModel& model);
  Anatomy(const HandModel& model, const std::array<JointLimits, 16>& limits);

  // Frame of joint j (1..15): columns t, u, t x u (rest-pose world axes).
  const Eigen::Matrix3d& frame(int joint) const { return frames_[joint]; }
  const std::array<JointLimits, 16>& limits() const { return limits_; }

  // (twist, spread, bend) in radians of the local axis-angle r of joint j (1..15).
  Eigen::Vector3d angles(int joint, const Eigen::Vector3d& r) const;
  // Same, with the 3 x 3 Jacobian d(twist, spread, bend)/dr when J is not null.
  Eigen::Vector3d angles(int joint, const Eigen::Vector3d& r, Eigen::Matrix3d* J) const;
  // Inverse: the axis-angle of joint j that has these angles (radians).
  Eigen::Vector3d rotation(int joint, double twist, double spread, double bend) const;
  // All 45 angles (15 joints x (twist, spread, bend), radians) of a pose.
  Eigen::Matrix<double, 45, 1> pose_angles(const Pose48& pose) const;
  // The pose whose joints 1..15 have these angles (radians); root from `root`.
  Pose48 pose_from_angles(const Eigen::Matrix<double, 45, 1>& angles, const Eigen::Vector3d& root = Eigen::Vector3d::Zero()) const;

  // One active limit hinge: angle `angle` (0 twist, 1 spread, 2 bend) of joint `joint` beyond
  // its limit by `excess` (radians; positive above the upper limit, negative below the lower),
  // and d excess / d (axis-angle of that joint) when asked for.
  struct LimitResidual {
    int joint = 0, angle = 0;
    double excess = 0;
    Eigen::RowVector3d d_axis_angle = Eigen::RowVector3d::Zero();
  };
  // The active hinges of a pose, joints 1..15 in order: the residuals whose squares sum to
  // cost(). Least-squares solvers (grasp synthesis, Tink's refinement) take them as rows.
  void limit_residuals(const Pose48& pose, std::vector<LimitResidual>& out, bool jacobian = true) const;
  // Limit cost: sum over joints 1..15 and the three angles of the squared hinge (radians^2)
  // max(0, a - hi)^2 + max(0, lo - a)^2. grad (48 values, root entries 0) when not null.
  double cost(const Pose48& pose, Pose48* grad = nullptr) const;
  // Violations larger than tolerance_deg.
  AnatomyReport check(const Pose48& pose, double tolerance_deg = 0.5) const;

  // A closed fist within the limits (fingers bent at MCP / PIP / DIP, thumb folded over).
  Pose48 fist_pose() const;

 private:
  template <class Fn>
  void for_each_excess(const Pose48& pose, bool jacobian, Fn&& fn) const;
  std::array<Eigen::Matrix3d, 16> frames_;
  std::array<JointLimits, 16> limits_;
  double side_sign_ = 1;  // +1 right, -1 left (twist and spread)
};

}  // namespace oakink::hand
