#pragma once
// Readers and writers of the files a capture lab already has (docs/annotate.md, section 1):
//   cameras:   EasyMocap's OpenCV YAML pair intri.yml / extri.yml, or cameras.json;
//   keypoints: OpenPose JSON, COCO-WholeBody JSON or a plain JSON, one file per camera and
//              frame, 21 hand joints in the OpenPose order (= OakInk's and manotorch's);
//   masks:     binary PNG per camera and frame.
// Every reader validates what it reads and throws IOError / InvalidInputError with one
// sentence naming the file and the field (a camera missing from one file, a keypoint array
// of the wrong length, NaN, a mask of the wrong size, ...).
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "oakink/annotate/camera.hpp"
#include "oakink/hand/model.hpp"
#include "oakink/render/image.hpp"

namespace oakink::annotate {

// ---- Cameras ----
// intri.yml (`names`, `K_<n>`, `dist_<n>` (or `D_<n>`), optional `H_<n>`, `W_<n>`) and
// extri.yml (`R_<n>` Rodrigues 3x1, `T_<n>` 3x1 metres; `Rot_<n>` ignored), OpenCV
// FileStorage YAML (`%YAML:1.0` header, `!!opencv-matrix` with rows / cols / dt / data).
// Cameras in the order of `names`. Image size: H_/W_ when present, else `default_size`
// (width, height), else InvalidInputError asking for it. Numbers as OpenCV writes them
// ("1.", "-0.", ".Nan", data wrapped over lines); dist_ may be 1x4 / 1x5 (or longer with zero
// terms beyond k3); a missing dist_ (and D_) is an error (write 1x5 zeros for none).
std::vector<CaptureCamera> read_easymocap_cameras(const std::string& intri_path, const std::string& extri_path,
                                                  Eigen::Vector2i default_size = Eigen::Vector2i::Zero());
// Writes both files as EasyMocap does (`%YAML:1.0`, `---`, names, K_, dist_, H_, W_; R_, Rot_, T_;
// \r\n line ends, `{:.6f}` numbers, so values come back to 5e-7). Camera names must be
// letters, digits, '_' or '-' (they become YAML keys).
void write_easymocap_cameras(const std::string& dir, const std::vector<CaptureCamera>& cameras);
// cameras.json: {"cameras": [{"name", "K" 3x3, "dist" [5], "T_cam_world" 4x4, "width", "height"}]}
// ("dist" may be left out: no distortion). Written with round-trip precision: exact.
std::vector<CaptureCamera> read_cameras_json(const std::string& path);
void write_cameras_json(const std::string& path, const std::vector<CaptureCamera>& cameras);
// A folder with intri.yml + extri.yml (preferred when both kinds are there) or cameras.json,
// or either file itself (intri.yml / extri.yml find their partner: the same name with
// intri <-> extri, in the same folder).
std::vector<CaptureCamera> read_cameras(const std::string& path, Eigen::Vector2i default_size = Eigen::Vector2i::Zero());

// ---- 2D hand keypoints ----
// One hand in one view: x, y (px, OpenCV convention) and confidence in [0, 1] per joint;
// confidence 0 = not labelled. Readers clamp a confidence above 1 (COCO's visibility flag 2,
// some detectors' scores) to 1.
struct HandKeypoints {
  Eigen::Matrix<double, 21, 3> uvc = Eigen::Matrix<double, 21, 3>::Zero();
  bool any() const { return (uvc.col(2).array() > 0).any(); }
};

enum class KeypointFormat {
  Auto,           // by content: "people" -> OpenPose, "annotations"/133-point "keypoints" -> COCO, else plain
                  // ("keypoints" beside "side" is plain; a file with none of these keys is an error)
  OpenPose,       // {"people": [{"hand_right_keypoints_2d": [x, y, c] x 21 flat, "hand_left_keypoints_2d": ...}]}
  CocoWholeBody,  // {"annotations": [{"keypoints": 133 x 3 flat}]} (or a bare 133 x 3 "keypoints");
                  // left 91-111, right 112-132; also "lefthand_kpts" / "righthand_kpts" (the data
                  // set's files) and mmpose's "instance_info" / 133 x (x, y) "keypoints" + "keypoint_scores"
  Plain,          // {"right": [[x, y, c] x 21], "left": ...} or {"side": "right", "keypoints": [[x, y, c] x 21]},
                  // or EasyMocap's {"annots": [{"handr2d": [[x, y, c] x 21], "handl2d": ...}]}
};
// The hand of `side` in one file: the first person (OpenPose `people`, COCO instances,
// EasyMocap `annots`) that has it, or person number `person` when >= 0 (the giver and the
// receiver of a handover are two people). A file without that hand gives all confidences 0
// (so does null or [] in its field). Hands are 63 numbers flat or 21
// rows of 3. Throws naming the file and field for a wrong length, NaN (Python's bare NaN
// token is accepted by the parser and reported in its field), a negative confidence or an
// unknown layout.
HandKeypoints read_keypoints_file(const std::string& path, hand::Side side, KeypointFormat format = KeypointFormat::Auto,
                                  int person = -1);

// The keypoints of a sequence: `dir/<camera>/<frame>.json`, frames = the union of the file
// stems over the cameras in file-name order, digit runs compared as numbers ("9" before "10",
// so unpadded frame numbers keep their order); a camera without a frame's file gives an
// absent hand (confidence 0). A camera folder missing altogether is an error naming it, and
// so is a sequence without any file.
struct KeypointFrames {
  std::vector<std::string> cameras;               // camera names (the order given)
  std::vector<std::string> frames;                // frame stems ("000000", ...)
  std::vector<std::vector<HandKeypoints>> views;  // [frame][camera]
};
KeypointFrames read_keypoint_folders(const std::string& dir, const std::vector<std::string>& camera_names,
                                     hand::Side side, KeypointFormat format = KeypointFormat::Auto, int person = -1);
// OpenPose JSON with one person; a null hand writes 63 zeros.
void write_openpose_json(const std::string& path, const HandKeypoints* right, const HandKeypoints* left);

// ---- Masks ----
// `dir/<camera>/<frame>.png` as a 1-channel image, 255 where the file is non-zero
// (foreground; colour files converted to grey first) and 0 elsewhere, or an empty Image when
// the file does not exist; throws naming the file when its size is not the camera's.
render::Image read_mask(const std::string& dir, const CaptureCamera& camera, const std::string& frame);

}  // namespace oakink::annotate
