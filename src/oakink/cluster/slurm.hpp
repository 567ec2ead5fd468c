#pragma once
// The sharded stages on a Slurm cluster (issue 19): per stage a job array (one task per
// shard: `oakink shard run`) and a merge job (`oakink shard merge`, then the next stage's
// `oakink shard plan`), chained with --dependency=afterok. Everything lives under
// <repo>/cluster/: plans and shards (<stage>/plan.json, <stage>/shard-<i>/), the sbatch
// scripts (scripts/), the jobs' logs (logs/) and the submission record (jobs.json). The
// repository's folder must be on a file system every node sees (docs/cluster.md).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace oakink::cluster {

struct SlurmOptions {
  std::string repo_dir;                                         // required; its oak stage done
  std::vector<std::string> stages{"ink", "tink", "metrics"};    // "tink" = tink-train, then tink
  int shards = 4;                                               // array tasks per stage
  std::string partition;                                        // "": the cluster's default
  std::string time;                                             // per task, HH:MM:SS; "": the default
  int cpus_per_task = 2;                                        // also the shard's --threads
  std::string oakink;    // the program the jobs run; "": this program (/proc/self/exe)
  bool dry_run = false;  // write and print the scripts, submit nothing
  bool resume = false;   // submit again what did not finish (shards not finished, merges not done)
  std::string sbatch = "sbatch";  // the submitting program
};

struct SlurmJob {
  std::string stage;   // a shard stage
  std::string kind;    // "array" or "merge"
  std::string script;  // path of the sbatch script
  std::string job_id;  // "" in a dry run
  std::string array;   // the array's task indexes ("0-3", "1,3"); "" for merge jobs
  std::string depends_on;  // job id it waits for (afterok), or ""
};

struct SubmitReport {
  std::vector<SlurmJob> jobs;
  std::vector<std::string> skipped;  // "<stage>: merged already"
  std::string scripts;               // every script's text, in order (what --dry-run prints)
  std::string summary() const;
};

// The stages given, with "tink" expanded to "tink-train", "tink", in the shard stages' order.
// InvalidInputError for an unknown name.
std::vector<std::string> expand_slurm_stages(const std::vector<std::string>& stages);

// Plans the first stage, writes the scripts and (unless dry_run) submits them with sbatch
// --parsable. Throws ConsistencyError when an earlier submission is still unfinished (use
// resume) and IOError when sbatch fails (its message quoted); jobs submitted before the
// failure are named in the message.
SubmitReport slurm_submit(const SlurmOptions& options);

struct SlurmStageStatus {
  std::string stage;
  std::string plan_id;  // "" before it is planned
  int shards = 0, finished = 0, merged = 0;
  std::vector<std::string> jobs;  // "<kind> <id>: <state counts>"
};
struct SlurmStatus {
  std::vector<SlurmStageStatus> stages;
  bool done = false;    // every submitted stage merged
  bool failed = false;  // a job of the submission ended FAILED, CANCELLED, TIMEOUT, ...
  std::string text() const;
  nlohmann::json to_json() const;
};

// The submission's jobs from squeue (and sacct, or scontrol where accounting is off) and the
// shards' progress read from their folders and the repository.
SlurmStatus slurm_status(const std::string& repo_dir);

}  // namespace oakink::cluster
