#pragma once
// The batch stages of `oakink build-repo` split into shards (issue 19): a plan divides a
// stage's work into N shards, each shard runs into its own small repository (reading the main
// one read-only), and a merge brings finished shards back into the main repository in one
// transaction. The shards run the very calls run_build makes (pipeline::ink_stage_calls and
// the others), so a merged stage equals the single-machine stage interaction by interaction:
// same ids, same hand parameters and metrics (docs/cluster.md).
//
// Stages and their units of work (each unit runs whole in one shard):
//   ink         one (object, intent) synthesis call        cost: grasps asked for (pairs x2)
//   tink-train  one category's shape model                  cost: objects x training steps
//   tink        one (source object, target object) pair     cost: the source grasps sent along it
//               with every source grasp sent along it (they share the interpolation path)
//   metrics     one object's interactions without metrics   cost: interactions + 1 (preparation)
// Units go to shards by longest-processing-time-first (deterministic: ties by unit key).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "oakink/pipeline/build_repo.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::cluster {

// "ink", "tink-train", "tink", "metrics", in the order they run.
const std::vector<std::string>& shard_stages();
// The build stage a sharded stage completes: ink -> ink, tink -> tink (after tink-train),
// metrics -> quality; "" for tink-train.
std::string build_stage_of(const std::string& shard_stage);

struct ShardUnit {
  std::string key;        // unique in the plan: "<object>/<intent>", "<category>", "<src>-><tgt>", "<object>"
  double cost = 1;        // expected, relative
  int shard = 0;          // the shard it runs in
  nlohmann::json work;    // what the shard needs: the unit's object / category / interaction ids
};

struct ShardPlan {
  std::string id;          // fingerprint of the plan's content (stage, units, repository, options)
  std::string stage;
  int shards = 0;
  std::string repo_dir;    // the main repository (absolute)
  std::string repo_id;     // its identity (info "repository.id")
  std::string inputs;      // fingerprint of what the stage reads there; the merge checks it again
  int schema_version = 0;
  pipeline::BuildOptions options;  // the build's recorded options (pipeline::recorded_build_options)
  std::vector<ShardUnit> units;
  std::string created_at;
  double shard_cost(int shard) const;
  std::vector<const ShardUnit*> units_of(int shard) const;
  std::string summary() const;  // one line: stage, units, shards, cost balance
};

nlohmann::json to_json(const ShardPlan& plan);
// InvalidInputError naming the field when malformed; ConsistencyError when its id does not
// match its content (an edited plan).
ShardPlan plan_from_json(const nlohmann::json& j);
void write_plan(const ShardPlan& plan, const std::string& path);  // atomically (temporary + rename)
ShardPlan read_plan(const std::string& path);

// The repository's identity: info "repository.id" (random, 128 bits in hex), written on the
// first call when the repository is writable. ConsistencyError when absent and read-only.
std::string repository_id(repo::Repository& repo);

// Plans the stage over the repository's current state (opened writable only to give it an
// identity). Throws ConsistencyError when the stage cannot run yet (no build options recorded,
// tink before the models are trained) and InvalidInputError for an unknown stage or shards < 1.
ShardPlan make_plan(const std::string& repo_dir, const std::string& stage, int shards);

struct ShardRunOptions {
  int threads = 2;       // the batch functions' worker threads
  bool progress = true;  // progress on stderr
  // Test seam: called after each unit with its key; throwing simulates a killed task.
  std::function<void(const std::string& key)> after_unit;
};

struct ShardRunReport {
  int units = 0, units_done = 0;
  int objects_copied = 0, interactions_copied = 0;
  int interactions_written = 0;  // new or completed in the shard by this run
  double seconds = 0;
  nlohmann::json counts = nlohmann::json::object();  // the stage's counts, summed over the units
  std::string summary() const;
};

// Runs shard `index` of the plan into out_dir (created; a shard of the same plan and index
// there is resumed: finished work is skipped). The main repository is opened read-only.
// Throws ConsistencyError when out_dir holds another repository or another shard, or the main
// repository no longer matches the plan.
ShardRunReport run_shard(const ShardPlan& plan, int index, const std::string& out_dir, const ShardRunOptions& options = {});

struct MergeReport {
  int shards = 0, shards_merged = 0, shards_already_merged = 0;
  int interactions_added = 0, interactions_completed = 0, handover_pairs_added = 0;
  int models_added = 0, infos_added = 0;
  std::vector<std::string> stages_completed;  // plans whose every shard is merged now
  std::vector<std::string> build_stages_recorded;  // "build.stage.*" written for them
  double seconds = 0;
  std::string summary() const;
};

// Merges finished shards into the main repository: every shard's new interactions (with
// quality, review, contact, mapped contact and votes), handover pairs, fitted latent codes and
// trained models, in one transaction (model files are renamed into place after it commits).
// Merging a shard again changes nothing. When the last shard of a plan is merged, the build
// stage it completes is recorded, so `oakink build-repo` with the same options skips it.
// Throws ConsistencyError, before writing anything, for a shard that is not finished, belongs
// to another repository or to another state of it, or two shards of different plans of one
// stage; holds the build lock of the main repository while it runs.
MergeReport merge_shards(const std::string& repo_dir, const std::vector<std::string>& shard_dirs);

// The shard's state as recorded in its folder, for status reports: "absent", "unfinished"
// (started; running now, or stopped before its end) or "finished".
struct ShardState {
  std::string dir, state;
  std::string plan_id;
  int index = -1;
  nlohmann::json counts;
};
ShardState shard_state(const std::string& shard_dir);

// Do two repositories hold the same interactions? Compares ids, objects, intents, hand side and
// parameters (bit for bit), object poses, metrics (bit for bit), review status and handover
// pairs; provenance timings and dates are not compared. Returns one line per difference (at
// most `max_lines`), empty when they agree.
std::vector<std::string> compare_repositories(const repo::Repository& a, const repo::Repository& b,
                                              std::size_t max_lines = 20);

}  // namespace oakink::cluster
