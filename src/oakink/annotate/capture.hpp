#pragma once
// One capture sequence's files, read and checked together before anything is fitted or
// written (the inputs of `annotate fit`, docs/annotate.md section 1), and the grasps of a
// repository that the simulator animates.
#include <optional>
#include <string>
#include <vector>

#include "oakink/annotate/fit.hpp"
#include "oakink/annotate/io.hpp"
#include "oakink/annotate/mocap.hpp"
#include "oakink/annotate/results.hpp"
#include "oakink/annotate/simulate.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::annotate {

struct CaptureFiles {
  std::string name;            // sequence id (default: the keypoint folder's parent's name)
  std::string cameras, keypoints, masks, object, object_poses, markers, mocap, mocap_to_world;
  KeypointFormat format = KeypointFormat::Auto;
  hand::Side side = hand::Side::Right;
  int person = -1;             // which person's hand in the keypoint files (-1: the first that has it)
  bool smooth_object = true;   // RTS-smooth the MoCap object poses
  double fps = 30;
  int threads = 0;             // for reading the masks (0: all cores)
  double mask_margin_px = 41;  // mask distance fields kept this far around the foreground (>= the fit's cap)
};

// The files of a simulator's sequence folder (cameras one level up, masks and object when present).
CaptureFiles capture_files(const std::string& seq_dir);

struct LoadedCapture {
  std::string name;
  FitInput input;                          // cameras, keypoints, mask fields, object SDF + poses
  std::optional<ObjectModel> object;
  std::vector<ObjectPoseFrame> object_poses;
  std::string poses_from;                  // "", "given", "mocap", "mocap, RTS-smoothed"
};
// Reads and validates everything (throws naming the file and the field); input.object_sdf
// points into the returned object, so keep the LoadedCapture alive while fitting.
LoadedCapture load_capture(const CaptureFiles& files);

// Up to n right-hand grasps of a repository for the simulator: not rejected, not a half of a
// handover, not generated; one category after another (round robin), each category cycling
// through its objects, so n sequences cover n categories (then objects) when the repository
// has them. Subjects are numbered 0001, 0002, ...
std::vector<SimGrasp> grasps_for_simulation(const repo::Repository& repo, int n);

// Up to n handover pairs of a repository for the simulator (Repository::handover_pairs): both
// hands right, neither rejected nor generated; one category after another, as above.
// Subjects: the giver 0001, 0003, ..., the receiver the next number.
std::vector<SimHandover> handovers_for_simulation(const repo::Repository& repo, int n);

}  // namespace oakink::annotate
