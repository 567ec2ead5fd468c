// Rauch-Tung-Striebel smoothing of parameter tracks and of object poses.
#include "oakink/annotate/temporal.hpp"

#include <cmath>

namespace oakink::annotate {

void rts_smooth(std::vector<double>& x, double dt, double meas, double accel) {
  const int n = int(x.size());
  if (n < 3) return;
  Eigen::Matrix2d Fm;
  Fm << 1, dt, 0, 1;
  const double q = accel * accel;
  Eigen::Matrix2d Q;
  Q << q * dt * dt * dt * dt / 4, q * dt * dt * dt / 2, q * dt * dt * dt / 2, q * dt * dt;
  const double Rm = meas * meas;
  std::vector<Eigen::Vector2d> xf(n), xp(n);
  std::vector<Eigen::Matrix2d> Pf(n), Pp(n);
  Eigen::Vector2d s(x[0], 0);
  Eigen::Matrix2d P;
  P << Rm, 0, 0, 1e2;
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      s = Fm * s;
      P = Fm * P * Fm.transpose() + Q;
    }
    xp[k] = s, Pp[k] = P;
    const double S = P(0, 0) + Rm;
    const Eigen::Vector2d K = P.col(0) / S;
    s += K * (x[k] - s(0));
    P = (Eigen::Matrix2d::Identity() - K * Eigen::RowVector2d(1, 0)) * P;
    xf[k] = s, Pf[k] = P;
  }
  Eigen::Vector2d xs = xf[n - 1];
  x[n - 1] = xs(0);
  for (int k = n - 2; k >= 0; --k) {
    const Eigen::Matrix2d C = Pf[k] * Fm.transpose() * Pp[k + 1].inverse();
    xs = xf[k] + C * (xs - xp[k + 1]);
    x[k] = xs(0);
  }
}

void smooth_object_poses(std::vector<ObjectPoseFrame>& poses, double fps, const ObjectSmoothing& o) {
  const int n = int(poses.size());
  if (n < 3) return;
  // Rotations as rotation vectors relative to the first good frame (small, continuous).
  int ref = 0;
  while (ref < n && !poses[ref].ok) ++ref;
  if (ref == n) return;
  const Eigen::Matrix3d R0 = poses[ref].T_world_object.topLeftCorner<3, 3>();
  std::vector<std::vector<double>> tracks(6, std::vector<double>(n));
  for (int f = 0; f < n; ++f) {
    const Eigen::Matrix3d dR = R0.transpose() * poses[f].T_world_object.topLeftCorner<3, 3>();
    const Eigen::AngleAxisd aa(dR);
    const Eigen::Vector3d r = aa.axis() * aa.angle();
    for (int k = 0; k < 3; ++k) {
      tracks[k][f] = poses[f].T_world_object(k, 3);
      tracks[3 + k][f] = r(k);
    }
  }
  for (int k = 0; k < 6; ++k)
    rts_smooth(tracks[k], 1.0 / fps, k < 3 ? o.meas_t_m : o.meas_r_rad, k < 3 ? o.accel_t : o.accel_r);
  for (int f = 0; f < n; ++f) {
    const Eigen::Vector3d r(tracks[3][f], tracks[4][f], tracks[5][f]);
    const double a = r.norm();
    const Eigen::Matrix3d dR = a > 0 ? Eigen::AngleAxisd(a, r / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
    poses[f].T_world_object.topLeftCorner<3, 3>() = R0 * dR;
    for (int k = 0; k < 3; ++k) poses[f].T_world_object(k, 3) = tracks[k][f];
  }
}

}  // namespace oakink::annotate
