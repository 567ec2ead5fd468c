#pragma once
// `annotate eval`: a fit scored against the simulator's ground truth (docs/annotate.md,
// section 4). Per frame and per sequence (mm unless named):
//   MPJPE, MPVPE          mean joint / vertex error in the world frame (absolute);
//   *_rel                 the same after subtracting each hand's wrist (joint 0);
//   PA-MPJPE              after the similarity Procrustes of OakInk-HMR's evaluator
//                         (centre, Frobenius-normalise, orthogonal Procrustes, rescale);
//   penetration           deepest fitted hand vertex inside the object at its fitted pose;
//   contact IoU           hand vertices within 2 mm of the object (or inside), fit vs truth,
//                         over the frames where the truth has contact;
//   object error          translation (mm) and rotation (degrees) of the object pose;
//   jitter                mean joint acceleration |J_t+1 - 2 J_t + J_t-1| fps^2 (m/s^2),
//                         of the fit and of the truth.
#include <limits>
#include <string>
#include <vector>

#include "oakink/annotate/results.hpp"
#include "oakink/annotate/simulate.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::annotate {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct FrameScore {
  std::string frame;
  double mpjpe_mm = kNaN, mpjpe_rel_mm = kNaN, pa_mpjpe_mm = kNaN;
  double mpvpe_mm = kNaN, mpvpe_rel_mm = kNaN;
  double penetration_mm = kNaN, truth_penetration_mm = kNaN, contact_iou = kNaN;
  double object_t_mm = kNaN, object_r_deg = kNaN;
  bool flagged = false;  // not converged, too few views or interpolated
};

struct SequenceScore {
  std::string sequence;
  std::vector<FrameScore> frames;
  FrameScore mean;  // NaN-skipping means over frames (frame = "mean")
  double jitter_fit = kNaN, jitter_truth = kNaN;  // m/s^2
  double fit_seconds = 0;
  int flagged = 0;
};

struct EvalReport {
  std::vector<SequenceScore> sequences;
  SequenceScore overall;  // means over all frames of all sequences
};

// Scores one sequence. `object` is the sequence's object (for penetration and contact;
// null: those fields stay NaN).
SequenceScore score_sequence(const hand::HandLayer& layer, const SimulatedSequence& truth, const FitRecord& fit,
                             const ObjectModel* object);

// The similarity Procrustes error (m) of OakInk-HMR / FreiHAND (reflections allowed;
// geom::align_similarity); NaN when either set is a single point.
double procrustes_error(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& gt);

// Means of a report (recomputes `overall` from the sequences).
void summarise(EvalReport& report);

}  // namespace oakink::annotate
