#pragma once
// The evaluation of a trained generator on a repository (`oakink gen eval`, the paper's
// Table 6 protocol, GENERATION.md section 4): on every object of the model's category (every
// object when the model was trained on all categories) in the chosen splits (md5 law, gen/dataset.hpp; held-out by default: test), K grasps sampled per
// object (per intent for IntGen), each measured as the repository measures its own grasps
// (metrics::GraspEvaluator with repository_metrics_options: z-up gravity, OakInk's pybullet
// settings): penetration depth (cm), solid intersection volume (cm^3), simulation
// displacement mean and std (cm), contact ratio; diversity as metrics::grasp_diversity
// (k-means over the 21 keypoints, entropy and mean distance to the centre, cm) with
// min(20, #grasps / 2) clusters. Beside them: the same metrics of the repository's own grasps
// on those objects (right hands, not rejected, receive and generated ones left out: the training data's rule),
// and the paper's rows (typed in from its Table 6 and Table 3, labelled as the paper's; they
// are on OakInk-Shape's 183 test objects with MANO, not on this repository).
// IntGen adds the Oak intent rule's check: the fraction of grasps whose hand comes within
// 5 mm of a vertex of the part the intent acts on (oak::intents_of), for the repository's
// grasps too (each with its own intent), which calibrates the check.
// HoverGen samples receivers for the givers of the repository's handover pairs on those objects
// (handover_dataset_inputs: stored pairs and pairs formed from transfers; objects without a
// pair are left out), K per giver for up to kHoverGenGiversPerObject givers per object, each
// receiver measured on the object alone (as the paper measures its HoverGen row) and checked
// against its giver (ink::check_hands_apart, 5 mm clearance); the repository row holds those
// pairs' own receivers, measured the same way.
// Units: as named in every field.
#include <string>
#include <vector>

#include "oakink/gen/dataset.hpp"
#include "oakink/gen/model_dir.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/render/image.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::pipeline {

constexpr int kHoverGenGiversPerObject = 3;

struct GenEvalOptions {
  std::vector<gen::Split> splits{gen::Split::Test};  // objects of these splits (held-out: val and test)
  int samples_per_object = 5;
  std::uint64_t seed = 0;           // sample k of object o uses seed + 1000 o + k... (see gen_eval.cpp)
  int num_points = 2048;            // surface samples per object (the OakInk-Shape test protocol)
  bool simulate = true;
  int threads = 0;                  // metrics threads (0: all cores)
  std::vector<int> intents;         // IntGen: intents to evaluate (0 use ...); empty: those of the category's grasps
  int picture_objects = 6;          // objects in the picture grid (0: no picture)
  bool progress = true;             // a line every few seconds on stderr
  // Test-time fit (not in the references): > 0 adds, for every generated row, a row of the
  // same grasps refined by ink::GraspSynthesizer::refine (the synthesis energy towards the Oak
  // targets of the intent, this many Levenberg-Marquardt iterations at most; GraspGen's as
  // hold, HoverGen's as receive, kept clear of the giver). 0: none.
  int fit_iterations = 0;
};

struct GenEvalRow {
  std::string label;        // e.g. "generated (IntGen, use)", "repository grasps", "paper Table 6: GrabNet"
  std::string kind;         // "generated", "generated+fit", "repository", "paper"
  int grasps = 0;
  double penetration_depth_cm = 0, intersection_volume_cm3 = 0;
  double sim_displacement_cm_mean = 0, sim_displacement_cm_std = 0;
  double contact_ratio = -1;          // -1: not reported (paper rows)
  double diversity_entropy = -1;      // -1: not computed
  double diversity_cluster_size_cm = -1;
  double intent_part_ratio = -1;      // IntGen evaluations: grasps touching their intent's part; -1 otherwise
  double hands_apart_ratio = -1;      // HoverGen evaluations: receivers clear of their giver (5 mm); -1 otherwise
};

struct GenEvalReport {
  gen::ModelInfo model;
  std::string split;                  // "test", "val+test", ...
  std::vector<std::string> objects;   // evaluated object ids
  std::vector<GenEvalRow> rows;
  double seconds = 0;
  std::string markdown() const;       // the table, units in the header
  std::string json() const;           // the rows and objects as JSON text
};

// \pre the model's category has objects in the split (else InvalidInputError naming the
// split's objects count and the category); the layer is the model's hand.
// picture: when not null and picture_objects > 0, a grid (one row per object: generated
// grasps, then a repository grasp when there is one, two views each).
GenEvalReport evaluate_generator(const gen::GenModel& model, const repo::Repository& repo, const hand::HandLayer& layer,
                                 const GenEvalOptions& options = {}, render::Image* picture = nullptr);

}  // namespace oakink::pipeline
