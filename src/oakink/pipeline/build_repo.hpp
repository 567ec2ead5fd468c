#pragma once
// `oakink build-repo` (issue 7): an OakInk-style knowledge repository built end to end the
// way the paper built OakInk, on the embedded default (open hand + procedural library):
//   oak      the object library (categories x objects, parts and phrases; repo::import_procedural)
//            and, with objects_from, a user's folder of scans (list_scans / add_scan: parts from
//            their sidecars or by label transfer, for which the category's model trains here)
//   ink      intent-oriented source grasps on each category's source object (its first
//            object) and on each scan, all five intents, handover pairs included (synthesise_into)
//   tink     per-category shape models (train_category) and the transfer of every grasp of the
//            source object to every other object of the category, scans included (run_tink,
//            which also measures and filters)
//   quality  metrics of every interaction still without them (compute_metrics) and the
//            automatic filter's counts
//   gen      GraspGen trained on the accepted grasps of every category, evaluated on the
//            held-out objects (gen_build.hpp); skipped when gen_epochs resolves to 0 (--quick)
//   report   <repo>/report/index.html + README.md + images (write_report)
// Each stage records its completion in the repository info ("build.stage.<name>": JSON with
// counts, seconds, finished_at and the fingerprint of the options it ran with) and is skipped
// when recorded with the same fingerprint; inside a stage the batch functions skip finished
// work, so an interrupted build resumes where it stopped and ends with the same result.
// A build holds an exclusive lock (flock on <repo>/build.lock) for its whole run.
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/pipeline/tink_batch.hpp"

namespace oakink::repo {
class Repository;
}

namespace oakink::pipeline {

enum class BuildSize { Quick, Default, Full };
std::string build_size_name(BuildSize size);  // "quick", "default", "full"

// The stages, in order: oak, ink, tink, quality, gen, report.
const std::vector<std::string>& build_stages();

struct BuildOptions {
  std::string repo_dir;                 // required; created when absent or empty
  BuildSize size = BuildSize::Default;  // the preset the zero / empty fields below come from
  std::vector<std::string> categories;  // empty: the preset's
  int objects_per_category = 0;         // >= 2 (one source, the rest targets); 0: preset
  int grasps_per_intent = 0;            // source grasps (or handover pairs) per intent; 0: preset
  std::vector<std::string> intents;     // empty: all five ("hand-out" brings "receive": handover pairs)
  double synthesis_pitch_mm = 0;        // object SDF grid pitch of the synthesis; 0: its default (2 mm)
  int deepsdf_steps = 0;                // training steps per category; 0: preset
  int deepsdf_width = 0, deepsdf_depth = 0, deepsdf_code = 0;  // network; 0: preset
  int sdf_samples = 0;                                         // SDF samples per object; 0: preset
  int path_count = 0, path_resolution = 0;                     // Tink interpolation path; 0: preset
  std::uint64_t seed = 0;                                      // library and synthesis seed
  std::string model = "open";                                  // hand model spec
  // A folder of scans (.obj / .ply, metres) to build on beside the library (list_scans); its
  // categories are the build's when `categories` is empty. object_categories maps a file stem
  // to its category for scans without a sidecar; label_sources: labelled objects voting.
  std::string objects_from;
  std::map<std::string, std::string> object_categories;
  int label_sources = 5;
  // The gen stage: GraspGen's training epochs (-1: the preset's, quick 0 = no generator,
  // default 30, full 150; 0: none), batch and surface points per object.
  int gen_epochs = -1;
  int gen_batch = 32, gen_points = 2048;
  int threads = 2;
  bool progress = true;                   // progress bars of the stages on stderr
  std::vector<std::string> force_stages;  // rerun these even when recorded (and the ones after)
  std::string last_stage;                 // stop after this stage ("oak" ... "report"); "": all
  // Stage lines ("[2/6] ink: ..."), one per start and end of a stage; default: none.
  std::function<void(const std::string&)> log;
  // Test seam: called after each unit of work of a stage (a category of oak / ink / tink, a
  // transferred pair of tink) with the stage name; throwing simulates an interruption.
  std::function<void(const std::string& stage)> after_step;
};

// The options with every preset default filled in, as recorded in the stage fingerprints.
BuildOptions resolve_build_options(const BuildOptions& options);

// The resolved options a build recorded in its repository (info "build.options", written when
// the build starts), as JSON and back: what `oakink shard plan` and `oakink slurm submit` build
// with. Fields that do not change the result (threads, progress, log, seams) are not recorded.
nlohmann::json build_options_json(const BuildOptions& resolved);
BuildOptions build_options_from_json(const nlohmann::json& j);  // InvalidInputError when malformed
inline constexpr const char* kBuildOptionsKey = "build.options";
// The recorded options; ConsistencyError naming the command to run when there are none.
BuildOptions recorded_build_options(const repo::Repository& repo);

// ------------------------------------------------------------------ the stages' work
// What the stages run, unit by unit, so that another runner (the cluster module's shards)
// runs exactly the calls run_build makes. \pre options resolved (resolve_build_options)

// "proc-<slug>-s<seed>-<index>": the library's object ids; index 0 is the category's source.
std::string library_object_id(const std::string& category, std::uint64_t seed, int index);
// The build's categories (canonical names) and ink intents (use, hold, lift-up, hand-out).
std::vector<std::string> build_categories(const BuildOptions& options, const repo::Repository& repo);
std::vector<std::string> build_intents(const BuildOptions& options);
// ink: one synthesis call per (category, object, intent): the category's source object and
// its scans, each intent with its own seed (seed + the intent's index in use, hold, lift-up,
// hand-out). `threads` and `progress` come from the options.
std::vector<SynthBatchOptions> ink_stage_calls(const BuildOptions& options, const repo::Repository& repo);
// tink: the category model's training (also the oak stage's, for label transfer) and the
// transfer run of a category's source grasps (every non-transferred interaction of its source
// object) to every other object; `sources` empty when the category has none.
TrainCategoryOptions train_stage_options(const BuildOptions& options, const std::string& category);
TinkRunOptions tink_stage_options(const BuildOptions& options, const repo::Repository& repo, const std::string& category);
// quality: the metrics of every interaction still without them.
MetricsBatchOptions quality_stage_options(const BuildOptions& options);
// The fingerprint a stage's record carries for these options (it chains the earlier stages').
std::string stage_fingerprint(const BuildOptions& options, const repo::Repository& repo, const std::string& stage);
// Records the stage as run_build does (info "build.stage.<name>"): a later build with the same
// options skips it.
void record_stage(repo::Repository& repo, const BuildOptions& options, const std::string& stage,
                  const nlohmann::json& counts, double seconds);
// The counts of the quality stage's record (filter pass counts over the repository).
nlohmann::json quality_stage_counts(const repo::Repository& repo, const MetricsBatchReport& metrics);

struct StageResult {
  std::string name;
  bool skipped = false;  // recorded with the same fingerprint: nothing done
  double seconds = 0;    // of this run (the record's when skipped)
  nlohmann::json counts = nlohmann::json::object();
  std::string fingerprint;
};

struct BuildReport {
  std::string repo_dir;
  std::vector<StageResult> stages;
  std::string report_html;  // <repo>/report/index.html
  double seconds = 0;
  std::string summary() const;
};

// Runs the stages in order. Throws ConsistencyError for a foreign folder or a corrupt
// database (nothing in it is touched) and when another build holds the lock ("another build
// is running on <dir> (pid N)"); InvalidInputError for bad options.
BuildReport run_build(const BuildOptions& options);

// An exclusive advisory lock on <dir>/build.lock holding the owner's pid, released on
// destruction. Throws ConsistencyError naming the holder's pid when it is held.
class BuildLock {
 public:
  explicit BuildLock(const std::string& dir);
  BuildLock(const BuildLock&) = delete;
  BuildLock& operator=(const BuildLock&) = delete;
  ~BuildLock();

 private:
  int fd_ = -1;
};

}  // namespace oakink::pipeline
