#pragma once
// Pinhole cameras in the OpenCV convention: camera x points right, y down, z forward (the
// optical axis); a world point X has camera coordinates x_c = R X + t (world-to-camera) and
// continuous image coordinates (fx x_c/z_c + cx, fy y_c/z_c + cy) in pixels.
// Pixel convention: pixel (u, v) covers [u, u+1) x [v, v+1) and is sampled at its centre
// (u + 0.5, v + 0.5); so the image centre is (width/2, height/2). (OpenCV puts pixel
// centres at integers: add 0.5 to an OpenCV cx, cy to use its K here.)
#include <Eigen/Dense>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::render {

using geom::Vec3;

// Pinhole intrinsics (pixels) and image size.
struct Intrinsics {
  double fx = 500, fy = 500;     // focal lengths (px)
  double cx = 256, cy = 256;     // principal point (px, pixel-centre convention above)
  int width = 512, height = 512;  // image size (px)

  // 3 x 3 calibration matrix [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;
  // Intrinsics of the same camera sampled `factor` times finer (supersampling): focal
  // lengths, principal point and size all scale by factor, exact in this pixel convention.
  Intrinsics scaled(int factor) const;
};

// Square-pixel intrinsics with the principal point at the image centre and vertical field
// of view fov_y_deg. \pre width, height > 0; 0 < fov_y_deg < 180.
Intrinsics intrinsics_from_fov(int width, int height, double fov_y_deg);

// A posed pinhole camera.
struct Camera {
  Intrinsics intrinsics;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world-to-camera rotation
  Vec3 t = Vec3::Zero();                            // world-to-camera translation (m)

  // Camera coordinates (m) of world point x.
  Vec3 to_camera(const Vec3& x) const { return R * x + t; }
  // Camera centre in world coordinates (m): -R^T t.
  Vec3 center() const { return -R.transpose() * t; }
  // Continuous image coordinates (px) of world point x; \pre x in front (z_c > 0).
  Eigen::Vector2d project(const Vec3& x) const;
  // Unit world-space direction of the ray through continuous image point (x, y) (px).
  Vec3 ray(double x, double y) const;
};

// Camera at `eye` looking at `target`, with world direction `up` appearing upwards in the
// image (its projection points to decreasing v). When up is parallel to the viewing
// direction another axis is used. \pre eye != target.
Camera look_at(const Intrinsics& intrinsics, const Vec3& eye, const Vec3& target, const Vec3& up = Vec3::UnitZ());

struct Sphere {
  Vec3 center = Vec3::Zero();
  double radius = 0;  // m
};
// Sphere centred at the vertices' bounding-box centre containing every vertex.
// \pre at least one mesh with a vertex.
Sphere bounding_sphere(const std::vector<const geom::Mesh*>& meshes);

// Orbit views. Azimuth turns counter-clockwise about `up` (seen from above), starting from
// `front`; elevation lifts the eye above the plane orthogonal to up.
struct OrbitOptions {
  Vec3 up = Vec3::UnitZ();      // world up (YCB and OakInk object scans are z-up)
  Vec3 front = -Vec3::UnitY();  // direction from the target to the eye at azimuth 0, elevation 0
  double margin = 1.15;         // projected bounding sphere radius = half the image's short side / margin
};
// Distance (m) from which a sphere of radius_m, centred on the optical axis, projects to a
// disc of radius (half the tighter image extent) / margin. \pre radius_m > 0, margin >= 1.
double framing_distance(const Intrinsics& intrinsics, double radius_m, double margin);
// Camera on the orbit around `sphere` at (azimuth_deg, elevation_deg), looking at its
// centre from framing_distance, so the whole sphere (and all it bounds) fits the image.
// `up` appears upwards; looking straight down (elevation 90), the image top points away
// from the eye's azimuth direction (continuous as the elevation grows).
Camera orbit_camera(const Intrinsics& intrinsics, const Sphere& sphere, double azimuth_deg, double elevation_deg,
                    const OrbitOptions& options = {});
// `views` cameras at azimuths azimuth0_deg + i * 360 / views, all at elevation_deg.
std::vector<Camera> orbit_cameras(const Intrinsics& intrinsics, const Sphere& sphere, int views,
                                  double elevation_deg, double azimuth0_deg = 0, const OrbitOptions& options = {});

}  // namespace oakink::render
