#pragma once
// Intent-oriented grasp synthesis (issue 5): source grasps from the Oak affordances.
//
// Given an object (mesh with phrase-labelled parts), an intent and a seed, K grasps from K
// different approach directions:
//   1. target parts per hand region from the Oak rules (oak::intents_of): use acts on the
//      part the intent needs (a mug's handle, a knife's handle; a trigger sprayer's index
//      finger on the trigger, weighted up, the rest on the held part); hold / lift-up on the
//      held part; hand-out on a part that leaves the functional one free; receive on the free
//      part (an actuated one as for use: the index finger on the trigger);
//   2. initial hand: palm normal along the approach direction, the hand's thumb axis along
//      the part's principal axis (fingers wrap around it), fingers slightly flexed, backed
//      off along the approach until every hand vertex is outside the object; next to a
//      cutting part (a knife's handle) the roll is fixed: thumb towards the blade, fingers
//      towards the edge side;
//   3. Levenberg-Marquardt over pose (48), shape (10, weakly) and translation (3) of
//      E = w_c sum |anchor - closest point of its target part|^2      (contact, ICP targets)
//        + w_p sum_{v: d(v) < 0} d(v)^2                                (penetration, SDF grid)
//        + w_a sum hinge(angle - limit)^2                              (anatomy limits)
//        + w_r |finger pose - initial flexed pose|^2 + w_s |beta|^2    (regularisers)
//      with the hand layer's analytic Jacobians.
// Each result is an Interaction (provenance synthesised, settings with seed and weights) and
// a report (energies before / after, iterations, time, penetration, contact, success).
// Failures (an optimisation that ends penetrating or out of contact) are reported, not hidden.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include "oakink/geom/sdf.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/oak/object.hpp"

namespace oakink::ink {

struct SynthesisOptions {
  int num_grasps = 4;       // K approach directions
  std::uint64_t seed = 0;   // approach jitter; same seed -> same grasps
  int iterations = 80;      // Levenberg-Marquardt iterations per grasp (upper bound)
  double sdf_pitch_m = 0.002;     // object SDF grid pitch
  double contact_weight = 1.0;    // per anchor residual (m)
  double palm_contact_weight = 0.6;  // palm anchors (regions 15, 16) relative to contact_weight
  double actuator_contact_weight = 3.0;  // anchors on an actuated part (a trigger) relative to contact_weight
  double penetration_weight = 4.0;   // per penetrating hand vertex (m)
  double anatomy_weight = 0.3;       // per hinge residual (rad)
  double pose_prior_weight = 0.004;  // finger axis-angle values towards the initial flex (rad)
  double shape_weight = 0.01;        // betas towards 0
  double max_tilt_deg = 20;          // random tilt of the approach off the part's normal plane
  double contact_depth_m = 0.0;      // anchors aim this far under the surface (a firm grip)
  // Success criteria.
  double max_penetration_mm = 3;     // deepest hand vertex inside the object
  double contact_distance_mm = 5;    // an anchor this close to the surface is in contact
  int min_contact_regions = 4;       // regions in contact (at least one of them the thumb)
  double max_anatomy_excess_deg = 5;
  double min_obstacle_distance_mm = 5;  // with an obstacle (a handover's giver hand)
  bool fingers_through = true;          // use of a loop handle: index and middle through it (GraspTargets)
  double through_weight = 1.0;          // those fingers' middle bones to their points of the opening (m)
  // Candidates ranked by the grasp metrics (issue 18): grasp k is optimised from up to
  // `candidates` starts (approach and tilt drawn anew for each, candidate 0 being the grasp of
  // a single start) and the best is kept: first those passing the checks above and the
  // filter below, then the smallest sum of simulation displacement, intersection volume and
  // penetration depth, each over its OakInk-Shape figure (0.94 cm, 0.62 cm^3, 0.11 cm). The
  // search stops at the first candidate below `good_*`. 1: no ranking, no metrics.
  int candidates = 4;
  // While none of the first `candidates` passes the checks and the filter, further starts are
  // tried, up to `max_candidates` in all (the hard cases get more, the easy ones no more).
  int max_candidates = 12;
  metrics::MetricsOptions ranking = z_up_metrics();  // how candidates are measured
  double filter_max_penetration_cm = 0.5;            // the automatic filter's limits
  double filter_max_displacement_cm = 2.0;
  double good_displacement_cm = 0.5, good_volume_cm3 = 0.8, good_penetration_cm = 0.15;
  // A second pass for the kept start when it is deeper than good_penetration_cm or has more
  // intersection volume than `second_pass_above_cm3`: optimised again from the same start
  // with the penetration weight at `second_pass_penetration_weight`, measured, and the better
  // kept (0: no second pass). In a wall a few mm thick (a mug's) the signed distance stops
  // growing at half the thickness, where its gradient vanishes: a hand pulled 2-3 mm into the
  // wall by its contact targets stays there (the mugs' grasps of stop 34 all did). Weighted
  // up from the start, the hand stays out; but at that weight for every grasp, solid objects
  // are held less (their simulated grip comes from shallow contact; docs/ink.md).
  double second_pass_penetration_weight = 16.0;
  double second_pass_above_cm3 = 0.62;  // OakInk-Shape's mean volume (paper Tab. 3)
  // The metrics of a z-up object frame (gravity -z), as a repository stores them.
  static metrics::MetricsOptions z_up_metrics() {
    metrics::MetricsOptions m;
    m.simulation.gravity = Eigen::Vector3d(0, 0, -9.8);
    return m;
  }
};

// Another posed hand the synthesised one must keep clear of (the giver's hand when the
// receiver of a handover is synthesised): a hinge w (clearance - d(v)) on every hand vertex
// closer than the clearance to the obstacle's surface (BVH closest point), and the approach
// directions are turned away from the obstacle's centre.
struct SynthesisObstacle {
  geom::Mesh mesh;              // \pre non-empty, valid
  double clearance_m = 0.01;    // vertices nearer than this are pushed away
  double weight = 4.0;          // per vertex residual (m)
};

// Energy terms (the weighted squared residual sums of the header comment).
struct SynthesisEnergy {
  double contact = 0, penetration = 0, anatomy = 0, regulariser = 0;
  double total() const { return contact + penetration + anatomy + regulariser; }
};

struct SynthesisReport {
  int index = 0;                        // grasp index 0..K-1
  Eigen::Vector3d approach = Eigen::Vector3d::Zero();  // unit, from hand towards the object
  int iterations = 0;                   // LM iterations run
  SynthesisEnergy before, after;
  double time_ms = 0;                   // this grasp, initialisation included
  double penetration_depth_mm = 0;      // deepest hand vertex inside (SDF grid), >= 0
  double mean_target_distance_mm = 0;   // anchors to their target parts, mean
  std::vector<int> contact_regions;     // regions with an anchor within contact_distance_mm of the surface
  double max_anatomy_excess_deg = 0;
  double obstacle_distance_mm = -1;     // closest hand vertex to the obstacle; -1 without one
  std::vector<int> fingers_through;     // fingers (0 thumb .. 4 little) whose bones cross the part's opening
  int candidate = 0;                    // the start that was kept
  int candidates_tried = 1;
  bool second_pass = false;             // the kept grasp is the second pass's (penetration weighted up)
  // Metrics of the kept candidate (options.ranking), when candidates were ranked.
  std::optional<metrics::GraspMetrics> metrics;
  bool success = false;
  std::string failure;                  // why not, one sentence; empty on success
};

struct SynthesisResult {
  Interaction interaction;
  SynthesisReport report;
};

// Which object part each hand region (0..16) targets for an intent, from the Oak rules; hold
// and lift-up take the handle instead of a held part wider than a hand closes around (11 cm
// across its axis, a teapot's body).
// Throws InvalidInputError when the object lacks the part the intent needs (or has no parts).
// Use of the one handle of an object when it is a loop (a mug's: oak::part_aperture finds its
// opening; not scissors' two) puts the
// index and middle fingers through it, as people drink from a mug: their middle and distal
// segments target the part's inner face (the side facing the opening) instead of the whole
// part, the hand starts with those fingers level with the opening, and a grasp whose two
// fingers do not both cross it is not a success.
struct GraspTargets {
  std::string primary_part;               // the part the intent acts on
  std::array<int, 17> region_part{};      // object part index per hand region
  std::array<bool, 17> region_through{};  // the region targets its part's inner face (the opening)
  std::vector<int> through_fingers;       // fingers (1 index, 2 middle) that must pass through
};
GraspTargets grasp_targets(const oak::Object& object, Intent intent, bool fingers_through = true);

// Holds the object's SDF grid and per-part closest-point structures; reusable for any intent.
class GraspSynthesizer {
 public:
  // \pre object mesh non-empty, closed; layer a right or left hand with 32 anchors and
  // >= 10 shape components. Throws InvalidInputError otherwise.
  GraspSynthesizer(const hand::HandLayer& layer, const oak::Object& object, const SynthesisOptions& options = {});
  ~GraspSynthesizer();
  GraspSynthesizer(const GraspSynthesizer&) = delete;
  GraspSynthesizer& operator=(const GraspSynthesizer&) = delete;

  // K grasps for `intent` (options.num_grasps, seeded by options.seed).
  std::vector<SynthesisResult> synthesise(Intent intent) const;
  // Same, keeping clear of `obstacle` (null: none).
  std::vector<SynthesisResult> synthesise(Intent intent, const SynthesisObstacle* obstacle) const;
  // Grasp k (0..num_grasps-1) alone: the same result as synthesise(intent, obstacle)[k].
  SynthesisResult synthesise_one(Intent intent, int k, const SynthesisObstacle* obstacle = nullptr) const;
  // Same, from a parsed intent name; throws InvalidInputError for an unknown one.
  std::vector<SynthesisResult> synthesise(const std::string& intent) const;
  // Step 3 alone from a given hand (e.g. a generated grasp, a rough annotation): the same
  // energy and checks, the finger prior towards the start's own pose instead of the flex, no
  // candidates; the result's id and provenance are the synthesiser's (the caller renames).
  // \pre start on the layer's side, finite
  SynthesisResult refine(Intent intent, const HandParams& start, const SynthesisObstacle* obstacle = nullptr) const;

  const geom::SdfGrid& sdf() const;
  const SynthesisOptions& options() const { return options_; }

 private:
  // One start of grasp k (candidate c), optimised and checked; no ranking.
  // start: optimised from that hand instead (refine).
  // penetration_weight: eq. 6's weight in this pass (0: the options').
  SynthesisResult optimise(Intent intent, int k, int candidate, const SynthesisObstacle* obstacle,
                           const HandParams* start = nullptr, double penetration_weight = 0) const;
  const metrics::GraspEvaluator& evaluator() const;
  struct Impl;
  const hand::HandLayer& layer_;
  const oak::Object& object_;
  SynthesisOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::ink
