#include "oakink/render/camera.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "oakink/core/errors.hpp"

namespace oakink::render {

namespace {
double radians(double deg) { return deg * std::numbers::pi / 180.0; }
}  // namespace

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Intrinsics Intrinsics::scaled(int factor) const {
  require(factor >= 1, "Intrinsics::scaled: factor must be at least 1");
  return {fx * factor, fy * factor, cx * factor, cy * factor, width * factor, height * factor};
}

Intrinsics intrinsics_from_fov(int width, int height, double fov_y_deg) {
  require(width > 0 && height > 0, "intrinsics_from_fov: image size must be positive");
  require(fov_y_deg > 0 && fov_y_deg < 180, "intrinsics_from_fov: fov_y_deg must be in (0, 180)");
  const double f = 0.5 * height / std::tan(0.5 * radians(fov_y_deg));
  return {f, f, 0.5 * width, 0.5 * height, width, height};
}

Eigen::Vector2d Camera::project(const Vec3& x) const {
  Vec3 c = to_camera(x);
  return {intrinsics.fx * c.x() / c.z() + intrinsics.cx, intrinsics.fy * c.y() / c.z() + intrinsics.cy};
}

Vec3 Camera::ray(double x, double y) const {
  Vec3 d((x - intrinsics.cx) / intrinsics.fx, (y - intrinsics.cy) / intrinsics.fy, 1.0);
  return (R.transpose() * d).normalized();
}

Camera look_at(const Intrinsics& intrinsics, const Vec3& eye, const Vec3& target, const Vec3& up) {
  Vec3 z = target - eye;
  require(z.norm() > 0 && z.allFinite(), "look_at: eye and target must be distinct finite points");
  z.normalize();
  Vec3 u = up.norm() > 0 ? up.normalized() : Vec3(Vec3::UnitZ());
  // Looking (nearly) along up: fall back to the world axis least aligned with the view.
  if (z.cross(u).norm() < 1e-9) {
    Eigen::Index axis;
    z.cwiseAbs().minCoeff(&axis);
    u = Vec3::Unit(axis);
  }
  // OpenCV frame: y (down) is -up made orthogonal to z; x = y cross z points right.
  Vec3 x = z.cross(u).normalized();
  Vec3 y = z.cross(x);
  Camera cam;
  cam.intrinsics = intrinsics;
  cam.R.row(0) = x.transpose();
  cam.R.row(1) = y.transpose();
  cam.R.row(2) = z.transpose();
  cam.t = -cam.R * eye;
  return cam;
}

Sphere bounding_sphere(const std::vector<const geom::Mesh*>& meshes) {
  geom::AABB box;
  for (const geom::Mesh* m : meshes)
    for (int i = 0; i < m->num_vertices(); ++i) box.extend(m->vertex(i));
  require(box.valid(), "bounding_sphere: the meshes have no vertices");
  Sphere s;
  s.center = box.center();
  for (const geom::Mesh* m : meshes)
    for (int i = 0; i < m->num_vertices(); ++i) s.radius = std::max(s.radius, (m->vertex(i) - s.center).norm());
  return s;
}

double framing_distance(const Intrinsics& in, double radius_m, double margin) {
  require(radius_m > 0, "framing_distance: radius must be positive");
  require(margin >= 1, "framing_distance: margin must be at least 1");
  // A sphere at distance d on the axis projects to a disc of radius f tan(a), sin(a) = r/d.
  const double hx = std::min(in.cx, in.width - in.cx) / in.fx;
  const double hy = std::min(in.cy, in.height - in.cy) / in.fy;
  require(hx > 0 && hy > 0, "framing_distance: the principal point must lie inside the image");
  const double tan_a = std::min(hx, hy) / margin;
  return radius_m * std::sqrt(1.0 + 1.0 / (tan_a * tan_a));
}

Camera orbit_camera(const Intrinsics& intrinsics, const Sphere& sphere, double azimuth_deg, double elevation_deg,
                    const OrbitOptions& options) {
  require(options.up.norm() > 0, "orbit_camera: up must be non-zero");
  const Vec3 up = options.up.normalized();
  Vec3 front = options.front - options.front.dot(up) * up;
  if (front.norm() < 1e-9) {  // front given parallel to up: any horizontal direction
    Eigen::Index axis;
    up.cwiseAbs().minCoeff(&axis);
    front = Vec3::Unit(axis) - up[axis] * up;
  }
  front.normalize();
  const Vec3 side = up.cross(front);  // azimuth +90 deg: counter-clockwise seen from above
  const double az = radians(azimuth_deg), el = radians(elevation_deg);
  const Vec3 horizontal = std::cos(az) * front + std::sin(az) * side;
  const Vec3 dir = std::cos(el) * horizontal + std::sin(el) * up;
  // Image up: the direction of increasing elevation. It equals `up` made orthogonal to the
  // view and stays defined (and continuous) at elevations of +-90 degrees.
  const Vec3 image_up = -std::sin(el) * horizontal + std::cos(el) * up;
  const double radius = sphere.radius > 0 ? sphere.radius : 1e-3;
  const Vec3 eye = sphere.center + framing_distance(intrinsics, radius, options.margin) * dir;
  return look_at(intrinsics, eye, sphere.center, image_up);
}

std::vector<Camera> orbit_cameras(const Intrinsics& intrinsics, const Sphere& sphere, int views,
                                  double elevation_deg, double azimuth0_deg, const OrbitOptions& options) {
  require(views >= 1, "orbit_cameras: need at least one view, got " + std::to_string(views));
  std::vector<Camera> cams;
  for (int i = 0; i < views; ++i)
    cams.push_back(orbit_camera(intrinsics, sphere, azimuth0_deg + 360.0 * i / views, elevation_deg, options));
  return cams;
}

}  // namespace oakink::render
