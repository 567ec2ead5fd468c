// Quality of the synthesised source grasps, as the ink stage of `oakink build-repo` makes them:
// the same objects (each category's library object 0), intents, seeds (seed + intent index),
// grasps per intent, synthesis options and repository metrics (gravity -z), then the report's
// quality group and failure breakdown, one line per grasp, and the time per grasp. Quick to
// rerun while the synthesis changes; the build-repo report is the measurement of record.
//   bench_synth_quality [--work DIR] [--categories a,b] [--grasps 3] [--seed 0] [--per-grasp]
//                       [--candidates N] [--max-candidates M] [--contact-depth-mm D]   (synthesis options to compare)
//                       [--shift-um U]
// --shift-um U (default 1; 0: off): every grasp simulated again with its hand moved U um along
// x, y and z in turn. The simulation is chaotic for a marginal grasp (1 um can turn 1.9 cm
// into 5.7 cm), and the ranking of candidates keeps the best of several simulations, so the
// pass rate of the shifted hands says how much of the stored one is luck.
// DIR (default: a new temporary folder) receives the repository; it must not exist yet.
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/pipeline/report.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/repo/importers.hpp"

using namespace oakink;
namespace fs = std::filesystem;

namespace {

double metric(const ink::Interaction& x, const char* name) {
  if (!x.quality) return std::nan("");
  const ink::Metric* m = x.quality->find(name);
  return m ? m->value : std::nan("");
}

}  // namespace

int main(int argc, char** argv) try {
  std::string work;
  std::vector<std::string> categories{"mug", "knife", "cylinder bottle", "trigger sprayer", "hammer", "teapot"};
  int grasps = 3;
  std::uint64_t seed = 0;
  bool per_grasp = false;
  double shift_um = 1;
  ink::SynthesisOptions synthesis;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(k + " needs a value");
      return argv[++i];
    };
    if (k == "--work") work = next();
    else if (k == "--categories") categories = bench::split_commas(next());
    else if (k == "--grasps") grasps = std::stoi(next());
    else if (k == "--seed") seed = std::stoull(next());
    else if (k == "--per-grasp") per_grasp = true;
    else if (k == "--candidates") synthesis.candidates = std::stoi(next());
    else if (k == "--max-candidates") synthesis.max_candidates = std::stoi(next());
    else if (k == "--contact-depth-mm") synthesis.contact_depth_m = std::stod(next()) / 1000;
    else if (k == "--shift-um") shift_um = std::stod(next());
    else throw std::runtime_error("unknown option " + k);
  }
  if (work.empty()) work = (fs::temp_directory_path() / ("oakink-synth-quality-" + std::to_string(getpid()))).string();
  if (fs::exists(work)) throw std::runtime_error(work + " exists; give a new folder");
  const auto t0 = std::chrono::steady_clock::now();
  repo::Repository r = repo::Repository::open(work, repo::OpenMode::Create);
  repo::ProceduralImport p;
  p.per_category = 1;
  p.seed = seed;
  p.categories = categories;
  repo::import_procedural(r, p);
  double synth_ms = 0, metrics_s = 0;
  int synthesised = 0;
  const std::vector<std::string> intents{"use", "hold", "lift-up", "hand-out"};
  for (const auto& cat : categories)
    for (std::size_t i = 0; i < intents.size(); ++i) {
      pipeline::SynthBatchOptions s;  // as build-repo's ink stage
      s.category = cat;
      s.intents = {intents[i]};
      s.per_object = grasps;
      s.seed = seed + i;
      s.progress = false;
      s.synthesis = synthesis;
      const pipeline::SynthBatchReport rep = pipeline::synthesise_into(r, s);
      synth_ms += rep.synthesis_ms;
      synthesised += rep.synthesised;
      metrics_s += rep.metrics.seconds;
    }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const pipeline::ReportData d = pipeline::summarise_repository(r);
  const pipeline::QualityGroup& g = d.source;
  if (per_grasp) {
    std::printf("| grasp | synthesis | penetration (cm) | volume (cm3) | displacement (cm) | contact | filter |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    for (const auto& x : r.find_interactions()) {
      const bool rejected = x.review.status == ink::ReviewStatus::Rejected;
      const std::string why = x.quality ? pipeline::filter_failure(*x.quality) : "no metrics";
      std::printf("| %s | %s | %.3f | %.3f | %.2f | %.0f | %s |\n", x.id.c_str(),
                  rejected ? x.review.comment.c_str() : "ok", metric(x, "penetration_depth"),
                  metric(x, "intersection_volume"), metric(x, "sim_displacement"), metric(x, "in_contact"),
                  why.empty() ? "pass" : why.c_str());
    }
  }
  auto count = [](const std::map<std::string, int>& m, const char* k) {
    const auto it = m.find(k);
    return it == m.end() ? 0 : it->second;
  };
  std::printf("\n| grasps | passing filter | penetration (cm) | volume (cm3) | displacement mean / std (cm) |\n");
  std::printf("|---|---|---|---|---|\n");
  std::printf("| %d | %d (%.1f%%) | %.3f | %.3f | %.2f / %.2f |\n", g.with_metrics, g.passing_filter,
              100 * g.passing_share(), g.penetration_depth_cm.mean, g.intersection_volume_cm3.mean,
              g.sim_displacement_cm.mean, g.sim_displacement_cm.std);
  std::printf("\nfailing the filter: no contact %d, penetration %d, displacement %d; synthesis rejected: penetrates %d, "
              "too few contacts %d, joint limits %d, hands too close %d, other %d\n",
              count(g.failed_criteria, "no contact"), count(g.failed_criteria, "penetration"),
              count(g.failed_criteria, "displacement"), count(g.synthesis_rejected, "penetrates"),
              count(g.synthesis_rejected, "too few contacts"), count(g.synthesis_rejected, "joint limits"),
              count(g.synthesis_rejected, "hands too close"), count(g.synthesis_rejected, "other"));
  if (shift_um > 0) {
    // Per category: grasps, passing as stored, passing shifted (mean over x, y, z), mean shifted displacement.
    std::map<std::string, std::array<double, 4>> per_category;
    const ink::OwnedHandLayers hands = ink::hand_layers_from_spec("open");
    for (const auto& listed : r.find_objects()) {
      const oak::Object o = r.load_object(listed.id);
      const metrics::GraspEvaluator evaluator(o.mesh, pipeline::repository_metrics_options());
      for (const auto& x : r.find_interactions({.object_id = o.id, .category = "", .intent = "", .provenance = "synthesised"})) {
        if (!x.quality) continue;
        const geom::Mesh hand = ink::hand_mesh(hands.get().get(x.hand.side), x.hand);
        auto& c = per_category[o.category];
        c[0] += 1;
        c[1] += pipeline::filter_failure(*x.quality).empty();
        for (int axis = 0; axis < 3; ++axis) {
          geom::Mesh moved = hand;
          moved.V.col(axis).array() += shift_um * 1e-6;
          const metrics::GraspMetrics m = evaluator.evaluate(moved);
          c[2] += pipeline::filter_failure(pipeline::to_quality(m)).empty() / 3.0;
          c[3] += m.sim_displacement_cm / 3.0;
        }
      }
    }
    std::array<double, 4> all{};
    std::printf("\nthe hands moved %g um along x, y, z in turn (means over the three):\n", shift_um);
    std::printf("| category | grasps | passing as stored | passing moved | displacement moved (cm) |\n|---|---|---|---|---|\n");
    for (const auto& [cat, c] : per_category) {
      std::printf("| %s | %.0f | %.0f | %.1f | %.2f |\n", cat.c_str(), c[0], c[1], c[2], c[3] / c[0]);
      for (int i = 0; i < 4; ++i) all[std::size_t(i)] += c[std::size_t(i)];
    }
    std::printf("| all | %.0f | %.0f (%.1f%%) | %.1f (%.1f%%) | %.2f |\n", all[0], all[1], 100 * all[1] / all[0], all[2],
                100 * all[2] / all[0], all[3] / all[0]);
  }
  std::printf("time: %d grasps synthesised, %.1f ms per grasp (synthesis), metrics %.1f s, all %.1f s; repository %s\n",
              synthesised, synthesised ? synth_ms / synthesised : 0.0, metrics_s, seconds, work.c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_synth_quality: %s\n", e.what());
  return 1;
}
