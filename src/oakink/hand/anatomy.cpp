#include "oakink/hand/anatomy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "oakink/core/errors.hpp"

namespace oakink::hand {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d rot_x(double a) {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Eigen::Matrix3d rot_y(double a) {
  Eigen::Matrix3d R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Eigen::Matrix3d rot_z(double a) {
  Eigen::Matrix3d R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}

void require_joint(int joint) {
  if (joint < 1 || joint > 15)
    throw InvalidInputError("anatomy joint " + std::to_string(joint) + " is outside 1..15 (joint 0 is the wrist).");
}

// Child position of joint j for the twist axis: the next joint, or the fingertip vertex.
Eigen::Vector3d child_point(const HandModel& m, const Mat16x3& J, int j) {
  for (int k = j + 1; k < 16; ++k)
    if (m.parents[k] == j) return J.row(k).transpose();
  // Last joint of a chain: fingertip vertex (tips are ordered thumb, index, middle, ring, little).
  int tip = -1;
  switch (j) {
    case 3: tip = 1; break;
    case 6: tip = 2; break;
    case 9: tip = 4; break;
    case 12: tip = 3; break;
    case 15: tip = 0; break;
    default: break;
  }
  if (tip < 0) throw InvalidInputError("joint " + std::to_string(j) + " has no child and is not a finger's last joint.");
  return m.v_template.row(m.tip_vertex_ids[tip]).transpose();
}

}  // namespace

std::array<JointLimits, 16> default_joint_limits() {
  std::array<JointLimits, 16> L{};
  const double inf = 1e9;
  L[0] = {-inf, inf, -inf, inf, -inf, inf};
  for (int f : {1, 4, 7, 10}) {
    L[f] = {0, 0, -5, 5, 0, 90};      // finger MCP
    L[f + 1] = {0, 0, 0, 0, 0, 90};   // PIP
    L[f + 2] = {0, 0, 0, 0, 0, 90};   // DIP
  }
  L[13] = {-45, 45, -15, 45, 0, 45};  // thumb CMC
  L[14] = {0, 0, -10, 10, 0, 90};     // thumb MCP
  L[15] = {0, 0, 0, 0, 0, 90};        // thumb IP
  return L;
}

const std::string& joint_name(int joint) {
  static const std::array<std::string, 16> names{
      "wrist",      "index MCP",  "index PIP",  "index DIP",  "middle MCP", "middle PIP",
      "middle DIP", "little MCP", "little PIP", "little DIP", "ring MCP",   "ring PIP",
      "ring DIP",   "thumb CMC",  "thumb MCP",  "thumb IP"};
  if (joint < 0 || joint > 15) throw InvalidInputError("joint " + std::to_string(joint) + " is outside 0..15.");
  return names[joint];
}

std::string AnatomyReport::summary() const {
  if (violations.empty()) return "within limits";
  std::string s = std::to_string(violations.size()) + " limit violation" + (violations.size() == 1 ? "" : "s");
  char buf[200];
  std::snprintf(buf, sizeof buf, " (max %.1f deg):", max_excess_deg);
  s += buf;
  for (std::size_t i = 0; i < violations.size(); ++i) {
    const auto& v = violations[i];
    std::snprintf(buf, sizeof buf, "%s %s %s %.1f deg %s %.1f (by %.1f)", i ? ";" : "", joint_name(v.joint).c_str(),
                  v.angle.c_str(), v.value_deg, v.value_deg > v.limit_deg ? ">" : "<", v.limit_deg, v.excess_deg);
    s += buf;
  }
  return s;
}

Anatomy::Anatomy(const HandModel& model) : Anatomy(model, default_joint_limits()) {}

Anatomy::Anatomy(const HandModel& m, const std::array<JointLimits, 16>& limits) : limits_(limits) {
  validate(m);
  side_sign_ = m.side == Side::Right ? 1.0 : -1.0;
  const Mat16x3 J = m.J_regressor * m.v_template;
  // Back of the hand: (index MCP - wrist) x (little MCP - wrist) points to the palm for a
  // right hand (fingers -x, index +z, as in MANO) and to the back for a mirrored left hand.
  const Eigen::Vector3d a = (J.row(1) - J.row(0)).transpose(), b = (J.row(7) - J.row(0)).transpose();
  Eigen::Vector3d dorsal = a.cross(b);
  if (dorsal.norm() == 0) throw InvalidInputError("hand model rest joints are degenerate (index and little MCP collinear with the wrist).");
  dorsal = -side_sign_ * dorsal.normalized();
  Eigen::Vector3d radial = (J.row(1) - J.row(7)).transpose();
  radial = (radial - radial.dot(dorsal) * dorsal).normalized();
  frames_[0].setIdentity();
  for (int j = 1; j < 16; ++j) {
    Eigen::Vector3d t = child_point(m, J, j) - J.row(j).transpose();
    if (t.norm() == 0) throw InvalidInputError("joint " + std::to_string(j) + " coincides with its child in the rest pose.");
    t.normalize();
    const Eigen::Vector3d up = j >= 13 ? Eigen::Vector3d((dorsal + radial).normalized()) : dorsal;
    Eigen::Vector3d u = up - up.dot(t) * t;
    if (u.norm() < 1e-6) throw InvalidInputError("joint " + std::to_string(j) + ": bone is parallel to its up direction.");
    u.normalize();
    frames_[j].col(0) = t;
    frames_[j].col(1) = u;
    frames_[j].col(2) = t.cross(u);
  }
}

Eigen::Vector3d Anatomy::angles(int joint, const Eigen::Vector3d& r) const { return angles(joint, r, nullptr); }

Eigen::Vector3d Anatomy::angles(int joint, const Eigen::Vector3d& r, Eigen::Matrix3d* Jac) const {
  require_joint(joint);
  const Eigen::Matrix3d& A = frames_[joint];
  Eigen::Matrix3d R;
  std::array<Eigen::Matrix3d, 3> dR;
  rodrigues(r, R, Jac ? &dR : nullptr);
  const Eigen::Matrix3d P = A.transpose() * R * A;
  // P = Rz(g) Ry(s) Rx(t): P20 = -sin s, P21 = cos s sin t, P22 = cos s cos t,
  // P10 = sin g cos s, P00 = cos g cos s.
  const double s = std::asin(std::clamp(-P(2, 0), -1.0, 1.0));
  const double t = std::atan2(P(2, 1), P(2, 2));
  const double g = std::atan2(P(1, 0), P(0, 0));
  if (Jac) {
    const double cs = std::sqrt(std::max(1.0 - P(2, 0) * P(2, 0), 1e-24));
    const double nt = std::max(P(2, 1) * P(2, 1) + P(2, 2) * P(2, 2), 1e-300);
    const double ng = std::max(P(1, 0) * P(1, 0) + P(0, 0) * P(0, 0), 1e-300);
    for (int c = 0; c < 3; ++c) {
      const Eigen::Matrix3d dP = A.transpose() * dR[c] * A;
      const double ds = -dP(2, 0) / cs;
      const double dt = (P(2, 2) * dP(2, 1) - P(2, 1) * dP(2, 2)) / nt;
      const double dg = (P(0, 0) * dP(1, 0) - P(1, 0) * dP(0, 0)) / ng;
      (*Jac)(0, c) = side_sign_ * dt;
      (*Jac)(1, c) = side_sign_ * ds;
      (*Jac)(2, c) = -dg;
    }
  }
  return Eigen::Vector3d(side_sign_ * t, side_sign_ * s, -g);
}

Eigen::Vector3d Anatomy::rotation(int joint, double twist, double spread, double bend) const {
  require_joint(joint);
  const Eigen::Matrix3d& A = frames_[joint];
  const Eigen::Matrix3d P = rot_z(-bend) * rot_y(side_sign_ * spread) * rot_x(side_sign_ * twist);
  return axis_angle(A * P * A.transpose());
}

Eigen::Matrix<double, 45, 1> Anatomy::pose_angles(const Pose48& pose) const {
  Eigen::Matrix<double, 45, 1> a;
  for (int j = 1; j < 16; ++j) a.segment<3>(3 * (j - 1)) = angles(j, pose.segment<3>(3 * j));
  return a;
}

Pose48 Anatomy::pose_from_angles(const Eigen::Matrix<double, 45, 1>& a, const Eigen::Vector3d& root) const {
  Pose48 p;
  p.head<3>() = root;
  for (int j = 1; j < 16; ++j) {
    const int i = 3 * (j - 1);
    p.segment<3>(3 * j) = rotation(j, a[i], a[i + 1], a[i + 2]);
  }
  return p;
}

// Calls fn(joint, angle, excess, J) for every angle of joints 1..15 outside its limits; J is the
// 3 x 3 Jacobian of the joint's angles (valid only when `jacobian`). No allocation.
template <class Fn>
void Anatomy::for_each_excess(const Pose48& pose, bool jacobian, Fn&& fn) const {
  for (int j = 1; j < 16; ++j) {
    Eigen::Matrix3d Jac;
    const Eigen::Vector3d a = angles(j, pose.segment<3>(3 * j), jacobian ? &Jac : nullptr);
    const JointLimits& L = limits_[j];
    const double lo[3] = {L.twist_lo * kDeg, L.spread_lo * kDeg, L.bend_lo * kDeg};
    const double hi[3] = {L.twist_hi * kDeg, L.spread_hi * kDeg, L.bend_hi * kDeg};
    for (int k = 0; k < 3; ++k) {
      double e = 0;
      if (a[k] > hi[k]) e = a[k] - hi[k];
      else if (a[k] < lo[k]) e = a[k] - lo[k];
      if (e != 0) fn(j, k, e, Jac);
    }
  }
}

void Anatomy::limit_residuals(const Pose48& pose, std::vector<LimitResidual>& out, bool jacobian) const {
  out.clear();
  for_each_excess(pose, jacobian, [&](int j, int k, double e, const Eigen::Matrix3d& J) {
    LimitResidual r;
    r.joint = j;
    r.angle = k;
    r.excess = e;
    if (jacobian) r.d_axis_angle = J.row(k);
    out.push_back(r);
  });
}

double Anatomy::cost(const Pose48& pose, Pose48* grad) const {
  double c = 0;
  if (grad) grad->setZero();
  for_each_excess(pose, grad != nullptr, [&](int j, int k, double e, const Eigen::Matrix3d& J) {
    c += e * e;
    if (grad) grad->segment<3>(3 * j) += 2 * e * J.row(k).transpose();
  });
  return c;
}

AnatomyReport Anatomy::check(const Pose48& pose, double tolerance_deg) const {
  AnatomyReport rep;
  static const char* names[3] = {"twist", "spread", "bend"};
  for (int j = 1; j < 16; ++j) {
    const Eigen::Vector3d a = angles(j, pose.segment<3>(3 * j)) / kDeg;
    const JointLimits& L = limits_[j];
    const double lo[3] = {L.twist_lo, L.spread_lo, L.bend_lo};
    const double hi[3] = {L.twist_hi, L.spread_hi, L.bend_hi};
    for (int k = 0; k < 3; ++k) {
      AngleViolation v;
      v.joint = j;
      v.angle = names[k];
      v.value_deg = a[k];
      if (a[k] > hi[k] + tolerance_deg) v.limit_deg = hi[k], v.excess_deg = a[k] - hi[k];
      else if (a[k] < lo[k] - tolerance_deg) v.limit_deg = lo[k], v.excess_deg = lo[k] - a[k];
      else continue;
      rep.max_excess_deg = std::max(rep.max_excess_deg, v.excess_deg);
      rep.violations.push_back(v);
    }
  }
  return rep;
}

Pose48 Anatomy::fist_pose() const {
  Eigen::Matrix<double, 45, 1> a = Eigen::Matrix<double, 45, 1>::Zero();
  auto set = [&](int joint, double twist, double spread, double bend) {
    a.segment<3>(3 * (joint - 1)) = Eigen::Vector3d(twist, spread, bend) * kDeg;
  };
  for (int f : {1, 4, 7, 10}) {
    set(f, 0, 0, 85);
    set(f + 1, 0, 0, 88);
    set(f + 2, 0, 0, 72);
  }
  // The thumb pronates and adducts at the CMC and folds over the middle phalanges.
  set(13, -30, -12, 42);
  set(14, 0, 0, 60);
  set(15, 0, 0, 50);
  return pose_from_angles(a);
}

}  // namespace oakink::hand
