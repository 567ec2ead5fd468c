#include "oakink/pipeline/build_repo.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/oak/taxonomy.hpp"
#include "oakink/pipeline/gen_build.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/pipeline/report.hpp"
#include "oakink/pipeline/scans.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/pipeline/tink_batch.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::pipeline {

std::string build_size_name(BuildSize size) {
  switch (size) {
    case BuildSize::Quick:
      return "quick";
    case BuildSize::Full:
      return "full";
    default:
      return "default";
  }
}

const std::vector<std::string>& build_stages() {
  static const std::vector<std::string> s{"oak", "ink", "tink", "quality", "gen", "report"};
  return s;
}

BuildOptions resolve_build_options(const BuildOptions& options) {
  BuildOptions o = options;
  struct Preset {
    std::vector<std::string> categories;
    int objects, grasps, steps, width, depth, code, samples, path_count, path_res, gen_epochs;
  };
  // Sized on a 2-core machine (docs/build-repo.md): the Tink transfers dominate (about 1 s a pair).
  const Preset quick{{"mug", "knife"}, 3, 1, 300, 64, 4, 16, 20000, 4, 32, 0};
  const Preset standard{
      {"mug", "knife", "cylinder bottle", "trigger sprayer", "hammer", "teapot"}, 4, 3, 800, 128, 4, 32, 50000, 6, 40, 30};
  const Preset full{oak::procedural_categories(), 6, 3, 2000, 128, 6, 32, 100000, 10, 64, 150};
  const Preset& p = o.size == BuildSize::Quick ? quick : o.size == BuildSize::Full ? full : standard;
  require(o.label_sources >= 1, "build-repo: at least one labelled source object per scan");
  if (!o.objects_from.empty()) {
    // The scans' categories are the build's, or join the ones asked for. (find() points into
    // the taxonomy, so it must outlive the pointer: a temporary's did not, found by ASan.)
    const oak::Taxonomy taxonomy = oak::Taxonomy::builtin();
    for (const ScanInput& s : list_scans(o.objects_from, o.object_categories, taxonomy)) {
      const bool listed = std::any_of(o.categories.begin(), o.categories.end(), [&](const std::string& c) {
        const oak::Category* k = taxonomy.find(c);
        return k && k->name == s.category;
      });
      if (!listed) o.categories.push_back(s.category);
    }
  } else {
    require(o.object_categories.empty(), "build-repo: scan categories given without a folder of scans (--objects-from)");
  }
  if (o.categories.empty()) o.categories = p.categories;
  auto fill = [](int& v, int d) {
    if (v == 0) v = d;
  };
  fill(o.objects_per_category, p.objects);
  fill(o.grasps_per_intent, p.grasps);
  fill(o.deepsdf_steps, p.steps);
  fill(o.deepsdf_width, p.width);
  fill(o.deepsdf_depth, p.depth);
  fill(o.deepsdf_code, p.code);
  fill(o.sdf_samples, p.samples);
  fill(o.path_count, p.path_count);
  fill(o.path_resolution, p.path_res);
  if (o.gen_epochs < 0) o.gen_epochs = p.gen_epochs;
  require(o.gen_batch >= 2 && o.gen_points >= 1, "build-repo: gen batch >= 2 and gen points >= 1 required");
  require(!o.repo_dir.empty(), "build-repo needs a repository folder");
  require(o.objects_per_category >= 2, "build-repo needs at least 2 objects per category (a source and a target)");
  require(o.grasps_per_intent >= 1, "build-repo needs at least 1 grasp per intent");
  require(o.deepsdf_steps >= 1 && o.deepsdf_width >= 8 && o.deepsdf_depth >= 2 && o.deepsdf_code >= 1,
          "build-repo: DeepSDF steps >= 1, width >= 8, depth >= 2 and code size >= 1 required");
  require(o.sdf_samples >= 1000, "build-repo: at least 1000 SDF samples per object required");
  require(o.path_count >= 1 && o.path_resolution >= 8, "build-repo: path count >= 1 and path resolution >= 8 required");
  require(o.threads >= 1, "build-repo: threads must be at least 1");
  for (const auto& c : o.categories)
    if (!oak::has_generator(c)) {
      std::string known;
      for (const auto& k : oak::procedural_categories()) known += (known.empty() ? "" : ", ") + k;
      throw InvalidInputError("no procedural generator for category '" + c + "'; generators exist for: " + known);
    }
  for (const auto& i : o.intents) ink::parse_intent(i);  // throws naming the valid ones
  require(o.synthesis_pitch_mm >= 0, "build-repo: the synthesis pitch must not be negative");
  for (const auto& s : o.force_stages)
    require(std::find(build_stages().begin(), build_stages().end(), s) != build_stages().end(),
            "unknown build stage '" + s + "' (oak, ink, tink, quality, gen or report)");
  require(o.last_stage.empty() ||
              std::find(build_stages().begin(), build_stages().end(), o.last_stage) != build_stages().end(),
          "unknown build stage '" + o.last_stage + "' (oak, ink, tink, quality, gen or report)");
  return o;
}

std::string BuildReport::summary() const {
  std::ostringstream o;
  for (const auto& s : stages) {
    char b[64];
    std::snprintf(b, sizeof b, "%.1f s", s.seconds);
    o << s.name << (s.skipped ? " skipped (done earlier, " : " ") << b << (s.skipped ? ")" : "") << "; ";
  }
  o << "report: " << report_html;
  return o.str();
}

// ------------------------------------------------------------------ lock

BuildLock::BuildLock(const std::string& dir) {
  const std::string path = (fs::path(dir) / "build.lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IOError("cannot open the build lock '" + path + "': " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {0};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) throw IOError("cannot lock '" + path + "': " + std::strerror(err));
    std::string pid = n > 0 ? std::string(buf, std::size_t(n)) : std::string();
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    throw ConsistencyError("another build is running on " + dir + " (pid " + (pid.empty() ? "unknown" : pid) + ")");
  }
  const std::string me = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) != ssize_t(me.size())) {
    ::close(fd_);
    fd_ = -1;
    throw IOError("cannot write the build lock '" + path + "'");
  }
}

BuildLock::~BuildLock() {
  if (fd_ < 0) return;
  if (::ftruncate(fd_, 0) != 0) {
    // Nothing to do: the lock is released by close() either way.
  }
  ::close(fd_);
}

// ------------------------------------------------------------------ stages

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// FNV-1a 64 of the canonical JSON dump: stable across runs and builds.
std::string fingerprint(const json& j) {
  const std::string s = j.dump();
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

struct Context {
  const BuildOptions& o;
  repo::Repository& repo;
  std::vector<std::string> categories;  // canonical names
  std::vector<ScanInput> scans;         // of objects_from
  void step(const std::string& stage) const {
    if (o.after_step) o.after_step(stage);
  }
};

std::vector<ScanInput> build_scans(const BuildOptions& o) {
  if (o.objects_from.empty()) return {};
  return list_scans(o.objects_from, o.object_categories, oak::Taxonomy::builtin());
}

// Each stage's own parameters (what its fingerprint covers beside the earlier stages').
std::vector<json> stage_params(const BuildOptions& o, const std::vector<ScanInput>& scans) {
  // The scans (when any) join the oak stage's fingerprint: their files, categories and how
  // their parts are found (which trains the category models there).
  json oak_params = json::object();
  if (!scans.empty()) {
    json list = json::array();
    for (const auto& s : scans) {
      std::error_code ec;
      const auto bytes = fs::file_size(s.path, ec);
      list.push_back({{"id", s.id}, {"category", s.category}, {"file", fs::absolute(s.path).string()},
                      {"bytes", ec ? 0 : bytes}, {"sidecar_parts", s.has_parts}});
    }
    oak_params = {{"scans", list},
                  {"label_sources", o.label_sources},
                  {"deepsdf", {o.deepsdf_steps, o.deepsdf_width, o.deepsdf_depth, o.deepsdf_code, o.sdf_samples}}};
  }
  return {
      oak_params,
      {{"grasps_per_intent", o.grasps_per_intent},
       {"intents", build_intents(o)},
       {"synthesis_pitch_mm", o.synthesis_pitch_mm}},
      {{"deepsdf_steps", o.deepsdf_steps},
       {"deepsdf_width", o.deepsdf_width},
       {"deepsdf_depth", o.deepsdf_depth},
       {"deepsdf_code", o.deepsdf_code},
       {"sdf_samples", o.sdf_samples},
       {"path_count", o.path_count},
       {"path_resolution", o.path_resolution}},
      json::object(),
      {{"gen_epochs", o.gen_epochs}, {"gen_batch", o.gen_batch}, {"gen_points", o.gen_points}},
      json::object(),
  };
}

// The fingerprint chain: one per stage, each covering the earlier ones.
std::vector<std::string> stage_chain(const BuildOptions& o, const std::vector<std::string>& categories,
                                     const std::vector<json>& params) {
  std::vector<std::string> sorted = categories;
  std::sort(sorted.begin(), sorted.end());
  const json base{{"categories", sorted}, {"objects_per_category", o.objects_per_category}, {"seed", o.seed}, {"model", o.model}};
  std::vector<std::string> chain;
  std::string previous = fingerprint(base);
  for (std::size_t k = 0; k < build_stages().size(); ++k) {
    previous = fingerprint({{"previous", previous}, {"stage", build_stages()[k]}, {"params", params[k]}});
    chain.push_back(previous);
  }
  return chain;
}

std::size_t stage_index(const std::string& stage) {
  const auto& all = build_stages();
  const auto it = std::find(all.begin(), all.end(), stage);
  if (it == all.end()) throw InvalidInputError("unknown build stage '" + stage + "' (oak, ink, tink, quality, gen or report)");
  return std::size_t(it - all.begin());
}

json stage_oak(const Context& c) {
  json counts = json::object();
  int added = 0, present = 0;
  for (const auto& cat : c.categories) {
    int have = 0;
    for (int i = 0; i < c.o.objects_per_category; ++i)
      have += c.repo.contains(library_object_id(cat, c.o.seed, i)) ? 1 : 0;
    if (have == 0) {
      // What `oakink oak build` runs, one category per transaction.
      repo::ProceduralImport p;
      p.per_category = c.o.objects_per_category;
      p.seed = c.o.seed;
      p.categories = {cat};
      p.progress = c.o.progress;
      added += int(repo::import_procedural(c.repo, p).added);
    } else if (have < c.o.objects_per_category) {
      throw ConsistencyError("the repository holds " + std::to_string(have) + " of the " +
                             std::to_string(c.o.objects_per_category) + " library objects of " + cat + " (seed " +
                             std::to_string(c.o.seed) +
                             "); build it with the object count it was built with, or into a new folder");
    } else {
      present += have;
    }
    counts["objects." + oak::slug(cat)] = c.o.objects_per_category;
    c.step("oak");
  }
  counts["objects_added"] = added;
  counts["objects_present"] = present;
  if (c.scans.empty()) return counts;

  // The scans: the category models train on the library objects first (label transfer needs
  // them; the scans get fitted codes like any new object), then each scan is added once.
  int scans_added = 0, scans_present = 0;
  std::set<std::string> trained;
  for (const ScanInput& s : c.scans) {
    if (c.repo.contains(s.id)) {
      const oak::Object have = *c.repo.find_object(s.id);
      if (have.category != s.category)
        throw ConsistencyError("the repository's object '" + s.id + "' is a " + have.category + ", the scan " + s.path +
                               " a " + s.category + "; build into a new folder");
      ++scans_present;
      continue;
    }
    if (!s.has_parts && trained.insert(s.category).second) train_category(c.repo, train_stage_options(c.o, s.category));
    add_scan(c.repo, s, c.o.label_sources);
    ++scans_added;
    c.step("oak");
  }
  counts["scans_added"] = scans_added;
  counts["scans_present"] = scans_present;
  return counts;
}

json stage_ink(const Context& c) {
  int stored = 0, succeeded = 0, failed = 0, pairs = 0, existing = 0;
  const std::vector<SynthBatchOptions> calls = ink_stage_calls(c.o, c.repo);
  for (std::size_t k = 0; k < calls.size(); ++k) {
    const SynthBatchReport r = synthesise_into(c.repo, calls[k]);
    stored += r.stored;
    succeeded += r.succeeded;
    failed += r.failed;
    pairs += r.handover_pairs;
    existing += r.skipped_existing;
    if (k + 1 == calls.size() || calls[k + 1].category != calls[k].category) c.step("ink");
  }
  return {{"grasps_stored", stored},
          {"grasps_succeeded", succeeded},
          {"grasps_failed", failed},
          {"handover_pairs_added", pairs},
          {"grasps_already_stored", existing}};
}

json stage_tink(const Context& c) {
  int trained = 0, done = 0, skipped = 0, failed_pairs = 0, passed = 0, failed_filter = 0;
  std::string first_failure;
  double train_s = 0, transfer_s = 0;
  for (const auto& cat : c.categories) {
    const TrainCategoryReport tr = train_category(c.repo, train_stage_options(c.o, cat));
    trained += tr.already_trained ? 0 : 1;
    train_s += tr.seconds;

    TinkRunOptions r = tink_stage_options(c.o, c.repo, cat);
    if (r.sources.empty()) {
      c.step("tink");
      continue;
    }
    // The seam runs on the workers: an exception there stops the run and is rethrown here.
    std::mutex m;
    std::exception_ptr interrupted;
    if (c.o.after_step)
      r.on_pair_done = [&](const std::string&) {
        std::lock_guard<std::mutex> lock(m);
        if (interrupted) return false;
        try {
          c.step("tink");
        } catch (...) {
          interrupted = std::current_exception();
          return false;
        }
        return true;
      };
    const TinkRunReport rr = run_tink(c.repo, r);
    if (interrupted) std::rethrow_exception(interrupted);
    if (rr.stopped) throw ConsistencyError("the Tink run of " + cat + " stopped before its end");
    done += rr.pairs_done;
    skipped += rr.pairs_skipped;
    failed_pairs += rr.pairs_failed;
    if (first_failure.empty() && !rr.failures.empty()) first_failure = rr.failures.front();
    passed += rr.passed_filter;
    failed_filter += rr.failed_filter;
    transfer_s += rr.seconds;
    c.step("tink");
  }
  return {{"models_trained", trained},       {"train_seconds", train_s},       {"pairs_transferred", done},
          {"pairs_already_stored", skipped}, {"pairs_failed", failed_pairs},   {"transfer_seconds", transfer_s},
          {"passed_filter", passed},         {"failed_filter", failed_filter}, {"first_failure", first_failure}};
}

json stage_quality(const Context& c) {
  const MetricsBatchReport r = compute_metrics(c.repo, quality_stage_options(c.o));
  c.step("quality");
  return quality_stage_counts(c.repo, r);
}

json stage_gen(const Context& c) {
  if (c.o.gen_epochs == 0) {
    c.step("gen");
    return {{"trained", 0}, {"note", "no generator (gen epochs 0; --gen-epochs N asks for one)"}};
  }
  RepoGeneratorOptions g;
  g.epochs = c.o.gen_epochs;
  g.batch = c.o.gen_batch;
  g.points = c.o.gen_points;
  g.metric_threads = c.o.threads;
  g.model = c.o.model;
  g.progress = c.o.progress;
  const RepoGeneratorReport r = build_repository_generator(c.repo, g);
  c.step("gen");
  if (!r.trained) return {{"trained", 0}, {"note", r.note}};
  json counts{{"trained", 1},
              {"evaluated", r.evaluated ? 1 : 0},
              {"train_grasps", r.train.train_grasps},
              {"val_grasps", r.train.val_grasps},
              {"epochs", r.train.epochs_done},
              {"train_seconds", r.train_seconds},
              {"eval_objects", int(r.eval.objects.size())},
              {"eval_seconds", r.eval_seconds},
              {"model_dir", r.model_dir}};
  if (!r.evaluated) counts["note"] = r.note;
  if (!r.eval.rows.empty()) {
    counts["generated_penetration_cm"] = r.eval.rows[0].penetration_depth_cm;
    counts["generated_volume_cm3"] = r.eval.rows[0].intersection_volume_cm3;
    counts["generated_sim_displacement_cm"] = r.eval.rows[0].sim_displacement_cm_mean;
  }
  return counts;
}

json stage_report(const Context& c) {
  ReportOptions r;
  r.model = c.o.model;
  r.progress = c.o.progress;
  const ReportResult res = write_report(c.repo, (fs::path(c.repo.root()) / "report").string(), r);
  c.step("report");
  return {{"images", res.images.size()}, {"interactions", res.data.counts.interactions}};
}

// flock(LOCK_EX) on the repository folder itself, held while the repository is opened (and
// created when the folder is absent or empty) and the build lock taken: two builds started at
// the same moment on an empty folder would otherwise both create the database before either
// holds build.lock. The second waits here (milliseconds) and is then refused by BuildLock.
// Locking a folder changes nothing in it; when it cannot be opened, Repository::open reports why.
class FolderLock {
 public:
  explicit FolderLock(const std::string& dir) {
    std::error_code ec;
    if (!fs::exists(dir, ec)) fs::create_directories(dir, ec);
    fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_ = -1;
};

}  // namespace

BuildReport run_build(const BuildOptions& options) {
  const auto t0 = Clock::now();
  const BuildOptions o = resolve_build_options(options);
  // The hand model is read (and validated) before the repository is created: a bad --model
  // used to fail in the ink stage, after the folder and the objects were written.
  try {
    (void)hand::model_from_spec(o.model);
  } catch (const Error&) {
    rethrow_in("the hand model (--model " + o.model + "); nothing was written");
  }
  // Refuses a foreign folder or a corrupt database before anything is written.
  std::optional<FolderLock> creating(std::in_place, o.repo_dir);
  repo::Repository repo = repo::Repository::open(o.repo_dir, repo::OpenMode::Create);
  const BuildLock lock(repo.root());
  creating.reset();
  auto log = [&](const std::string& s) {
    if (o.log) o.log(s);
  };

  {
    std::string cats;
    for (const auto& cat : o.categories) cats += (cats.empty() ? "" : ", ") + cat;
    log("oakink build-repo (" + build_size_name(o.size) + "): " + std::to_string(o.categories.size()) +
        " categories (" + cats + "), " + std::to_string(o.objects_per_category) + " objects each, " +
        std::to_string(o.grasps_per_intent) + " source grasps per intent, DeepSDF " + std::to_string(o.deepsdf_steps) +
        " steps, into " + repo.root());
  }
  Context c{o, repo, build_categories(o, repo), build_scans(o)};
  if (!c.scans.empty()) log("  and " + std::to_string(c.scans.size()) + " scans from " + o.objects_from);
  repo.set_info(kBuildOptionsKey, build_options_json(o).dump());
  // What each stage depends on; a stage's fingerprint chains the earlier ones.
  const std::vector<std::string> chain = stage_chain(o, c.categories, stage_params(o, c.scans));
  using StageFn = json (*)(const Context&);
  const std::vector<StageFn> fns{stage_oak, stage_ink, stage_tink, stage_quality, stage_gen, stage_report};

  BuildReport report;
  report.repo_dir = repo.root();
  report.report_html = (fs::path(repo.root()) / "report" / "index.html").string();
  bool forced = false;
  const std::size_t n = build_stages().size();
  const std::size_t last = o.last_stage.empty() ? n - 1 : stage_index(o.last_stage);
  for (std::size_t k = 0; k <= last; ++k) {
    const std::string& name = build_stages()[k];
    StageResult s;
    s.name = name;
    s.fingerprint = chain[k];
    char tag_buf[64];
    std::snprintf(tag_buf, sizeof tag_buf, "[%zu/%zu] %s", k + 1, n, name.c_str());
    const std::string tag = tag_buf;
    forced = forced || std::find(o.force_stages.begin(), o.force_stages.end(), name) != o.force_stages.end();
    const std::string key = "build.stage." + name;
    if (!forced) {
      if (const auto rec = repo.info(key)) {
        const json j = json::parse(*rec, nullptr, false);
        const bool output_there = name != "report" || fs::exists(report.report_html);
        if (j.is_object() && j.value("fingerprint", std::string()) == chain[k] && output_there) {
          s.skipped = true;
          s.seconds = j.value("seconds", 0.0);
          if (j.contains("counts")) s.counts = j["counts"];
          log(tag + ": done earlier, skipped");
          report.stages.push_back(std::move(s));
          continue;
        }
      }
    }
    log(tag + ": started");
    const auto ts = Clock::now();
    s.counts = fns[k](c);
    s.seconds = seconds_since(ts);
    record_stage(repo, o, name, s.counts, s.seconds);
    char b[64];
    std::snprintf(b, sizeof b, "%.1f s", s.seconds);
    std::string detail;
    for (const auto& [key2, v] : s.counts.items())
      if (v.is_number_integer()) detail += (detail.empty() ? "" : ", ") + key2 + " " + v.dump();
    log(tag + ": done in " + b + (detail.empty() ? "" : " (" + detail + ")"));
    report.stages.push_back(std::move(s));
    forced = true;  // what follows a stage that ran sees its new work
  }
  report.seconds = seconds_since(t0);
  return report;
}

// ------------------------------------------------------------------ the stages' work

std::string library_object_id(const std::string& category, std::uint64_t seed, int index) {
  char id[160];
  std::snprintf(id, sizeof id, "proc-%s-s%llu-%04d", oak::slug(category).c_str(), static_cast<unsigned long long>(seed),
                index);
  return id;
}

std::vector<std::string> build_categories(const BuildOptions& options, const repo::Repository& repo) {
  std::vector<std::string> out;
  for (const auto& cat : options.categories) out.push_back(repo.taxonomy().at(cat).name);
  return out;
}

std::vector<std::string> build_intents(const BuildOptions& options) {
  std::set<std::string> intents;
  if (options.intents.empty()) {
    intents = {"use", "hold", "lift-up", "hand-out"};
  } else {
    for (const auto& name : options.intents) {
      const ink::Intent i = ink::parse_intent(name);
      intents.insert(ink::intent_name(i == ink::Intent::Receive ? ink::Intent::HandOut : i));
    }
  }
  return {intents.begin(), intents.end()};  // sorted: as the fingerprints have them
}

std::vector<SynthBatchOptions> ink_stage_calls(const BuildOptions& o, const repo::Repository& repo) {
  const std::vector<std::string> intents = build_intents(o);
  const std::vector<ScanInput> scans = build_scans(o);
  std::vector<SynthBatchOptions> calls;
  for (const auto& cat : build_categories(o, repo)) {
    std::vector<std::string> objects{library_object_id(cat, o.seed, 0)};  // the source object, then its scans
    for (const auto& s : scans)
      if (s.category == cat) objects.push_back(s.id);
    // Each intent with its own seed: intents that aim at the same part would otherwise start
    // from the same draw and end in the same grasp. "hand-out" gives the handover pairs.
    const std::vector<std::string> all{"use", "hold", "lift-up", "hand-out"};
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (std::find(intents.begin(), intents.end(), all[i]) == intents.end()) continue;
      for (const auto& id : objects) {
        SynthBatchOptions s;
        s.category = cat;
        s.object_ids = {id};
        s.intents = {all[i]};
        s.per_object = o.grasps_per_intent;
        s.seed = o.seed + i;
        s.model = o.model;
        s.progress = o.progress;
        s.threads = o.threads;
        if (o.synthesis_pitch_mm > 0) s.synthesis.sdf_pitch_m = o.synthesis_pitch_mm / 1000.0;
        calls.push_back(std::move(s));
      }
    }
  }
  return calls;
}

TrainCategoryOptions train_stage_options(const BuildOptions& o, const std::string& category) {
  TrainCategoryOptions t;
  t.category = category;
  t.decoder.width = o.deepsdf_width;
  t.decoder.depth = o.deepsdf_depth;
  t.decoder.code_size = o.deepsdf_code;
  t.train.steps = o.deepsdf_steps;
  t.train.seed = o.seed;
  t.samples_per_shape = o.sdf_samples;
  t.progress = o.progress;
  return t;
}

TinkRunOptions tink_stage_options(const BuildOptions& o, const repo::Repository& repo, const std::string& category) {
  TinkRunOptions r;
  r.category = category;
  // The grasps of the source object go to every other object (the scans' own grasps stay
  // where they were synthesised).
  repo::InteractionQuery sq;
  sq.object_id = library_object_id(category, o.seed, 0);
  for (const auto& x : repo.find_interactions(sq))
    if (x.provenance.kind != ink::ProvenanceKind::Transferred) r.sources.push_back(x.id);
  r.transfer.path.count = o.path_count;
  r.transfer.path.reconstruct.resolution = o.path_resolution;
  r.threads = o.threads;
  r.model = o.model;
  r.progress = o.progress;
  return r;
}

MetricsBatchOptions quality_stage_options(const BuildOptions& o) {
  MetricsBatchOptions m;
  m.threads = o.threads;
  m.progress = o.progress;
  m.model = o.model;
  return m;
}

json quality_stage_counts(const repo::Repository& repo, const MetricsBatchReport& r) {
  const ReportData d = summarise_repository(repo);
  return {{"metrics_computed", r.computed},
          {"metrics_present", r.skipped},
          {"source_passing_filter", d.source.passing_filter},
          {"source_measured", d.source.with_metrics},
          {"transferred_passing_filter", d.transferred.passing_filter},
          {"transferred_measured", d.transferred.with_metrics}};
}

std::string stage_fingerprint(const BuildOptions& o, const repo::Repository& repo, const std::string& stage) {
  return stage_chain(o, build_categories(o, repo), stage_params(o, build_scans(o)))[stage_index(stage)];
}

void record_stage(repo::Repository& repo, const BuildOptions& o, const std::string& stage, const json& counts,
                  double seconds) {
  const std::size_t k = stage_index(stage);
  const std::vector<json> params = stage_params(o, build_scans(o));
  repo.set_info("build.stage." + stage, json{{"fingerprint", stage_chain(o, build_categories(o, repo), params)[k]},
                                             {"seconds", seconds},
                                             {"finished_at", repo::utc_now()},
                                             {"size", build_size_name(o.size)},
                                             {"params", params[k]},
                                             {"counts", counts}}
                                            .dump());
}

// ------------------------------------------------------------------ recorded options

json build_options_json(const BuildOptions& o) {
  return {{"size", build_size_name(o.size)},
          {"categories", o.categories},
          {"objects_per_category", o.objects_per_category},
          {"grasps_per_intent", o.grasps_per_intent},
          {"intents", o.intents},
          {"synthesis_pitch_mm", o.synthesis_pitch_mm},
          {"deepsdf", {{"steps", o.deepsdf_steps}, {"width", o.deepsdf_width}, {"depth", o.deepsdf_depth},
                       {"code", o.deepsdf_code}, {"sdf_samples", o.sdf_samples}}},
          {"path_count", o.path_count},
          {"path_resolution", o.path_resolution},
          {"seed", o.seed},
          {"model", o.model},
          {"objects_from", o.objects_from},
          {"object_categories", o.object_categories},
          {"label_sources", o.label_sources},
          {"gen", {{"epochs", o.gen_epochs}, {"batch", o.gen_batch}, {"points", o.gen_points}}}};
}

BuildOptions build_options_from_json(const json& j) {
  BuildOptions o;
  try {
    const std::string size = j.at("size").get<std::string>();
    o.size = size == "quick" ? BuildSize::Quick : size == "full" ? BuildSize::Full : BuildSize::Default;
    o.categories = j.at("categories").get<std::vector<std::string>>();
    o.objects_per_category = j.at("objects_per_category").get<int>();
    o.grasps_per_intent = j.at("grasps_per_intent").get<int>();
    o.intents = j.at("intents").get<std::vector<std::string>>();
    o.synthesis_pitch_mm = j.at("synthesis_pitch_mm").get<double>();
    const json& d = j.at("deepsdf");
    o.deepsdf_steps = d.at("steps").get<int>();
    o.deepsdf_width = d.at("width").get<int>();
    o.deepsdf_depth = d.at("depth").get<int>();
    o.deepsdf_code = d.at("code").get<int>();
    o.sdf_samples = d.at("sdf_samples").get<int>();
    o.path_count = j.at("path_count").get<int>();
    o.path_resolution = j.at("path_resolution").get<int>();
    o.seed = j.at("seed").get<std::uint64_t>();
    o.model = j.at("model").get<std::string>();
    o.objects_from = j.at("objects_from").get<std::string>();
    o.object_categories = j.at("object_categories").get<std::map<std::string, std::string>>();
    o.label_sources = j.at("label_sources").get<int>();
    const json& g = j.at("gen");
    o.gen_epochs = g.at("epochs").get<int>();
    o.gen_batch = g.at("batch").get<int>();
    o.gen_points = g.at("points").get<int>();
  } catch (const json::exception& e) {
    throw InvalidInputError(std::string("build options: ") + e.what());
  }
  return o;
}

BuildOptions recorded_build_options(const repo::Repository& repo) {
  const auto rec = repo.info(kBuildOptionsKey);
  if (!rec)
    throw ConsistencyError("the repository " + repo.root() +
                           " records no build options; run `oakink build-repo --repo " + repo.root() +
                           " --until oak` (with the size and options wanted) first");
  const json j = json::parse(*rec, nullptr, false);
  if (j.is_discarded()) throw ConsistencyError("the repository's build options (info " + std::string(kBuildOptionsKey) + ") are not JSON");
  BuildOptions o = build_options_from_json(j);
  o.repo_dir = repo.root();
  return o;
}

}  // namespace oakink::pipeline
