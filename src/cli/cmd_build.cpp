// `oakink build-repo` (the main job: an OakInk-style knowledge repository built end to end,
// with its report) and `oakink report` (the report of a repository, regenerated).
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/pipeline/build_repo.hpp"
#include "oakink/pipeline/report.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;

namespace oakink::cli {
namespace {

struct BuildArgs {
  std::string repo = repo::default_repository_dir();
  bool quick = false, full = false, no_progress = false;
  std::vector<std::string> categories, force;
  std::string until;
  std::uint64_t seed = 0;
  int objects = 0, grasps = 0, steps = 0, threads = 2, gen_epochs = -1;
  std::string model = "open";
  std::string output;
  std::string objects_from;
  std::vector<std::string> scan_categories;  // STEM=CATEGORY
  int label_sources = 5;
};

void run_build_repo(const BuildArgs& a) {
  if (a.quick && a.full) throw InvalidInputError("--quick and --full exclude each other");
  pipeline::BuildOptions o;
  o.repo_dir = a.repo;
  o.size = a.quick ? pipeline::BuildSize::Quick : a.full ? pipeline::BuildSize::Full : pipeline::BuildSize::Default;
  o.categories = a.categories;
  o.seed = a.seed;
  o.objects_per_category = a.objects;
  o.grasps_per_intent = a.grasps;
  o.deepsdf_steps = a.steps;
  o.threads = a.threads;
  o.gen_epochs = a.gen_epochs;
  o.model = a.model;
  o.force_stages = a.force;
  o.last_stage = a.until;
  o.progress = !a.no_progress;
  o.objects_from = a.objects_from;
  o.label_sources = a.label_sources;
  for (const auto& m : a.scan_categories) {
    const auto eq = m.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
      throw InvalidInputError("--scan-category takes STEM=CATEGORY (e.g. 035_power_drill=drill), not '" + m + "'");
    o.object_categories[m.substr(0, eq)] = m.substr(eq + 1);
  }
  o.log = [](const std::string& line) { std::cerr << line << std::endl; };
  const pipeline::BuildReport report = pipeline::run_build(o);
  char total[32];
  std::snprintf(total, sizeof total, "%.1f", report.seconds);
  print_line("built " + report.repo_dir + " in " + total + " s; report: " + report.report_html);
}

void run_report(const BuildArgs& a) {
  repo::Repository r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
  const std::string out = a.output.empty() ? (fs::path(r.root()) / "report").string() : a.output;
  pipeline::ReportOptions ro;
  ro.model = a.model;
  ro.progress = !a.no_progress;
  const pipeline::ReportResult res = pipeline::write_report(r, out, ro);
  print_line("wrote " + res.html_path + " (" + std::to_string(res.images.size()) + " pictures) and " +
             res.markdown_path);
}

void add_build_commands(CLI::App& app) {
  static BuildArgs a;
  auto* b =
      app.add_subcommand("build-repo",
                         "Build an OakInk-style knowledge repository end to end (Oak library, Ink source grasps, Tink "
                         "transfers, quality, a grasp generator, report); resumable, each finished stage is skipped");
  b->add_option("--repo", a.repo,
                "Repository folder (default: $OAKINK_REPO, else ./oakink-repo); created when absent or empty");
  b->add_flag("--quick", a.quick, "Small size (2 categories, 3 objects each; a few minutes)");
  b->add_flag("--full", a.full, "All categories with a procedural generator, the paper-like network");
  b->add_option("--gen-epochs", a.gen_epochs,
                "Epochs of the GraspGen training of the gen stage (default: the size's, 30; --quick: none; 0: none)");
  b->add_option("--categories", a.categories, "Categories (comma separated) instead of the size's")->delimiter(',');
  b->add_option("--objects", a.objects, "Objects per category (one source, the rest targets)")
      ->check(CLI::Range(2, 1000));
  b->add_option("--grasps", a.grasps, "Source grasps (or handover pairs) per intent")->check(CLI::Range(1, 1000));
  b->add_option("--steps", a.steps, "DeepSDF training steps per category")->check(CLI::Range(1, 1000000));
  b->add_option("--seed", a.seed, "Library and synthesis seed");
  b->add_option("--threads", a.threads, "Worker threads")->check(CLI::Range(1, 256));
  b->add_option("--model", a.model, "Hand model: open (default) or a MANO_RIGHT.pkl");
  b->add_option("--force-stage", a.force, "Rerun this stage (oak, ink, tink, quality, gen, report) and the ones after it")
      ->delimiter(',');
  b->add_option("--until", a.until,
                "Stop after this stage (oak, ink, tink, quality, gen, report); e.g. --until oak before `oakink slurm "
                "submit` runs the batch stages on a cluster");
  b->add_option("--objects-from", a.objects_from,
                "A folder of scans (.obj/.ply, metres) built on beside the library: parts from their sidecars "
                "(<stem>.json) or by label transfer, grasps synthesised on them and transferred to them")
      ->check(CLI::ExistingDirectory);
  b->add_option("--scan-category", a.scan_categories,
                "STEM=CATEGORY for a scan without a sidecar (comma separated or repeated)")
      ->delimiter(',');
  b->add_option("--label-sources", a.label_sources, "Labelled objects voting for a scan's parts")
      ->check(CLI::Range(1, 100));
  b->add_flag("--no-progress", a.no_progress, "No progress bars");
  b->callback([] { run_build_repo(a); });

  auto* r = app.add_subcommand("report", "Write the report of a repository (index.html, README.md, images/) again");
  r->add_option("--repo", a.repo, "Repository folder (default: $OAKINK_REPO, else ./oakink-repo)");
  r->add_option("-o,--out", a.output, "Report folder (default: <repo>/report)");
  r->add_option("--model", a.model, "Hand model: open (default) or a MANO_RIGHT.pkl");
  r->add_flag("--no-progress", a.no_progress, "No progress bar");
  r->callback([] { run_report(a); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(0, add_build_commands);

}  // namespace oakink::cli
