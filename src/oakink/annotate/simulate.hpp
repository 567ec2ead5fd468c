#pragma once
// The synthetic capture benchmark's simulator (docs/annotate.md, section 4): from grasps of
// a repository, sequences of a hand approaching, grasping and lifting the object, seen by 4
// calibrated cameras, written in the input formats a lab has (so `annotate fit` reads them
// like real captures), with the ground truth beside them.
//
// World frame: z up, the desk at z = 0, origin at its centre (OakInk's checkerboard frame).
// Cameras: on the four vertical edges of a 1.5 x 1.2 x 1 m capture volume at 0.7 m, looking
// at the centre of the desk, 848 x 480, RealSense-like intrinsics with some lens distortion,
// named as OakInk's (north_east_color, south_east_color, north_west_color, south_west_color;
// north = +y, east = +x).
// Motion (frames at `fps`): the wrist moves from 20 cm away from the grasp (along the
// direction from the object to the palm, and up) to the grasp while the fingers close from
// the flat hand; a short hold; then hand and object are lifted 12 cm together. Every phase
// eases in and out (smoothstep).
// Labels: keypoints projected (with distortion), then corrupted as crowd-sourced ones are:
// Gaussian noise (noise_px), occluded joints (z-buffer of hand + object) dropped or given
// low confidence and twice the noise, gross outliers (another joint's position or a random
// point near the hand), a missing view now and then. MoCap: markers on the object surface,
// observed with marker_noise_m noise and dropouts in a MoCap frame with a known transform,
// plus a calibration recording of points seen by both systems.
//
// Handovers (the giver's hand-out and the receiver's receive grasp of one object): the giver
// holds the object 15 cm above the desk and brings it 6 cm forward while the receiver's hand
// approaches and closes on it; then the giver's fingers open and its hand withdraws 20 cm,
// and the receiver takes the object 8 cm towards itself. Each hand is a sequence of its own
// (the giver's folder is named by the pair's seq id, the receiver's adds "-receiver"); the
// other hand is in the pictures, the masks and the occlusion of the labels, not in the labels.
//
// Layout of DIR:
//   cameras/intri.yml, cameras/extri.yml, cameras/cameras.json      the rig (shared)
//   sequences.json                                                  what was simulated
//   <seq>/keypoints/<camera>/<frame>.json                          OpenPose JSON
//   <seq>/masks/<camera>/<frame>.png                               hand + object foreground
//   <seq>/images/<camera>/<frame>.png                              colour (with images = true)
//   <seq>/object.obj, markers.json, mocap.csv, mocap_calibration.json
//   <seq>/truth.json                                               ground truth (world frame)
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "oakink/annotate/camera.hpp"
#include "oakink/geom/mesh.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/ink/interaction.hpp"

namespace oakink::annotate {

// One grasp to animate: the object (canonical frame, metres, labels for part colours) and
// the hand in that frame.
struct SimGrasp {
  std::string interaction_id, object_id, category;
  ink::Intent intent = ink::Intent::Hold;
  std::string subject = "0000";
  geom::Mesh object;
  ink::HandParams hand;
};

// A handover to animate: both grasps in the object's frame (one object: giver.object).
struct SimHandover {
  SimGrasp giver, receiver;  // Intent::HandOut and Intent::Receive
};

struct SimulateOptions {
  int frames = 45;
  double fps = 30;
  double noise_px = 2;          // Gaussian label noise (px, per coordinate)
  double outliers = 0.05;       // fraction of gross outliers
  double occluded_drop = 0.5;   // an occluded joint is dropped with this probability, else low confidence
  double missing_view = 0.03;   // probability that a view has no label file in a frame
  double marker_noise_m = 0.0005;
  double marker_dropout = 0.05;
  int markers = 6;
  bool images = false;          // colour images too
  bool distortion = true;       // lens distortion in the rig (false: pinhole cameras, as OakInk-Image's K)
  double rig_distance = 1.0;    // the cameras' distance to the desk's centre, as a fraction of the rig's (1.16 m)
  std::uint64_t seed = 1;
  int threads = 0;
  std::string hand_model = "open";  // written into truth.json (for evaluation)
};

// The capture rig (deterministic for a seed); `distortion` false gives the same cameras
// without lens distortion, `distance` < 1 moves them closer to the point they look at.
std::vector<CaptureCamera> capture_rig(std::uint64_t seed, bool distortion = true, double distance = 1.0);

// Ground truth of one frame (world frame).
struct TruthFrame {
  std::string frame;
  hand::Pose48 pose = hand::Pose48::Zero();
  Vec3 tsl = Vec3::Zero();
  hand::Mat21x3 joints = hand::Mat21x3::Zero();
  Eigen::Matrix4d T_world_object = Eigen::Matrix4d::Identity();
};

struct SimulatedSequence {
  std::string name;  // <object>_<intent id>_<subject>
  SimGrasp grasp;
  Eigen::VectorXd shape;
  std::vector<TruthFrame> frames;
  Eigen::Matrix4d T_world_mocap = Eigen::Matrix4d::Identity();
  std::string side = "right", hand_model = "open";  // read back from truth.json
  double fps = 30;
  // OakInk-Image identity: the layout's seq id (<object>_<intent>_<subject>[_<receiver>]; a
  // handover's two hands share it) and sbj_flag (1 for a handover's receiver, else 0).
  std::string seq_id;
  int sbj_flag = 0;
  // A handover's other hand: its world-frame vertices per frame (empty for one hand).
  std::vector<hand::RowMatXd> other_hand;
};

// One entry of a simulator root's sequences.json.
struct SimulatedEntry {
  std::string folder, seq_id;
  int sbj_flag = 0;
};

// The frames of one grasp's sequence (no files).
SimulatedSequence animate(const hand::HandLayer& layer, const SimGrasp& grasp, const SimulateOptions& options,
                          std::uint64_t seed);

// Both hands of a handover (see above): [0] the giver (sbj_flag 0), [1] the receiver
// (sbj_flag 1), seq id <object>_0004_<giver's subject>_<receiver's subject>.
// \throws InvalidInputError when the two grasps are not of one object, or under 3 frames
std::array<SimulatedSequence, 2> animate_handover(const hand::HandLayer& layer, const SimHandover& handover,
                                                  const SimulateOptions& options, std::uint64_t seed);

// The sequences of `grasps` and then `handovers` as simulate_capture animates them: grasp i
// with seed options.seed * 1000 + i, handover k with options.seed * 1000 + grasps + k (two
// sequences each), seq ids made unique with a suffix _1, _2, ... when an object, intent and
// subject repeat. \throws InvalidInputError for nothing to animate or under 3 frames
std::vector<SimulatedSequence> animate_all(const hand::HandLayer& layer, const std::vector<SimGrasp>& grasps,
                                           const SimulateOptions& options,
                                           const std::vector<SimHandover>& handovers = {});

// Writes DIR as above; `progress(done, total)` after each sequence. Returns the sequences.
std::vector<SimulatedSequence> simulate_capture(const hand::HandLayer& layer, const std::vector<SimGrasp>& grasps,
                                                const std::string& dir, const SimulateOptions& options,
                                                const std::function<void(int, int)>& progress = {},
                                                const std::vector<SimHandover>& handovers = {});

// The sequences of a simulator's root folder (its sequences.json), or nullopt when `dir` has
// none (a sequence folder, or a lab's capture). An entry without seq_id has its folder's name.
std::optional<std::vector<SimulatedEntry>> simulated_sequences(const std::string& dir);

// truth.json of a sequence folder.
SimulatedSequence read_truth(const std::string& seq_dir);

// Posed world-frame vertices of a truth or fit frame.
hand::RowMatXd world_vertices(const hand::HandLayer& layer, const hand::Pose48& pose, const Eigen::VectorXd& shape,
                              const Vec3& tsl);

// Hand parameters of a hand given in an object's frame, expressed in the world where the
// object has pose T_world_object (root rotation and translation change, the rest stays).
void hand_to_world(const hand::HandLayer& layer, const Eigen::Matrix4d& T_world_object, const hand::Pose48& pose_object,
                   const Eigen::VectorXd& shape, const Vec3& tsl_object, hand::Pose48& pose_world, Vec3& tsl_world);

}  // namespace oakink::annotate
