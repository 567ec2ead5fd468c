#include <cmath>
#include <set>

#include "oakink/pipeline/build_repo.hpp"
#include "oakink/pipeline/report_detail.hpp"
#include "oakink/pipeline/synth_batch.hpp"

using nlohmann::json;

namespace oakink::pipeline {

namespace report_detail {

const std::vector<std::string>& stage_order() { return build_stages(); }

const std::vector<ink::Intent>& all_intents() {
  static const std::vector<ink::Intent> v{ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp,
                                          ink::Intent::HandOut, ink::Intent::Receive};
  return v;
}

bool is_transferred(const ink::Interaction& x) { return x.provenance.kind == ink::ProvenanceKind::Transferred; }

}  // namespace report_detail

using namespace report_detail;

const std::vector<PaperQualityReference>& paper_quality_reference() {
  // OakInk paper (Yang et al., CVPR 2022), Tab. 3, as listed in FACTS.md section 7.
  static const std::vector<PaperQualityReference> table{
      {"OakInk-Shape (paper)", 0.11, 0.62, 0.94, 1.62},
      {"OakInk-Core (paper)", 0.18, 1.03, 0.98, 1.74},
      {"GRAB (paper)", 2.53, 7.61, 2.04, 3.17},
      {"HO3D (paper)", 1.16, 2.08, 1.91, 2.88},
  };
  return table;
}
namespace {

MetricSummary summarise(const std::vector<double>& v) {
  MetricSummary s;
  s.n = int(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  double sq = 0;
  for (double x : v) sq += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(sq / double(v.size()));
  return s;
}

QualityGroup quality_group(const std::string& name, const std::vector<const ink::Interaction*>& xs,
                           const FilterOptions& filter) {
  QualityGroup g;
  g.name = name;
  g.interactions = int(xs.size());
  std::vector<double> pen, vol, disp;
  for (const auto* x : xs) {
    if (x->review.status == ink::ReviewStatus::Rejected && x->review.reviewer == kSynthesisReviewer)
      for (const auto& k : synthesis_failure_kinds(x->review.comment)) g.synthesis_rejected[k]++;
    if (!x->quality) continue;
    g.with_metrics++;
    const auto failed = filter_failed_criteria(*x->quality, filter);
    if (failed.empty()) g.passing_filter++;
    for (const auto& k : failed) g.failed_criteria[k]++;
    if (const auto* m = x->quality->find("penetration_depth")) pen.push_back(m->value);
    if (const auto* m = x->quality->find("intersection_volume")) vol.push_back(m->value);
    if (const auto* m = x->quality->find("sim_displacement")) disp.push_back(m->value);
  }
  g.penetration_depth_cm = summarise(pen);
  g.intersection_volume_cm3 = summarise(vol);
  g.sim_displacement_cm = summarise(disp);
  return g;
}

}  // namespace

std::vector<std::string> synthesis_failure_kinds(const std::string& failure) {
  std::vector<std::string> kinds;
  auto has = [&](const char* w) { return failure.find(w) != std::string::npos; };
  if (has("penetrates")) kinds.push_back("penetrates");
  if (has("regions in contact")) kinds.push_back("too few contacts");
  if (has("joint limits")) kinds.push_back("joint limits");
  if (has("other hand") || has("giver")) kinds.push_back("hands too close");
  if (kinds.empty() && !failure.empty()) kinds.push_back("other");
  return kinds;
}
ReportData summarise_repository(const repo::Repository& repo, const FilterOptions& filter) {
  ReportData d;
  const auto objects = repo.find_objects();
  const auto interactions = repo.find_interactions();
  auto& c = d.counts;
  c.objects = int(objects.size());
  std::map<std::string, std::string> category_of;
  std::set<std::string> scans;  // objects not from the procedural library
  for (const auto& o : objects) {
    c.per_category[o.category].objects++;
    category_of[o.id] = o.category;
    if (o.source != oak::Source::Procedural) scans.insert(o.id);
  }
  c.categories = int(c.per_category.size());
  for (ink::Intent i : all_intents()) {
    c.source_per_intent[ink::intent_name(i)] = 0;
    c.transferred_per_intent[ink::intent_name(i)] = 0;
  }
  std::set<std::string> source_objects;
  std::set<std::pair<std::string, std::vector<double>>> distinct;
  std::vector<const ink::Interaction*> src, dst, scan_src, scan_dst;
  for (const auto& x : interactions) {
    c.interactions++;
    c.per_provenance[ink::provenance_name(x.provenance.kind)]++;
    CategoryCounts& cc = c.per_category[category_of.count(x.object_id) ? category_of[x.object_id] : x.category];
    if (is_transferred(x)) {
      c.transferred_interactions++;
      cc.transferred_interactions++;
      c.transferred_per_intent[ink::intent_name(x.intent)]++;
      dst.push_back(&x);
      if (scans.count(x.object_id)) scan_dst.push_back(&x);
    } else {
      c.source_interactions++;
      cc.source_interactions++;
      c.source_per_intent[ink::intent_name(x.intent)]++;
      source_objects.insert(x.object_id);
      src.push_back(&x);
      if (scans.count(x.object_id)) scan_src.push_back(&x);
    }
    // Distinct: the object, the side and the 61 hand parameters.
    std::vector<double> key(x.hand.pose.data(), x.hand.pose.data() + 48);
    key.insert(key.end(), x.hand.shape.data(), x.hand.shape.data() + 10);
    key.insert(key.end(), x.hand.tsl.data(), x.hand.tsl.data() + 3);
    key.push_back(x.hand.side == hand::Side::Left ? 1.0 : 0.0);
    distinct.emplace(x.object_id, std::move(key));
  }
  for (const auto& id : source_objects)
    if (category_of.count(id)) c.per_category[category_of[id]].source_objects++;
  c.distinct_interactions = int(distinct.size());
  c.handover_pairs = int(repo.handover_pairs().size());
  d.source = quality_group("source", src, filter);
  d.transferred = quality_group("transferred", dst, filter);
  d.scan_source = quality_group("source on scans", scan_src, filter);
  d.scan_transferred = quality_group("transferred to scans", scan_dst, filter);
  for (const auto& name : stage_order()) {
    const auto rec = repo.info("build.stage." + name);
    if (!rec) continue;
    StageTiming t;
    t.stage = name;
    const json j = json::parse(*rec, nullptr, false);
    if (j.is_object()) {
      t.seconds = j.value("seconds", 0.0);
      t.finished_at = j.value("finished_at", std::string());
      if (j.contains("counts")) t.counts = j["counts"];
    }
    d.stages.push_back(std::move(t));
  }
  return d;
}
}  // namespace oakink::pipeline
