#pragma once
// The OakInk-Image layout as the released data and the toolkit (oikit) have it
// (../shared/reference/ANNOTATION.md section 4):
//   image/stream_release_v2/<seq_id>/<timestamp>/<camera name>_<frame>.png   848 x 480
//   image/anno/{cam_intr, hand_j, hand_v, obj_transf, general_info}/<stem>.pkl
//   image/anno/split/<split0|split1|split2|split0_ho>/seq_{train,test}.json
//   image/obj/<object id>.obj|.ply
// A sample is [seq_id/timestamp, subject flag, frame, camera]; its file stem is the four
// joined by "__" with "/" replaced by "__". seq_id = <object>_<intent>_<subject>[_<receiver>]
// with the released intent codes (0001 use, 0002 hold, 0003 lift-up, 0004 hand-out).
// The annotation files are numpy pickles (read by oakink's pickle reader) or, where a sample
// has no pickle, the JSON twin anno_json/<stem>.json that annotate/layout.hpp writes beside
// them (the same keys). Camera frame, metres. Stems and camera names are annotate's.
#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/image/metrics.hpp"

namespace oakink::image {

constexpr int kImageWidth = 848, kImageHeight = 480;  // the camera names: annotate::kOakInkCameras

struct SampleKey {
  std::string seq_ts;  // "<seq_id>/<timestamp>"
  int subject_flag = 0, frame = 0, camera = 0;

  std::string stem() const;  // annotate::sample_stem
  std::string seq_id() const;
  std::string timestamp() const;
  nlohmann::json to_json() const;  // [seq_ts, subject_flag, frame, camera]
  // \throws InvalidInputError naming `where` for anything but a list of a string and 3 integers
  static SampleKey from_json(const nlohmann::json& j, const std::string& where);
  // The key of a file stem (<seq_id>__<timestamp>__<flag>__<frame>__<camera>).
  // \throws InvalidInputError for another form
  static SampleKey from_stem(const std::string& stem);
  bool operator==(const SampleKey&) const = default;
};

// <object>_<intent code>_<subject>[_<receiver>]; intent "use" | "hold" | "liftup" | "handover".
struct SequenceId {
  std::string object, intent_code, subject, receiver;
  std::string intent() const;
  std::string str() const;
  // \throws InvalidInputError for another form or an unknown intent code
  static SequenceId parse(const std::string& seq_id);
};
// The released intent code of an intent name (use 0001, hold 0002, liftup 0003, handover 0004).
std::string intent_code(const std::string& intent);

// The protocol names of the paper and the split folders of the release.
// "SP0" -> "split0", "SP1" -> "split1", "SP2" -> "split2", "SP0-HO" -> "split0_ho".
std::string split_folder(const std::string& protocol);

// A sample's general_info: the hand in the world frame, the camera, the object's pose.
struct GeneralInfo {
  Eigen::Matrix<double, 16, 4> hand_pose_quat = Eigen::Matrix<double, 16, 4>::Zero();  // w, x, y, z; root in the world
  Eigen::Matrix<double, 10, 1> hand_shape = Eigen::Matrix<double, 10, 1>::Zero();
  Eigen::Vector3d hand_tsl = Eigen::Vector3d::Zero();                                   // world (m)
  Eigen::Matrix4d T_cam_world = Eigen::Matrix4d::Identity();                            // cam_extr
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();                                      // cam_intr
  Eigen::Matrix4d T_world_object = Eigen::Matrix4d::Identity();                         // obj_anno
  // The 48 axis-angle values of the pose with the root in the world frame, or turned into
  // the camera frame (R_c = R_cw R_root, as oikit's get_mano_pose).
  Eigen::Matrix<double, 48, 1> pose_world() const;
  Eigen::Matrix<double, 48, 1> pose_camera() const;
};

class Dataset {
 public:
  // `root` holds image/ (or is the image/ folder itself). \throws IOError when there is no anno/.
  explicit Dataset(const std::string& root);
  const std::string& image_root() const { return image_; }

  // The samples of a split part: "train" or "test" (seq_<part>.json of the split folder).
  std::vector<SampleKey> split(const std::string& protocol, const std::string& part) const;
  std::vector<std::string> protocols() const;  // the split folders present, as protocol names
  // Every annotated sample (anno/hand_j/*.pkl and anno_json/*.json), sorted by stem.
  std::vector<SampleKey> samples() const;

  Eigen::Matrix3d intrinsics(const SampleKey& k) const;  // cam_intr
  Joints21 hand_joints(const SampleKey& k) const;        // hand_j, camera frame
  Points hand_verts(const SampleKey& k) const;           // hand_v, camera frame: 778 x 3 (MANO), 1,754 x 3 (the open hand)
  Eigen::Matrix4d object_transform(const SampleKey& k) const;  // obj_transf: T_c_o
  // general_info: numpy arrays or torch tensors (as the release pickles them), or the twin's
  // "general_info". \throws IOError naming the file and the missing or malformed field
  GeneralInfo general_info(const SampleKey& k) const;
  std::string image_path(const SampleKey& k) const;
  // The object's mesh (image/obj/<id>.obj or .ply), cached; \throws IOError when absent.
  const geom::Mesh& object_mesh(const std::string& object_id) const;
  // The category of an object from image/obj/meta.json ({"<id>": {"category": ...}}) when
  // there is one, else the object id itself.
  std::string object_category(const std::string& object_id) const;

 private:
  // `values` numbers, or (0) any positive multiple of 3.
  std::vector<double> read_array(const std::string& folder, const SampleKey& k, std::size_t values) const;
  std::string image_;
  nlohmann::json meta_;
  mutable std::map<std::string, geom::Mesh> meshes_;
};

// Which of the 21 joints project inside the image: uv = (K X)[:2] / (z + 1e-6) (oikit's
// persp_project) within [0, 848) x [0, 480), z > 0.
std::array<bool, 21> joints_in_image(const Joints21& joints, const Eigen::Matrix3d& K);

}  // namespace oakink::image
