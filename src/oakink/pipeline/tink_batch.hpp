#pragma once
// Tink over a repository (issue 6): per-category shape models and the batch transfer of every
// source grasp of a category to every other object of it, stored as transferred interactions
// with their mapped contact, contact and metrics, an automatic physical filter and review
// votes. Resumable: a pair's result is committed on its own with a deterministic id, so a
// killed run loses only the pairs in flight and a rerun gives identical results.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "oakink/ink/posed_hand.hpp"
#include "oakink/learn/deepsdf.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/render/camera.hpp"
#include "oakink/render/image.hpp"
#include "oakink/repo/review.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/tink/transfer.hpp"

namespace oakink::pipeline {

// <repo>/models/<category>.deepsdf (and .ckpt while training).
std::string category_model_path(const repo::Repository& repo, const std::string& category);

struct TrainCategoryOptions {
  std::string category;            // required
  learn::DecoderOptions decoder;   // network size
  learn::TrainOptions train;       // steps etc.; checkpoint path is set to the model's .ckpt
  int samples_per_shape = 100000;  // SDF samples per object
  bool progress = true;
};

struct TrainCategoryReport {
  int shapes = 0;
  bool already_trained = false;  // the model file existed; nothing was done
  learn::TrainReport train;
  double seconds = 0;
  std::string model_path;
  std::string summary() const;
};

// Trains (or resumes training) the category's auto-decoder on all its objects; a finished
// model file is kept and reused. \pre repo writable
TrainCategoryReport train_category(repo::Repository& repo, const TrainCategoryOptions& options);

// The automatic filter: a transferred grasp fails when it penetrates too deep, the object
// falls in the simulation, or the hand lost contact.
struct FilterOptions {
  double max_penetration_cm = 0.5;
  double max_sim_displacement_cm = 2.0;
  bool require_contact = true;
};
// Empty when `quality` passes, else the reason (one sentence).
std::string filter_failure(const ink::QualityMetrics& quality, const FilterOptions& options = {});
// Every criterion `quality` fails, as short keys in this order: "metrics missing", "no contact",
// "penetration", "displacement" (empty when it passes). For the failure breakdown of a report.
std::vector<std::string> filter_failed_criteria(const ink::QualityMetrics& quality, const FilterOptions& options = {});

// The filter on one stored result with metrics: when it fails and the result is still pending,
// a reject vote of "oakink-filter" (kFilterReviewer) with the reason and the rejected review,
// in one transaction. Returns the reason ("" when it passes). Throws ConsistencyError for an
// unknown id or one without metrics.
std::string apply_filter(repo::Repository& repo, const std::string& interaction_id, const FilterOptions& options = {});

struct TinkRunOptions {
  std::string category;                 // required
  std::vector<std::string> sources;     // interaction ids; empty: every non-transferred one of the category
  std::vector<std::string> targets;     // object ids; empty: every other object of the category
  tink::TransferOptions transfer;       // path cache defaults to <repo>/cache
  FilterOptions filter;
  int threads = 2;                      // worker threads (pairs in parallel)
  std::string model = "open";           // hand model spec
  bool progress = true;
  std::size_t max_pairs = 0;            // 0: all
  // Only these (source object, target object) pairs of the sources x targets; empty: all. A
  // pair's grasps share one interpolation path and run together (a cluster shard's unit).
  std::vector<std::pair<std::string, std::string>> object_pairs;
  metrics::MetricsOptions metrics = repository_metrics_options();  // of the new results (compute_metrics)
  learn::FitOptions fit;                // codes of target objects the model was not trained on
  // Called after each pair's result is committed (under the store lock) with its id;
  // returning false stops the run there as a kill would: the pairs in flight are dropped and
  // neither metrics nor filter run (a rerun completes them). Test seam.
  std::function<bool(const std::string& id)> on_pair_done;
};

struct TinkRunReport {
  int pairs_total = 0, pairs_done = 0, pairs_skipped = 0, pairs_failed = 0;
  int passed_filter = 0, failed_filter = 0;  // over every stored result of the run's pairs
  int metrics_computed = 0;                   // results measured by this run
  int codes_fitted = 0;                       // latent codes fitted (objects not in the model)
  bool stopped = false;                       // on_pair_done asked to stop
  double seconds = 0, mean_pair_seconds = 0;  // mean over the pairs done in this run
  std::vector<std::string> ids;               // new interaction ids
  std::vector<std::string> failures;          // "<source> -> <target>: <reason>"
  std::string summary() const;
};

// \pre the category's model is trained (train_category), repo writable
TinkRunReport run_tink(repo::Repository& repo, const TinkRunOptions& options);

// The deterministic id of the transfer of `source_interaction` to `target_object`.
std::string tink_interaction_id(const std::string& source_interaction, const std::string& target_object);

// The category's model (category_model_path). Throws ConsistencyError when it is not trained.
learn::DeepSdf load_category_model(const repo::Repository& repo, const std::string& category);

// The latent code of an object: its trained code, else one fitted earlier (repo info
// "tink.code.<object>", valid for the model's fingerprint), else fitted now (learn::sample_sdf
// in the model's normalisation + DeepSdf::fit_code) and, when the repository is writable,
// stored there. `fitted` is set when a fit ran.
std::vector<float> latent_code(repo::Repository& repo, const learn::DeepSdf& model, const std::string& object_id,
                               const learn::FitOptions& fit = {}, bool* fitted = nullptr);

// ------------------------------------------------------------------ review
// The votes and their consensus rule are the store's (repo/review.hpp).

// Transferred interactions still pending review (all, or of one category), in insertion order.
std::vector<ink::Interaction> pending_transfers(const repo::Repository& repo, const std::string& category = {});

// ------------------------------------------------------------------ pictures
// One view of an interaction's hand on its object, the object coloured by its stored contact
// (computed when none is stored), with a title; framed on `frame` when given, else on the scene.
render::Image grasp_picture(const repo::Repository& repo, const ink::HandLayers& layers, const ink::Interaction& x,
                            int size_px, const std::string& title, const render::Sphere* frame = nullptr);
// Source grasp beside the transferred grasp (review picture). \pre x transferred
render::Image review_picture(const repo::Repository& repo, const ink::HandLayers& layers, const ink::Interaction& x,
                             int size_px = 320);
// Source grasp | `shapes` shapes of the interpolation path, each coloured by the source
// contact mapped onto it | target grasp (`oakink tink render`). The path comes from the
// cache (<repo>/cache) or is decoded.
render::Image transfer_picture(repo::Repository& repo, const ink::HandLayers& layers, const ink::Interaction& x,
                               int size_px = 320, int shapes = 3);

}  // namespace oakink::pipeline
