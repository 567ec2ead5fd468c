// Quality of the synthesised source grasps, as the ink stage of `oakink build-repo` makes them:
// the same objects (each category's library object 0), intents, seeds (seed + intent index),
// grasps per intent, synthesis options and repository metrics (gravity -z), then the report's
// quality group and failure breakdown, one line per grasp, and the time per grasp. Quick to
// rerun while the synthesis changes; the build-repo report is the measurement of record.
//   bench_synth_quality [--work DIR] [--categories a,b] [--grasps 3] [--seed 0] [--per-grasp]
//                       [--objects 1] [--intents use,hold,lift-up,hand-out]   (objects per category)
//                       [--candidates N] [--max-candidates M] [--contact-depth-mm D]   (synthesis options to compare)
//                       [--penetration-weight W] [--second-pass-weight W] [--through-weight W] [--no-fingers-through]
//                       [--shift-um U] [--coarse-hand V1,V2,...]
// --shift-um U (default 1; 0: off): every grasp simulated again with its hand moved U um along
// x, y and z in turn. The simulation is chaotic for a marginal grasp (1 um can turn 1.9 cm
// into 5.7 cm), and the ranking of candidates keeps the best of several simulations, so the
// pass rate of the shifted hands says how much of the stored one is luck.
// --coarse-hand V1,V2 (default off): every grasp simulated again with a coarser collision hand,
// the closed hand decimated to V vertices (quadric edge collapse), beside the same hands moved
// 1 um: the change in displacement and pass share, and the simulation's time and triangle tests.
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
#include "moved_check.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/metrics/close_holes.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/metrics/simulation.hpp"
#include "oakink/oak/decimate.hpp"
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
  std::vector<int> coarse_vertices;
  ink::SynthesisOptions synthesis;
  int objects = 1;  // per category
  std::vector<std::string> intents{"use", "hold", "lift-up", "hand-out"};
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(k + " needs a value");
      return argv[++i];
    };
    if (k == "--work") work = next();
    else if (k == "--categories") categories = bench::split_commas(next());
    else if (k == "--grasps") grasps = std::stoi(next());
    else if (k == "--objects") objects = std::stoi(next());
    else if (k == "--intents") intents = bench::split_commas(next());
    else if (k == "--seed") seed = std::stoull(next());
    else if (k == "--per-grasp") per_grasp = true;
    else if (k == "--candidates") synthesis.candidates = std::stoi(next());
    else if (k == "--max-candidates") synthesis.max_candidates = std::stoi(next());
    else if (k == "--contact-depth-mm") synthesis.contact_depth_m = std::stod(next()) / 1000;
    else if (k == "--penetration-weight") synthesis.penetration_weight = std::stod(next());
    else if (k == "--second-pass-weight") synthesis.second_pass_penetration_weight = std::stod(next());
    else if (k == "--through-weight") synthesis.through_weight = std::stod(next());
    else if (k == "--no-fingers-through") synthesis.fingers_through = false;
    else if (k == "--shift-um") shift_um = std::stod(next());
    else if (k == "--coarse-hand")
      for (const auto& v : bench::split_commas(next())) coarse_vertices.push_back(std::stoi(v));
    else throw std::runtime_error("unknown option " + k);
  }
  if (work.empty()) work = (fs::temp_directory_path() / ("oakink-synth-quality-" + std::to_string(getpid()))).string();
  if (fs::exists(work)) throw std::runtime_error(work + " exists; give a new folder");
  const auto t0 = std::chrono::steady_clock::now();
  repo::Repository r = repo::Repository::open(work, repo::OpenMode::Create);
  repo::ProceduralImport p;
  p.per_category = objects;
  p.seed = seed;
  p.categories = categories;
  repo::import_procedural(r, p);
  double synth_ms = 0, metrics_s = 0;
  int synthesised = 0;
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
        const bench::MovedCheck moved = bench::moved_check(evaluator, hand, shift_um * 1e-6);
        c[2] += moved.passing;
        c[3] += moved.displacement_cm;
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
  if (!coarse_vertices.empty()) {
    // Rows: the hand as given, the same moved 1 um along x (the simulation's own noise), then
    // each coarse hand. Sums: |change in displacement| against the hand as given, passing the
    // filter, simulation ms, triangle tests, decimation ms.
    struct Row {
      std::string name;
      double abs_change = 0, max_change = 0, passing = 0, sim_ms = 0, tests = 0, decimate_ms = 0, disp = 0;
      int n = 0, faces = 0;
    };
    std::vector<Row> rows{{.name = "hand as given"}, {.name = "moved 1 um (noise)"}};
    for (const int v : coarse_vertices) rows.push_back({.name = "decimated to " + std::to_string(v) + " vertices"});
    const ink::OwnedHandLayers hands = ink::hand_layers_from_spec("open");
    for (const auto& listed : r.find_objects()) {
      const oak::Object o = r.load_object(listed.id);
      const metrics::MetricsOptions mo = pipeline::repository_metrics_options();
      const metrics::GraspEvaluator evaluator(o.mesh, mo);
      const metrics::GraspSimulator sim(evaluator.collision_object(), mo.simulation);
      // The geometric metrics for the filter; the rows below are the only simulations.
      metrics::MetricsOptions geometric_options = mo;
      geometric_options.simulate = false;
      const metrics::GraspEvaluator geometric(o.mesh, geometric_options);
      for (const auto& x : r.find_interactions({.object_id = o.id, .category = "", .intent = "", .provenance = "synthesised"})) {
        if (!x.quality) continue;
        const geom::Mesh hand = ink::hand_mesh(hands.get().get(x.hand.side), x.hand);
        const metrics::GraspMetrics base = geometric.evaluate(hand);
        double reference = 0;
        for (std::size_t k = 0; k < rows.size(); ++k) {
          geom::Mesh h = hand;
          double dec_ms = 0;
          if (k == 1) h.V.col(0).array() += 1e-6;
          if (k >= 2) {
            const auto t = std::chrono::steady_clock::now();
            oak::DecimateOptions dec;
            dec.target_vertices = coarse_vertices[k - 2];
            dec.keep_label_boundaries = false;
            h = oak::decimate(metrics::close_holes_fan(hand), dec);
            dec_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
          }
          const metrics::SimulationResult s = sim.simulate(h);
          if (k == 0) reference = s.displacement_cm;
          metrics::GraspMetrics m = base;
          m.sim_displacement_cm = s.displacement_cm;
          Row& row = rows[k];
          row.n += 1;
          row.faces = h.num_faces();
          row.abs_change += std::abs(s.displacement_cm - reference);
          row.max_change = std::max(row.max_change, std::abs(s.displacement_cm - reference));
          row.passing += pipeline::filter_failure(pipeline::to_quality(m)).empty();
          row.sim_ms += s.time_ms;
          row.tests += double(s.triangle_tests);
          row.decimate_ms += dec_ms;
          row.disp += s.displacement_cm;
        }
      }
    }
    std::printf("\ncollision hands (one simulation per grasp; changes against the hand as given):\n");
    std::printf("| hand | faces | displacement mean (cm) | mean / max change (cm) | passing | simulation (ms) | triangle tests | decimation (ms) |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& row : rows)
      std::printf("| %s | %d | %.3f | %.3f / %.2f | %.0f of %d | %.1f | %.0f | %.2f |\n", row.name.c_str(), row.faces,
                  row.disp / row.n, row.abs_change / row.n, row.max_change, row.passing, row.n, row.sim_ms / row.n,
                  row.tests / row.n, row.decimate_ms / row.n);
  }
  std::printf("time: %d grasps synthesised, %.1f ms per grasp (synthesis), metrics %.1f s, all %.1f s; repository %s\n",
              synthesised, synthesised ? synth_ms / synthesised : 0.0, metrics_s, seconds, work.c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_synth_quality: %s\n", e.what());
  return 1;
}
