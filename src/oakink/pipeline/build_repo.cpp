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
    // The scans' categories are the build's, or join the ones asked for.
    for (const ScanInput& s : list_scans(o.objects_from, o.object_categories, oak::Taxonomy::builtin())) {
      const bool listed = std::any_of(o.categories.begin(), o.categories.end(), [&](const std::string& c) {
        const oak::Category* k = oak::Taxonomy::builtin().find(c);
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

std::string object_id(const std::string& category, std::uint64_t seed, int index) {
  char id[160];
  std::snprintf(id, sizeof id, "proc-%s-s%llu-%04d", oak::slug(category).c_str(), static_cast<unsigned long long>(seed),
                index);
  return id;
}

struct Context {
  const BuildOptions& o;
  repo::Repository& repo;
  std::vector<std::string> categories;  // canonical names
  std::set<std::string> intents;        // of the ink stage: use, hold, lift-up, hand-out
  std::vector<ScanInput> scans;         // of objects_from
  void step(const std::string& stage) const {
    if (o.after_step) o.after_step(stage);
  }
  std::vector<std::string> scan_ids(const std::string& category) const {
    std::vector<std::string> ids;
    for (const auto& s : scans)
      if (s.category == category) ids.push_back(s.id);
    return ids;
  }
  // The category model's training, the same in the oak stage (for label transfer) and in tink.
  TrainCategoryOptions train_options(const std::string& category) const {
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
};

json stage_oak(const Context& c) {
  json counts = json::object();
  int added = 0, present = 0;
  for (const auto& cat : c.categories) {
    int have = 0;
    for (int i = 0; i < c.o.objects_per_category; ++i) have += c.repo.contains(object_id(cat, c.o.seed, i)) ? 1 : 0;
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
    if (!s.has_parts && trained.insert(s.category).second) train_category(c.repo, c.train_options(s.category));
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
  for (const auto& cat : c.categories) {
    // One call per intent, each with its own seed: intents that aim at the same part would
    // otherwise start from the same draw and end in the same grasp. "hand-out" gives the
    // handover pairs (hand-out + receive).
    const std::vector<std::string> all{"use", "hold", "lift-up", "hand-out"};
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (!c.intents.count(all[i])) continue;
      SynthBatchOptions s;
      s.category = cat;
      s.object_ids = {object_id(cat, c.o.seed, 0)};  // the category's source object, and its scans
      for (const auto& id : c.scan_ids(cat)) s.object_ids.push_back(id);
      s.intents = {all[i]};
      s.per_object = c.o.grasps_per_intent;
      s.seed = c.o.seed + i;
      s.model = c.o.model;
      s.progress = c.o.progress;
      s.threads = c.o.threads;
      if (c.o.synthesis_pitch_mm > 0) s.synthesis.sdf_pitch_m = c.o.synthesis_pitch_mm / 1000.0;
      const SynthBatchReport r = synthesise_into(c.repo, s);
      stored += r.stored;
      succeeded += r.succeeded;
      failed += r.failed;
      pairs += r.handover_pairs;
      existing += r.skipped_existing;
    }
    c.step("ink");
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
    const TrainCategoryReport tr = train_category(c.repo, c.train_options(cat));
    trained += tr.already_trained ? 0 : 1;
    train_s += tr.seconds;

    TinkRunOptions r;
    r.category = cat;
    // The grasps of the source object go to every other object (the scans' own grasps stay
    // where they were synthesised).
    repo::InteractionQuery sq;
    sq.object_id = object_id(cat, c.o.seed, 0);
    for (const auto& x : c.repo.find_interactions(sq))
      if (x.provenance.kind != ink::ProvenanceKind::Transferred) r.sources.push_back(x.id);
    if (r.sources.empty()) {
      c.step("tink");
      continue;
    }
    r.transfer.path.count = c.o.path_count;
    r.transfer.path.reconstruct.resolution = c.o.path_resolution;
    r.threads = c.o.threads;
    r.model = c.o.model;
    r.progress = c.o.progress;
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
  MetricsBatchOptions m;
  m.threads = c.o.threads;
  m.progress = c.o.progress;
  m.model = c.o.model;
  const MetricsBatchReport r = compute_metrics(c.repo, m);
  c.step("quality");
  const ReportData d = summarise_repository(c.repo);
  return {{"metrics_computed", r.computed},
          {"metrics_present", r.skipped},
          {"source_passing_filter", d.source.passing_filter},
          {"source_measured", d.source.with_metrics},
          {"transferred_passing_filter", d.transferred.passing_filter},
          {"transferred_measured", d.transferred.with_metrics}};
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
  Context c{o, repo, {}, {}, {}};
  if (!o.objects_from.empty()) {
    c.scans = list_scans(o.objects_from, o.object_categories, oak::Taxonomy::builtin());
    log("  and " + std::to_string(c.scans.size()) + " scans from " + o.objects_from);
  }
  for (const auto& cat : o.categories) c.categories.push_back(repo.taxonomy().at(cat).name);
  if (o.intents.empty()) {
    c.intents = {"use", "hold", "lift-up", "hand-out"};
  } else {
    for (const auto& name : o.intents) {
      const ink::Intent i = ink::parse_intent(name);
      c.intents.insert(ink::intent_name(i == ink::Intent::Receive ? ink::Intent::HandOut : i));
    }
  }
  // What each stage depends on; a stage's fingerprint chains the earlier ones.
  std::vector<std::string> sorted = c.categories;
  std::sort(sorted.begin(), sorted.end());
  const json base{
      {"categories", sorted}, {"objects_per_category", o.objects_per_category}, {"seed", o.seed}, {"model", o.model}};
  // The scans (when any) join the oak stage's fingerprint: their files, categories and how
  // their parts are found (which trains the category models there).
  json oak_params = json::object();
  if (!c.scans.empty()) {
    json scans = json::array();
    for (const auto& s : c.scans) {
      std::error_code ec;
      const auto bytes = fs::file_size(s.path, ec);
      scans.push_back({{"id", s.id}, {"category", s.category}, {"file", fs::absolute(s.path).string()},
                       {"bytes", ec ? 0 : bytes}, {"sidecar_parts", s.has_parts}});
    }
    oak_params = {{"scans", scans},
                  {"label_sources", o.label_sources},
                  {"deepsdf", {o.deepsdf_steps, o.deepsdf_width, o.deepsdf_depth, o.deepsdf_code, o.sdf_samples}}};
  }
  const std::vector<json> params{
      oak_params,
      {{"grasps_per_intent", o.grasps_per_intent},
       {"intents", std::vector<std::string>(c.intents.begin(), c.intents.end())},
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
  using StageFn = json (*)(const Context&);
  const std::vector<StageFn> fns{stage_oak, stage_ink, stage_tink, stage_quality, stage_gen, stage_report};

  BuildReport report;
  report.repo_dir = repo.root();
  report.report_html = (fs::path(repo.root()) / "report" / "index.html").string();
  std::string chain = fingerprint(base);
  bool forced = false;
  const std::size_t n = build_stages().size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::string& name = build_stages()[k];
    StageResult s;
    s.name = name;
    chain = fingerprint({{"previous", chain}, {"stage", name}, {"params", params[k]}});
    s.fingerprint = chain;
    char tag_buf[64];
    std::snprintf(tag_buf, sizeof tag_buf, "[%zu/%zu] %s", k + 1, n, name.c_str());
    const std::string tag = tag_buf;
    forced = forced || std::find(o.force_stages.begin(), o.force_stages.end(), name) != o.force_stages.end();
    const std::string key = "build.stage." + name;
    if (!forced) {
      if (const auto rec = repo.info(key)) {
        const json j = json::parse(*rec, nullptr, false);
        const bool output_there = name != "report" || fs::exists(report.report_html);
        if (j.is_object() && j.value("fingerprint", std::string()) == chain && output_there) {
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
    repo.set_info(key, json{{"fingerprint", chain},
                            {"seconds", s.seconds},
                            {"finished_at", repo::utc_now()},
                            {"size", build_size_name(o.size)},
                            {"params", params[k]},
                            {"counts", s.counts}}
                           .dump());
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

}  // namespace oakink::pipeline
