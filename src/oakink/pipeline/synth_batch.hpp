#pragma once
// Grasp synthesis over a repository (issue 5): intent-oriented source grasps for the objects
// of a category, stored as interactions (provenance synthesised) with their contact and
// metrics; hand-out / receive grasps are synthesised together as handover pairs (the
// receiver's hand keeps clear of the giver's). Resumable: grasp ids are deterministic
// ("synth/<object>/<intent>/<seed>-<k>") and ones already stored are skipped.
#include <cstdint>
#include <string>
#include <vector>

#include "oakink/ink/synthesis.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::pipeline {

// The reviewer of the grasps the synthesis itself rejected (its criteria failed).
inline constexpr const char* kSynthesisReviewer = "oakink-synth";

struct SynthBatchOptions {
  std::string category;                 // required (name or alias)
  std::vector<std::string> object_ids;  // empty: every object of the category
  std::vector<std::string> intents;     // empty: the five intents (each the object supports)
  int per_object = 4;                   // grasps (or handover pairs) per object and intent
  std::uint64_t seed = 0;
  std::string model = "open";           // hand model spec (hand::model_from_spec)
  bool compute_metrics = true;          // store contact + metrics of every new grasp
  bool progress = true;                 // progress bar on stderr
  ink::SynthesisOptions synthesis;      // num_grasps and seed are set from the fields above
  // Handovers: the receiver's hand (the giver's is the model's right hand). Right by default:
  // two people facing each other, both taking the object with their right hand.
  hand::Side receiver_side = hand::Side::Right;
  ink::SynthesisObstacle receiver_clearance;  // clearance_m / weight of the giver-hand term (mesh ignored)
  int threads = 0;                      // metrics threads (0: all cores)
};

struct SynthBatchReport {
  int objects = 0;
  int requested = 0;         // grasps asked for (all objects x intents x per_object)
  int stored = 0;            // new interactions written
  int succeeded = 0;         // of the stored ones, those passing the synthesis criteria
  int failed = 0;            // stored too, review "rejected" with the reason as comment
  int skipped_existing = 0;  // already in the repository
  int handover_pairs = 0;    // new pairs
  double seconds = 0;
  double prepare_seconds = 0;         // GraspSynthesizer construction (SDF grid, part BVHs), summed
  double synthesis_ms = 0;            // per-grasp synthesis time (SynthesisReport::time_ms), summed
  int synthesised = 0;                // grasps optimised (stored or not)
  int measured_by_synthesis = 0;      // stored with the metrics their ranking computed
  double contact_seconds = 0;         // paper contact maps of those, summed
  std::vector<std::string> ids;       // new interaction ids, in order
  std::vector<std::string> failures;  // "<id>: <reason>" per failed grasp
  std::vector<std::string> skipped_intents;  // "<object>: <intent>: <why>" (intent not supported)
  MetricsBatchReport metrics;                // the metrics pass over the new grasps
  std::string summary() const;
};

// "synth/<object>/<intent>/<seed>-<k>" (seed in decimal).
std::string synth_interaction_id(const std::string& object_id, ink::Intent intent, std::uint64_t seed, int k);

// \pre repo writable. Throws InvalidInputError for an unknown category / object / intent.
SynthBatchReport synthesise_into(repo::Repository& repo, const SynthBatchOptions& options);

}  // namespace oakink::pipeline
