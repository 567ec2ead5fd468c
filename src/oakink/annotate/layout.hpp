#pragma once
// The OakInk-Image annotation layout (ANNOTATION.md section 4; oikit's oi_image.py) for fits
// and simulated captures, so PyTorch loaders of OakInk-Image read them:
//   anno/cam_intr/<stem>.pkl      3 x 3 K
//   anno/hand_j/<stem>.pkl        21 x 3 joints in the camera frame (m)
//   anno/hand_v/<stem>.pkl        778 x 3 vertices in the camera frame (m)
//   anno/obj_transf/<stem>.pkl    4 x 4 T_c_o of the AABB-centred object mesh (the loader
//                                 re-centres the mesh on its bounding-box centre first)
//   anno/general_info/<stem>.pkl  {"hand_anno": {"hand_pose" 16 x 4 quaternions (w, x, y, z),
//                                 root in the world frame, "hand_shape" 10, "hand_tsl" 3
//                                 (world, m)}, "cam_extr" 4 x 4 T_c_w, "cam_intr" 3 x 3,
//                                 "obj_anno" 4 x 4 T_w_o}
//   anno_json/<stem>.json         every field above in one JSON file (the twin)
// stem = "__".join([seq_id/timestamp, sbj_flag, frame, cam_id]).replace("/", "__").
// The pickles hold numpy float64 arrays (protocol 3; the released general_info holds torch
// tensors: call torch.from_numpy where oikit expects tensors).
#include <Eigen/Dense>
#include <array>
#include <optional>
#include <string>

#include "oakink/hand/layer.hpp"

namespace oakink::annotate {

// OakInk's camera names by cam_id.
extern const std::array<const char*, 4> kOakInkCameras;

struct ImageSampleInfo {
  std::string seq_id;     // <object>_<intent id>_<subject>[_<receiver>]
  std::string timestamp;  // e.g. 2026-12-24-00-00-00
  int sbj_flag = 0;       // 0, or 1 for the receiver of a handover
  int frame = 0;
  int cam_id = 0;
};
std::string sample_stem(const ImageSampleInfo& info);

struct ImageSampleAnno {
  ImageSampleInfo info;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix4d T_cam_world = Eigen::Matrix4d::Identity();
  hand::Mat21x3 joints_cam = hand::Mat21x3::Zero();
  hand::RowMatXd verts_cam;
  Eigen::Matrix<double, 16, 4> hand_pose_quat = Eigen::Matrix<double, 16, 4>::Zero();  // wxyz, root in the world
  Eigen::Matrix<double, 10, 1> hand_shape = Eigen::Matrix<double, 10, 1>::Zero();
  Eigen::Vector3d hand_tsl = Eigen::Vector3d::Zero();  // world (m)
  std::optional<Eigen::Matrix4d> T_world_object;       // of the mesh frame
  Eigen::Vector3d object_aabb_center = Eigen::Vector3d::Zero();  // in the mesh frame
};

// Quaternions (w, x, y, z) of a 48-value axis-angle pose.
Eigen::Matrix<double, 16, 4> pose_quaternions(const hand::Pose48& pose);

// Writes one sample's five pickles and its JSON twin under anno_dir (creating folders).
void write_image_anno(const std::string& anno_dir, const ImageSampleAnno& sample);
// Reads them back from the pickles (with the project's safe pickle reader).
ImageSampleAnno read_image_anno(const std::string& anno_dir, const std::string& stem);

}  // namespace oakink::annotate
