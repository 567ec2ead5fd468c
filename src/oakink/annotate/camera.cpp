// Capture cameras: OpenCV's distortion model, its inverse, and the conversions to the
// rasteriser's pinhole camera.
#include "oakink/annotate/camera.hpp"

#include <cmath>

#include "oakink/core/errors.hpp"

namespace oakink::annotate {

bool CaptureCamera::has_distortion() const {
  for (double d : dist)
    if (d != 0) return true;
  return false;
}

Vec2 CaptureCamera::project_camera(const Vec3& X, Eigen::Matrix<double, 2, 3>* J) const {
  const double iz = 1.0 / X.z();
  const double x = X.x() * iz, y = X.y() * iz;
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  const Vec2 uv(K(0, 0) * xd + K(0, 1) * yd + K(0, 2), K(1, 1) * yd + K(1, 2));
  if (J) {
    // d(xd, yd)/d(x, y), then d(x, y)/dX.
    const double dradial = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d radial / d r2
    Eigen::Matrix2d D;
    D(0, 0) = radial + x * dradial * 2 * x + 2 * p1 * y + p2 * 6 * x;
    D(0, 1) = x * dradial * 2 * y + 2 * p1 * x + p2 * 2 * y;
    D(1, 0) = y * dradial * 2 * x + p1 * 2 * x + 2 * p2 * y;
    D(1, 1) = radial + y * dradial * 2 * y + p1 * 6 * y + 2 * p2 * x;
    Eigen::Matrix2d Kp;
    Kp << K(0, 0), K(0, 1), 0, K(1, 1);
    Eigen::Matrix<double, 2, 3> P;
    P << iz, 0, -x * iz, 0, iz, -y * iz;
    *J = Kp * D * P;
  }
  return uv;
}

Vec2 CaptureCamera::undistort_normalized(const Vec2& uv) const {
  // Inverse of K (upper triangular), then OpenCV's fixed-point iteration.
  const double yd = (uv.y() - K(1, 2)) / K(1, 1);
  const double xd = (uv.x() - K(0, 2) - K(0, 1) * yd) / K(0, 0);
  if (!has_distortion()) return {xd, yd};
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  double x = xd, y = yd;
  for (int it = 0; it < 20; ++it) {
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y};
}

Vec2 CaptureCamera::undistort(const Vec2& uv) const {
  const Vec2 n = undistort_normalized(uv);
  return {K(0, 0) * n.x() + K(0, 1) * n.y() + K(0, 2), K(1, 1) * n.y() + K(1, 2)};
}

Eigen::Matrix<double, 3, 4> CaptureCamera::projection() const {
  Eigen::Matrix<double, 3, 4> Rt;
  Rt << R, T;
  return K * Rt;
}

Eigen::Matrix4d CaptureCamera::T_cam_world() const {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = R;
  M.topRightCorner<3, 1>() = T;
  return M;
}

render::Camera CaptureCamera::render_camera() const {
  render::Camera c;
  c.intrinsics.fx = K(0, 0);
  c.intrinsics.fy = K(1, 1);
  c.intrinsics.cx = K(0, 2) + 0.5;
  c.intrinsics.cy = K(1, 2) + 0.5;
  c.intrinsics.width = width;
  c.intrinsics.height = height;
  c.R = R;
  c.t = T;
  return c;
}

void validate(const CaptureCamera& c, const std::string& source) {
  const std::string who = source + ": camera '" + c.name + "'";
  require(c.K.allFinite() && c.K(0, 0) > 0 && c.K(1, 1) > 0 && c.K(1, 0) == 0 && c.K(2, 0) == 0 && c.K(2, 1) == 0 &&
              c.K(2, 2) == 1,
          who + ": K must be finite [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  for (double d : c.dist) require(std::isfinite(d), who + ": dist has a non-finite value");
  require(c.R.allFinite() && (c.R * c.R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-4 &&
              c.R.determinant() > 0,
          who + ": R is not a rotation");
  require(c.T.allFinite(), who + ": T has a non-finite value");
  require(c.width > 0 && c.height > 0, who + ": the image size (width, height) must be positive");
}

Eigen::Matrix3d rodrigues_to_matrix(const Vec3& r) {
  const double theta = r.norm();
  if (theta < 1e-12) {
    Eigen::Matrix3d S;
    S << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    return Eigen::Matrix3d::Identity() + S;
  }
  return Eigen::AngleAxisd(theta, r / theta).toRotationMatrix();
}

Vec3 matrix_to_rodrigues(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

}  // namespace oakink::annotate
