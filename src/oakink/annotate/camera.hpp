#pragma once
// Calibrated capture cameras as labs store them (EasyMocap, OpenCV): intrinsics K with pixel
// centres at integer coordinates (the OpenCV convention), lens distortion (k1 k2 p1 p2 k3,
// OpenCV's model), and extrinsics world-to-camera X_cam = R X_world + T (metres).
// render::Camera samples pixel (u, v) at (u + 0.5, v + 0.5): render_camera() converts.
#include <Eigen/Dense>
#include <array>
#include <string>

#include "oakink/render/camera.hpp"

namespace oakink::annotate {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

struct CaptureCamera {
  std::string name;                               // "01", "north_east_color", ...
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // [fx s cx; 0 fy cy; 0 0 1] (px, OpenCV)
  std::array<double, 5> dist{};                   // k1 k2 p1 p2 k3 (OpenCV order)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world-to-camera rotation
  Vec3 T = Vec3::Zero();                          // world-to-camera translation (m)
  int width = 0, height = 0;                      // image size (px)

  Vec3 to_camera(const Vec3& X_world) const { return R * X_world + T; }
  Vec3 center() const { return -R.transpose() * T; }  // camera centre in the world (m)
  bool has_distortion() const;
  // Distorted pixel of a camera-frame point (z > 0), and d(u, v)/d(X_cam) when J is not null.
  Vec2 project_camera(const Vec3& X_cam, Eigen::Matrix<double, 2, 3>* J = nullptr) const;
  // Distorted pixel of a world point.
  Vec2 project(const Vec3& X_world) const { return project_camera(to_camera(X_world)); }
  // The normalised undistorted coordinates (x/z, y/z) of a distorted pixel (OpenCV's
  // undistortPoints without P: iterative inversion of the distortion, 20 fixed-point steps).
  Vec2 undistort_normalized(const Vec2& uv) const;
  // The pinhole pixel (K applied to undistort_normalized): what a distortion-free camera sees.
  Vec2 undistort(const Vec2& uv) const;
  // P = K [R | T] (3 x 4), for linear triangulation of undistorted pixels.
  Eigen::Matrix<double, 3, 4> projection() const;
  // T_cam_world (4 x 4), OakInk's `cam_extr`.
  Eigen::Matrix4d T_cam_world() const;
  // The same camera without distortion for the rasteriser (principal point + 0.5 px).
  render::Camera render_camera() const;
};

// Throws InvalidInputError naming `source` and the camera when K, R, T, dist or the size are
// not finite / positive / a rotation.
void validate(const CaptureCamera& camera, const std::string& source);

// Rotation matrix of a Rodrigues vector (OpenCV's cv::Rodrigues) and back.
Eigen::Matrix3d rodrigues_to_matrix(const Vec3& r);
Vec3 matrix_to_rodrigues(const Eigen::Matrix3d& R);

}  // namespace oakink::annotate
