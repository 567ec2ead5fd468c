#pragma once
// Grasp quality over a repository (issue 5, `oakink ink metrics`): for each interaction, the
// contact (paper definition, stored in the contacts table) and the metrics of the metrics
// module (stored as the interaction's quality), one GraspEvaluator per object, both cores,
// a progress bar. Resumable: interactions that already have metrics are skipped unless
// recompute is set.
#include <memory>
#include <string>
#include <vector>

#include "oakink/hand/layer.hpp"
#include "oakink/ink/posed_hand.hpp"

#include "oakink/ink/contact.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::pipeline {

// metrics::MetricsOptions with gravity (0, 0, -9.8) m/s^2.
metrics::MetricsOptions repository_metrics_options();

struct MetricsBatchOptions {
  std::vector<std::string> ids;  // empty: every interaction of the repository
  bool recompute = false;        // false: skip interactions with stored metrics
  int threads = 0;               // 0: all cores
  bool progress = true;
  std::string model = "open";    // hand model spec (hand::model_from_spec); left hands mirror it
  // The metrics module's defaults except gravity: repository objects are z-up (README, "Units
  // and frames"), so the object falls along -z; the reference scripts' +y holds for their
  // camera-like frame only (metrics::SimulationOptions).
  metrics::MetricsOptions metrics = repository_metrics_options();
};

struct MetricsBatchReport {
  int computed = 0, skipped = 0;
  double seconds = 0;
  int objects = 0;                 // objects whose interactions were measured
  double preprocess_seconds = 0;   // GraspEvaluator construction (per object), summed
  double evaluate_seconds = 0;     // metrics of the hands (wall, all threads), summed
  double contact_seconds = 0;      // paper contact maps, summed
  std::string summary() const;
};

// Names and units of the stored metrics: penetration_depth (cm), intersection_volume (cm3),
// sim_displacement (cm), in_contact (1/0), min_distance (cm), sim_rotation (deg).
ink::QualityMetrics to_quality(const metrics::GraspMetrics& m);

// The QualityMetrics::method string: tool, version, hand model and the metric settings.
std::string metrics_method(const metrics::MetricsOptions& options, const std::string& model);

// Stores an interaction's measurement in `tx`: its paper contact map and its metrics, with
// the time (`now`, repo::utc_now) and `method` (metrics_method).
void store_measurement(repo::Transaction& tx, const std::string& interaction_id, const ink::ContactMap& contact,
                       const metrics::GraspMetrics& m, const std::string& method, const std::string& now);

// \pre repo writable. Throws ConsistencyError for an unknown id.
MetricsBatchReport compute_metrics(repo::Repository& repo, const MetricsBatchOptions& options);

}  // namespace oakink::pipeline
