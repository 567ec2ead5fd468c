#pragma once
// The multi-view MANO fit of a capture sequence (paper section 3.2.3, supplementary B;
// docs/annotate.md, section 2). Per sequence:
//   1. triangulate every frame (triangulate.hpp);
//   2. shape from the median bone lengths over the sequence (one shape per sequence);
//   3. per frame, the root rotation and wrist position by Kabsch on the palm keypoints, then
//      pose + wrist against the triangulated joints (k3d) and the anatomy;
//   4. per frame, pose (48) + wrist translation (3) against the full energy
//        E_repj  sum_views,joints c rho(|proj(J) - k|^2)   Geman-McClure rho, scale robust_px
//        E_sh    sum_views,vertices (d_out(proj(v)) / sigma_sh)^2   d_out: mask distance field
//        E_intp  sum_vertices (max(0, -sdf_object(v)) / sigma_intp)^2
//        E_anat  the anatomy module's joint-limit hinges / sigma_anat, plus a weak pose prior
//      by Levenberg-Marquardt on the hand layer's analytic Jacobians (both cores across frames);
//   5. the shape again, jointly over all frames (reprojection with the poses fixed);
//   6. temporal: sweeps of step 4 with a second-difference term on the 21 joints
//        E_smooth sum_joints (|J_t - (J_t-1 + J_t+1) / 2| / sigma_smooth)^2
//      (neighbours fixed within a sweep; the default), or a Rauch-Tung-Striebel smoother
//      over pose and wrist after step 5 (the paper's post-processing: as accurate on the
//      benchmark's 45-frame sequences, smoother, but it lags behind fast motion), or none;
//   7. frames with too few views are interpolated from their neighbours and flagged.
// The reference solver (Solver::Adam) minimises the same per-frame energy with Adam for 300
// iterations per frame (the POEM protocol, lr 1e-2, gradient clipped at 0.1, plateau halving),
// starting from the same initialisation, without the temporal term.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "oakink/annotate/camera.hpp"
#include "oakink/annotate/io.hpp"
#include "oakink/annotate/silhouette.hpp"
#include "oakink/annotate/triangulate.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::annotate {

enum class Temporal { None, SecondDifference, Rts };
enum class Solver { LevenbergMarquardt, Adam };
std::string temporal_name(Temporal t);  // "none", "second-difference", "rts"
Temporal parse_temporal(const std::string& name);

struct FitOptions {
  Solver solver = Solver::LevenbergMarquardt;
  Temporal temporal = Temporal::SecondDifference;  // robust to fast motion, unlike Rts (docs/annotate.md)
  bool use_silhouette = true;   // E_sh (when masks are given)
  bool use_penetration = true;  // E_intp (when an object is given)
  int threads = 0;              // 0 = all hardware threads
  TriangulateOptions triangulate;
  int min_views = 2;            // a frame needs this many views with >= 6 keypoints
  int min_joints = 8;           // ... and this many triangulated joints
  // Residual scales (each term is a sum of squared residual / scale).
  double robust_px = 10;        // Geman-McClure scale of the reprojection error (px), at least
  // Measure the labels' noise on the initialisation (median reprojection error / 1.1774 for
  // Gaussian noise): reprojection errors are then counted in units of it (when above 1 px)
  // and the robust scale is at least 3 of them, so priors and temporal terms keep their
  // weight against noisy labels.
  bool adaptive_noise = false;
  double sigma_k3d_m = 0.005;   // initialisation against the triangulated joints (m)
  double sigma_sh_px = 3;       // silhouette distance (px)
  double silhouette_cap_px = 40;  // distances beyond are clamped (no pull from far away)
  int silhouette_stride = 4;    // every n-th hand vertex is tested against the masks
  double sigma_intp_m = 0.001;  // penetration depth (m)
  double sigma_anat_rad = 0.02; // joint-limit excess (rad)
  double sigma_pose_rad = 1.5;  // weak prior on the finger pose (rad)
  double sigma_smooth_m = 0.002;  // second difference of the joints (m)
  double sigma_bone_m = 0.001;  // bone lengths in the shape fit (m)
  double sigma_shape = 1.5;     // shape prior (in units of the shape space)
  // Rauch-Tung-Striebel smoother: measurement noise and white-acceleration process noise.
  double rts_pose_rad = 0.05, rts_tsl_m = 0.003;       // measurement standard deviations
  double rts_accel_pose = 30, rts_accel_tsl = 1.0;     // rad/s^2, m/s^2 (standard deviations)
  double fps = 30;              // frame rate (RTS time step, jitter)
  // Iterations.
  int iters_init = 15, iters_frame = 25, iters_shape = 6, sweeps = 2, iters_sweep = 8;
  int adam_iters = 300;
  double adam_lr = 1e-2;
};

struct FrameTerms {
  double repj_px = 0;       // mean reprojection error of the keypoints used (px)
  double sh_px = 0;         // mean distance outside the masks of the tested vertices (px)
  double intp_mm = 0;       // deepest hand vertex inside the object (mm)
  double anat_deg = 0;      // largest joint-limit excess (degrees)
  double smooth_mm = 0;     // mean second difference of the joints (mm)
  double energy = 0;        // the total the solver minimised
};

struct FrameFit {
  std::string frame;
  hand::Pose48 pose = hand::Pose48::Zero();  // world frame, axis-angle, flat hand mean (rad)
  Vec3 tsl = Vec3::Zero();                    // world (m)
  hand::Mat21x3 joints = hand::Mat21x3::Zero();  // world (m), OpenPose order
  hand::RowMatXd verts;                          // world (m)
  FrameTerms terms;
  int views = 0;                 // views with >= 6 keypoints
  int triangulated = 0;          // triangulated joints
  int dropped = 0;               // keypoint observations rejected by the triangulation
  int iterations = 0;
  bool converged = false;        // the solver stopped before its iteration limit
  bool too_few_views = false;    // fewer than min_views / min_joints: interpolated
  bool interpolated = false;
};

struct FitTimes {
  double triangulate_s = 0, shape_s = 0, init_s = 0, frames_s = 0, temporal_s = 0, total_s = 0;
};

struct SequenceFit {
  Eigen::VectorXd shape;         // one per sequence (#S of the model)
  std::vector<FrameFit> frames;
  FitTimes times;
  std::string side;              // "right" or "left"
  double label_sigma_px = 1;     // the labels' noise the fit measured (px per coordinate; 1 = at most 1)
  double robust_px = 10;         // the Geman-McClure scale it used (px)
};

// What the fit reads. Frames are keypoints.frames; masks[frame][camera] (empty fields = no
// mask; the whole vector may be empty); the object's SDF in its mesh frame and its pose per
// frame (both or neither).
struct FitInput {
  std::vector<CaptureCamera> cameras;
  KeypointFrames keypoints;
  std::vector<std::vector<DistanceField>> masks;
  const geom::SdfGrid* object_sdf = nullptr;
  std::vector<Eigen::Matrix4d> T_world_object;
};

// Throws InvalidInputError when the input is inconsistent (counts, NaN).
SequenceFit fit_sequence(const hand::HandLayer& layer, const FitInput& input, const FitOptions& options = {});

// The 20 bones of the 21-keypoint tree: (parent, child) in the OpenPose order.
const std::vector<std::pair<int, int>>& keypoint_bones();

}  // namespace oakink::annotate
