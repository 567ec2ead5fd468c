#pragma once
// What `annotate fit` writes and `annotate eval` / `annotate store` read: fit.json (per
// frame MANO pose, shape, wrist translation, 21 joints and the vertices in the world and in
// every camera, the per-term residuals and the flags; docs/annotate.md, section 3), and the
// object a fit works against (its mesh, made watertight as the metrics do, and an SDF grid).
#include <Eigen/Dense>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "oakink/annotate/camera.hpp"
#include "oakink/annotate/fit.hpp"
#include "oakink/annotate/mocap.hpp"
#include "oakink/geom/mesh.hpp"
#include "oakink/geom/sdf.hpp"

namespace oakink::annotate {

// An object for the fit and its evaluation: the mesh as read (mesh frame, metres), the
// closed copy the SDF is sampled from, and the SDF grid (2 mm, 1.5 cm of padding; beyond it
// the grid extends by the distance to its box).
struct ObjectModel {
  std::string path;
  geom::Mesh mesh;
  bool made_watertight = false;
  std::shared_ptr<geom::SdfGrid> sdf;
};
ObjectModel load_object_model(const std::string& path);

// One frame of fit.json as read back.
struct FitFrameRecord {
  std::string frame;
  bool has_hand = false;  // false: triangulation only (joints, no MANO)
  hand::Pose48 pose = hand::Pose48::Zero();
  Eigen::VectorXd shape;
  Vec3 tsl = Vec3::Zero();
  hand::Mat21x3 joints = hand::Mat21x3::Zero();          // world (m)
  Eigen::Matrix<double, 21, 1> joint_valid = Eigen::Matrix<double, 21, 1>::Ones();  // 0 where not triangulated
  hand::RowMatXd verts;                                   // world (m), when has_hand
  std::optional<Eigen::Matrix4d> T_world_object;
  FrameTerms terms;
  bool converged = false, too_few_views = false, interpolated = false;
};
struct FitRecord {
  std::string sequence, side = "right", hand_model = "open", solver, temporal;
  double fps = 30;
  Eigen::VectorXd shape;
  std::vector<FitFrameRecord> frames;
  FitTimes times;
};

// Writes fit.json: the sequence fit, the object poses used (may be empty) and the cameras
// (joints and vertices in each camera's frame). Numbers are rounded to 1e-7.
struct FitWriteInfo {
  std::string sequence, hand_model = "open";
  std::string solver = "lm", temporal = "second-difference";
  double fps = 30;
  std::string object_path, object_poses_from;  // "", "given", "mocap"
  std::vector<ObjectPoseFrame> object_poses;
};
void write_fit_json(const std::string& path, const SequenceFit& fit, const std::vector<CaptureCamera>& cameras,
                    const FitWriteInfo& info);
// Triangulation only: the joints of each frame, no hand model.
void write_triangulation_json(const std::string& path, const std::vector<std::string>& frames,
                              const std::vector<TriangulatedHand>& tri, const FitWriteInfo& info);
FitRecord read_fit_json(const std::string& path);

}  // namespace oakink::annotate
