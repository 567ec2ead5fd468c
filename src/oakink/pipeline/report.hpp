#pragma once
// The report of a knowledge repository (issue 7): report/index.html with a Markdown twin
// report/README.md and the pictures in report/images/*.png. Everything in it is computed from
// the repository it describes: counts like the paper's dataset table, quality like its Tab. 3
// (source vs transferred grasps, share passing the automatic filter), a gallery of objects
// coloured by part, source grasps per intent, Tink transfers (source beside target), contact
// heat maps per category, a t-SNE of hand poses coloured by source grasp and the time of
// each build stage (the "build.stage.<name>" records). The only typed-in numbers are the
// paper's reference figures (paper_quality_reference), labelled as such.
#include <map>
#include <string>
#include <vector>

#include "oakink/pipeline/tink_batch.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::pipeline {

// The paper's quality figures (OakInk paper, Tab. 3; FACTS.md section 7): penetration depth
// (cm), solid intersection volume (cm^3), simulation displacement mean and std (cm).
struct PaperQualityReference {
  std::string dataset;
  double penetration_depth_cm = 0, intersection_volume_cm3 = 0, sim_displacement_mean_cm = 0,
         sim_displacement_std_cm = 0;
};
const std::vector<PaperQualityReference>& paper_quality_reference();

struct MetricSummary {
  int n = 0;  // interactions with this metric
  double mean = 0;
  double std = 0;  // population standard deviation (ddof 0)
};

// Quality of one group of interactions.
struct QualityGroup {
  std::string name;  // "source" (recorded / synthesised / imported) or "transferred"
  int interactions = 0;
  int with_metrics = 0;    // interactions whose quality is stored
  int passing_filter = 0;  // of those, passing filter_failure()
  MetricSummary penetration_depth_cm, intersection_volume_cm3, sim_displacement_cm;
  // Why grasps fail: interactions with metrics failing each filter criterion (a grasp can fail
  // several; keys of filter_failed_criteria) and grasps the synthesis itself rejected, by the
  // criterion it named (synthesis_failure_kind).
  std::map<std::string, int> failed_criteria;
  std::map<std::string, int> synthesis_rejected;
  double passing_share() const { return with_metrics ? double(passing_filter) / with_metrics : 0.0; }
};

// The kind of a synthesis failure sentence (ink::SynthesisReport::failure), for counting:
// "penetrates", "too few contacts", "joint limits", "hands too close", else "other".
std::vector<std::string> synthesis_failure_kinds(const std::string& failure);

struct CategoryCounts {
  int objects = 0;
  int source_objects = 0;  // objects holding at least one non-transferred interaction
  int source_interactions = 0, transferred_interactions = 0;
};

// Counts like the paper's dataset table.
struct RepositoryCounts {
  int objects = 0, categories = 0;
  std::map<std::string, CategoryCounts> per_category;  // every category with objects
  // Per intent name (use, hold, lift-up, hand-out, receive): non-transferred / transferred.
  std::map<std::string, int> source_per_intent, transferred_per_intent;
  std::map<std::string, int> per_provenance;  // "recorded", "synthesised", "transferred", "imported"
  int interactions = 0;
  int source_interactions = 0, transferred_interactions = 0;
  int handover_pairs = 0;
  int distinct_interactions = 0;  // distinct (object, side, hand parameters)
};

// One build stage's record (repository info "build.stage.<name>").
struct StageTiming {
  std::string stage;
  double seconds = 0;
  std::string finished_at;
  nlohmann::json counts = nlohmann::json::object();
};

struct ReportData {
  RepositoryCounts counts;
  QualityGroup source, transferred;
  // The same, restricted to the objects that are not from the procedural library (a user's
  // scans, imported objects): "source on scans" and "transferred to scans"; empty without any.
  QualityGroup scan_source, scan_transferred;
  std::vector<StageTiming> stages;  // in pipeline order (oak, ink, tink, quality, gen, report)
};

// The numbers of the report, from the repository alone.
ReportData summarise_repository(const repo::Repository& repo, const FilterOptions& filter = {});

struct ReportOptions {
  std::string model = "open";  // hand model spec for posing the hands
  int tile_px = 220;           // size of one picture in the galleries
  int max_gallery_objects = 24;
  int max_transfers = 6;       // transfer pictures (source beside target)
  int max_tsne_points = 1500;  // deterministic subsample above this
  int tsne_iterations = 750;
  FilterOptions filter;
  bool progress = false;
};

struct ReportResult {
  std::string html_path, markdown_path;
  std::vector<std::string> images;  // paths of the written PNGs
  ReportData data;
  double seconds = 0;
};

// Writes out_dir/index.html, out_dir/README.md and out_dir/images/*.png (out_dir is created;
// files of an earlier report are replaced). Throws IOError when a file cannot be written.
ReportResult write_report(const repo::Repository& repo, const std::string& out_dir, const ReportOptions& options = {});

}  // namespace oakink::pipeline
