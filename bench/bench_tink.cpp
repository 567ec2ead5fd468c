// Tink measurements on the procedural object library (issue 6): per category a small DeepSdf
// trained on a few objects, source grasps synthesised on some of them (intents use / hold),
// each transferred to every other object of the category and compared on the same pairs with
// two baselines: direct pose copy (the source parameters unchanged on the target) and the
// same objective solved with Adam (1,500 iterations, Tink's solver). Quality from
// metrics::GraspEvaluator; times split into path / mapping / refinement.
//
//   bench_tink --work DIR [--out FILE] [--categories mug,can,...] [--objects 5] [--sources 2]
//              [--grasps 2] [--steps 800] [--resolution 48] [--coarse 2] [--no-adam]
//              [--penetration-weight W] [--contact-weight W] [--non-tip-weight W]
//              [--max-iterations N] [--tolerance T] [--continuation 1,4,16] [--object-penetration-weight W]
//              [--object-samples N] [--threads T]
//              [--no-resolution-study]
//
// Trained models and decoded paths are cached under DIR (reruns skip training and decoding;
// the uncached path time of the first run is kept in DIR/<category>/path_times.json).
// Progress goes to stderr, the Markdown tables to stdout and --out.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/ink/synthesis.hpp"
#include "oakink/learn/learn.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/tink/transfer.hpp"

using namespace oakink;
namespace fs = std::filesystem;

namespace {

using bench::Clock;
using bench::since;

struct Args {
  std::string work = "/tmp/oakink-bench-tink";
  std::string out;
  std::vector<std::string> categories = {"mug", "can", "cylinder bottle", "cup"};
  int objects = 5, sources = 2, grasps = 2, steps = 800, resolution = 48, coarse = 2;
  int threads = 1;  // path shapes decoded and mapping steps prepared at once, per pair
  bool adam = true;
  bool resolution_study = true;  // the path-resolution table (4 more paths per category)
  tink::RefineOptions refine;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("option " + k + " needs a value");
      return argv[++i];
    };
    if (k == "--work") a.work = next();
    else if (k == "--out") a.out = next();
    else if (k == "--categories") a.categories = bench::split_commas(next());
    else if (k == "--objects") a.objects = std::stoi(next());
    else if (k == "--sources") a.sources = std::stoi(next());
    else if (k == "--grasps") a.grasps = std::stoi(next());
    else if (k == "--steps") a.steps = std::stoi(next());
    else if (k == "--resolution") a.resolution = std::stoi(next());
    else if (k == "--coarse") a.coarse = std::stoi(next());
    else if (k == "--threads") a.threads = std::stoi(next());
    else if (k == "--no-adam") a.adam = false;
    else if (k == "--no-resolution-study") a.resolution_study = false;
    else if (k == "--penetration-weight") a.refine.penetration_weight = std::stod(next());
    else if (k == "--contact-weight") a.refine.contact_weight = std::stod(next());
    else if (k == "--non-tip-weight") a.refine.non_tip_anchor_weight = std::stod(next());
    else if (k == "--max-iterations") a.refine.max_iterations = std::stoi(next());
    else if (k == "--tolerance") a.refine.tolerance = std::stod(next());
    else if (k == "--object-penetration-weight") a.refine.object_penetration_weight = std::stod(next());
    else if (k == "--object-samples") a.refine.object_samples = std::stoi(next());
    else if (k == "--continuation") {
      a.refine.penetration_continuation.clear();
      for (const auto& f : bench::split_commas(next())) a.refine.penetration_continuation.push_back(std::stod(f));
    }
    else throw std::runtime_error("unknown option " + k);
  }
  if (a.objects < 2 || a.sources < 1 || a.sources >= a.objects || a.grasps < 1)
    throw std::runtime_error("need --objects >= 2, 1 <= --sources < --objects, --grasps >= 1");
  return a;
}

std::string slug(std::string s) {
  std::replace(s.begin(), s.end(), ' ', '_');
  return s;
}

// Quality of one hand on one target.
struct Quality {
  double contact_mm = 0, penetration_cm = 0, volume_cm3 = 0, sim_cm = 0;
  bool in_contact = false, pass = false;
};

Quality judge(const tink::Refiner& refiner, const metrics::GraspEvaluator& evaluator, const hand::HandLayer& layer,
              const ink::HandParams& hand, const ink::HandParams& prior, const tink::ContactPoints& mapped) {
  Quality q;
  refiner.energy(hand, prior, mapped, &q.contact_mm);
  const metrics::GraspMetrics m = evaluator.evaluate(ink::hand_mesh(layer, hand));
  q.penetration_cm = m.penetration_depth_cm;
  q.volume_cm3 = m.intersection_volume_cm3;
  q.sim_cm = m.sim_displacement_cm;
  q.in_contact = m.in_contact;
  q.pass = m.in_contact && m.penetration_depth_cm <= 0.5 && m.sim_displacement_cm <= 2.0;
  return q;
}

struct Stats {
  int n = 0, passed = 0;
  double contact = 0, pen = 0, vol = 0, sim = 0, seconds = 0;
  void add(const Quality& q, double s) {
    ++n;
    passed += q.pass;
    contact += q.contact_mm;
    pen += q.penetration_cm;
    vol += q.volume_cm3;
    sim += std::isfinite(q.sim_cm) ? q.sim_cm : 0;
    seconds += s;
  }
};

// How the LM refinements ended (RefineReport::termination) and the penetration they left (the
// refiner's grid, mm).
struct Terminations {
  int n = 0, converged = 0, no_step = 0, limit = 0, other = 0, deeper_than_1mm = 0;
  double iterations = 0, penetration_mm = 0;
  void add(const tink::RefineReport& r) {
    ++n;
    const std::string& t = r.termination;
    if (t.rfind("converged", 0) == 0) ++converged;
    else if (t.rfind("no step", 0) == 0) ++no_step;
    else if (t.rfind("iteration limit", 0) == 0) ++limit;
    else ++other;
    iterations += r.iterations;
    penetration_mm += r.penetration_mm_after;
    deeper_than_1mm += r.penetration_mm_after > 1.0;
  }
  void add(const Terminations& o) {
    n += o.n, converged += o.converged, no_step += o.no_step, limit += o.limit, other += o.other,
        deeper_than_1mm += o.deeper_than_1mm, iterations += o.iterations, penetration_mm += o.penetration_mm;
  }
  std::string row(const std::string& name) const {
    const double d = std::max(1, n);
    char buf[320];
    std::snprintf(buf, sizeof buf, "| %s | %d | %.0f%% | %.0f%% | %.0f%% | %.0f%% | %.1f | %.2f | %.0f%% |\n",
                  name.c_str(), n, 100.0 * converged / d, 100.0 * no_step / d, 100.0 * limit / d, 100.0 * other / d,
                  iterations / d, penetration_mm / d, 100.0 * deeper_than_1mm / d);
    return buf;
  }
};

std::string row(const std::string& name, const std::string& method, const Stats& s) {
  char buf[256];
  const double n = std::max(1, s.n);
  std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.2f | %.3f | %.2f | %.2f | %.0f%% | %.3f |\n", name.c_str(),
                method.c_str(), s.n, s.contact / n, s.pen / n, s.vol / n, s.sim / n, 100.0 * s.passed / n,
                s.seconds / n);
  return buf;
}

struct Timing {
  int pairs = 0, transfers = 0;
  double path_uncached = 0, path_cached = 0, map_prepare = 0, map_grasp = 0, sdf = 0, refine = 0, adam = 0;
  double contact = 0;  // source contact computation
};

}  // namespace

int main(int argc, char** argv) try {
  const Args args = parse(argc, argv);
  fs::create_directories(args.work);
  const hand::HandLayer layer(hand::open_hand(hand::Side::Right));
  const ink::HandLayers layers{&layer, nullptr};
  const auto t_all = Clock::now();

  std::string quality_rows, timing_rows, resolution_rows, termination_rows;
  Terminations all_ends;
  std::map<std::string, Stats> overall;
  Timing total;
  for (const std::string& cat : args.categories) {
    const std::string dir = args.work + "/" + slug(cat);
    fs::create_directories(dir);
    std::fprintf(stderr, "[%6.0f s] %s: generating %d objects\n", since(t_all), cat.c_str(), args.objects);
    std::vector<oak::Object> objects;
    for (int i = 0; i < args.objects; ++i)
      objects.push_back(oak::generate_object(cat, oak::instance_seed(0, cat, i), {.id = "", .target_vertices = 3000}));
    // The category's DeepSdf (cached).
    const std::string model_path = dir + "/model-" + std::to_string(args.steps) + ".oaksdf";
    learn::DeepSdf model;
    double train_s = 0;
    if (fs::exists(model_path)) {
      model = learn::DeepSdf::load(model_path);
    } else {
      std::vector<const geom::Mesh*> meshes;
      for (const auto& o : objects) meshes.push_back(&o.mesh);
      const learn::Normalization norm = learn::category_normalization(meshes);
      std::vector<learn::SdfSamples> samples;
      for (std::size_t i = 0; i < objects.size(); ++i)
        samples.push_back(learn::sample_sdf(objects[i].mesh, norm, {.count = 30000, .seed = i}, objects[i].id));
      learn::TrainOptions t;
      t.steps = args.steps;
      t.samples_per_shape = 1024;
      t.lr_decay_every = std::max(1, args.steps * 2 / 5);
      t.progress = false;
      const auto t0 = Clock::now();
      std::fprintf(stderr, "[%6.0f s] %s: training %d steps\n", since(t_all), cat.c_str(), args.steps);
      const learn::TrainReport rep = model.train(samples, norm, t);
      train_s = since(t0);
      std::fprintf(stderr, "[%6.0f s] %s: %s\n", since(t_all), cat.c_str(), rep.summary().c_str());
      model.save(model_path);
    }
    // Uncached path times of earlier runs.
    const std::string times_path = dir + "/path_times.json";
    nlohmann::json path_times = nlohmann::json::object();
    if (fs::exists(times_path)) std::ifstream(times_path) >> path_times;

    // Per target: refiner (SDF grid) and evaluator, built once.
    std::vector<std::unique_ptr<tink::Refiner>> refiners, centroid_refiners;
    std::vector<std::unique_ptr<metrics::GraspEvaluator>> evaluators;
    Timing tm;
    for (const auto& o : objects) {
      refiners.push_back(std::make_unique<tink::Refiner>(layer, o.mesh, args.refine));
      tm.sdf += refiners.back()->build_seconds();
      tink::RefineOptions eq4 = args.refine;
      eq4.centroids_on_surface = false;
      centroid_refiners.push_back(std::make_unique<tink::Refiner>(layer, o.mesh, eq4));
      evaluators.push_back(std::make_unique<metrics::GraspEvaluator>(o.mesh));
    }
    std::map<std::string, Stats> stats;
    Terminations ends;
    int failed_paths = 0;
    for (int s = 0; s < args.sources; ++s) {
      const oak::Object& src = objects[std::size_t(s)];
      // Source grasps.
      ink::SynthesisOptions so;
      so.num_grasps = args.grasps;
      so.seed = std::uint64_t(s);
      const ink::GraspSynthesizer synth(layer, src, so);
      std::vector<ink::Interaction> grasps;
      for (const char* intent : {"use", "hold"}) {
        try {
          for (auto& r : synth.synthesise(intent))
            if (r.report.success) grasps.push_back(r.interaction);
            else std::fprintf(stderr, "  %s %s grasp %d failed: %s\n", src.id.c_str(), intent, r.report.index,
                              r.report.failure.c_str());
        } catch (const std::exception& e) {
          std::fprintf(stderr, "  %s: no %s grasps (%s)\n", src.id.c_str(), intent, e.what());
        }
      }
      std::fprintf(stderr, "[%6.0f s] %s: source %s, %zu successful grasps\n", since(t_all), cat.c_str(),
                   src.id.c_str(), grasps.size());
      if (grasps.empty()) continue;
      // Source contact per grasp (on the source object's vertices).
      std::vector<tink::ContactPoints> contacts;
      for (const auto& g : grasps) {
        const auto t0 = Clock::now();
        contacts.push_back(tink::contact_points(src.mesh, ink::interaction_contact(layers, g, src.mesh)));
        tm.contact += since(t0);
        stats["source grasp, own object"].add(
            judge(*refiners[std::size_t(s)], *evaluators[std::size_t(s)], layer, g.hand, g.hand, contacts.back()), 0);
      }
      for (int t = 0; t < args.objects; ++t) {
        if (t == s) continue;
        const oak::Object& dst = objects[std::size_t(t)];
        learn::PathOptions po;
        po.reconstruct.resolution = args.resolution;
        po.reconstruct.coarse_step = args.coarse;
        po.reconstruct.threads = args.threads;
        po.cache_dir = args.work + "/paths";
        learn::ShapePath path;
        try {
          path = learn::interpolation_path(model, model.code(s), model.code(t), po);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "  %s -> %s: no path (%s)\n", src.id.c_str(), dst.id.c_str(), e.what());
          ++failed_paths;
          continue;
        }
        if (!path.from_cache) path_times[path.key] = path.seconds;
        tm.path_uncached += path_times.value(path.key, path.seconds);
        tm.path_cached += path.from_cache ? path.seconds : 0;
        std::vector<geom::Mesh> shapes;
        for (const auto& m : path.meshes)
          if (m.num_faces() > 0) shapes.push_back(m);
        tink::MappingOptions mo;
        mo.threads = args.threads;
        const tink::ContactMapper mapper(src.mesh, shapes, dst.mesh, mo);
        tm.map_prepare += mapper.preparation().prepare_seconds;
        ++tm.pairs;
        const tink::Refiner& refiner = *refiners[std::size_t(t)];
        const metrics::GraspEvaluator& evaluator = *evaluators[std::size_t(t)];
        for (std::size_t g = 0; g < grasps.size(); ++g) {
          if (contacts[g].size() == 0) continue;
          const auto t0 = Clock::now();
          const tink::ContactPoints mapped = mapper.map(contacts[g]);
          tm.map_grasp += since(t0);
          ++tm.transfers;
          const ink::HandParams& init = grasps[g].hand;
          tink::RefineReport lm;
          const ink::HandParams tink_hand = refiner.refine(init, mapped, &lm);
          tm.refine += lm.seconds;
          ends.add(lm);
          stats["direct copy"].add(judge(refiner, evaluator, layer, init, init, mapped), 0);
          stats["Tink (LM)"].add(judge(refiner, evaluator, layer, tink_hand, init, mapped), lm.seconds);
          // The batch's selection (tink run): a deep transfer, or one holding much of the
          // object, re-solved from the source hand with the object-in-hand term; one failing the
          // filter also squeezed 1 and 2 degrees; the best kept. Its time is the LM's plus the
          // selection's (the re-solve and the metrics).
          const tink::Rerefine again{refiner, init, mapped};
          const tink::Selection sel = tink::select_by_metrics(layer, tink_hand, evaluator, {}, &again);
          stats["Tink (LM) + selection"].add(judge(refiner, evaluator, layer, sel.hand, init, mapped),
                                             lm.seconds + sel.seconds);
          tink::RefineReport lm4;
          const ink::HandParams eq4_hand = centroid_refiners[std::size_t(t)]->refine(init, mapped, &lm4);
          stats["Tink (LM), eq. 4 centroids"].add(judge(refiner, evaluator, layer, eq4_hand, init, mapped), lm4.seconds);
          if (args.adam) {
            tink::RefineReport ad;
            const ink::HandParams adam_hand = refiner.refine_adam(init, mapped, &ad);
            tm.adam += ad.seconds;
            stats["Adam 1500"].add(judge(refiner, evaluator, layer, adam_hand, init, mapped), ad.seconds);
          }
        }
        std::fprintf(stderr, "[%6.0f s] %s: %s -> %s done (path %.1f s%s)\n", since(t_all), cat.c_str(),
                     src.id.c_str(), dst.id.c_str(), path.seconds, path.from_cache ? ", cached" : "");
      }
    }
    std::ofstream(times_path) << path_times.dump(1);
    if (failed_paths) std::fprintf(stderr, "  %s: %d pairs without a path\n", cat.c_str(), failed_paths);
    for (const char* m : {"source grasp, own object", "direct copy", "Adam 1500", "Tink (LM), eq. 4 centroids", "Tink (LM)",
                          "Tink (LM) + selection"}) {
      if (!stats.count(m)) continue;
      quality_rows += row(cat, m, stats[m]);
      const Stats& s = stats[m];
      Stats& o = overall[m];
      o.n += s.n, o.passed += s.passed, o.contact += s.contact, o.pen += s.pen, o.vol += s.vol, o.sim += s.sim,
          o.seconds += s.seconds;
    }
    char buf[512];
    const double P = std::max(1, tm.pairs), T = std::max(1, tm.transfers);
    std::snprintf(buf, sizeof buf,
                  "| %s | %d | %d | %.0f | %.2f | %.3f | %.3f | %.4f | %.3f | %.3f | %.2f |\n", cat.c_str(), tm.pairs,
                  tm.transfers, train_s, tm.path_uncached / P, tm.path_cached / P, tm.map_prepare / P, tm.map_grasp / T,
                  tm.sdf / double(args.objects), tm.refine / T, tm.adam / T);
    timing_rows += buf;
    total.pairs += tm.pairs, total.transfers += tm.transfers, total.path_uncached += tm.path_uncached,
        total.path_cached += tm.path_cached, total.map_prepare += tm.map_prepare, total.map_grasp += tm.map_grasp,
        total.sdf += tm.sdf, total.refine += tm.refine, total.adam += tm.adam,
        total.contact += tm.contact;

    termination_rows += ends.row(cat);
    all_ends.add(ends);

    // Path resolution against mapping quality, on the first pair: mapped points of the
    // first grasp with this run's path against a resolution-64, coarse-step-2 path.
    if (args.resolution_study) {
      ink::SynthesisOptions so;
      so.num_grasps = 1;
      const ink::GraspSynthesizer synth(layer, objects[0], so);
      const auto g = synth.synthesise("hold");
      const tink::ContactPoints c =
          tink::contact_points(objects[0].mesh, ink::interaction_contact(layers, g[0].interaction, objects[0].mesh));
      std::vector<std::pair<int, int>> settings = {{64, 2}, {48, 2}, {48, 4}, {32, 2}};
      tink::ContactPoints ref;
      for (const auto& [res, step] : settings) {
        learn::PathOptions po;
        po.reconstruct.resolution = res;
        po.reconstruct.coarse_step = step;
        po.cache_dir = args.work + "/paths";
        learn::ShapePath path;
        try {
          path = learn::interpolation_path(model, model.code(0), model.code(1), po);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "  resolution %d / %d: no path (%s)\n", res, step, e.what());
          continue;
        }
        if (!path.from_cache) path_times[path.key] = path.seconds;
        std::vector<geom::Mesh> shapes;
        for (const auto& m : path.meshes)
          if (m.num_faces() > 0) shapes.push_back(m);
        const tink::ContactPoints mapped = tink::map_contact(c, objects[0].mesh, shapes, objects[1].mesh);
        if (ref.size() == 0) ref = mapped;
        double dev = 0;
        for (int i = 0; i < mapped.size(); ++i) dev += (mapped.points.row(i) - ref.points.row(i)).norm();
        tink::RefineReport lm;
        refiners[1]->refine(g[0].interaction.hand, mapped, &lm);
        std::snprintf(buf, sizeof buf, "| %s | %d / %d | %.2f | %.2f | %.2f | %.2f |\n", cat.c_str(), res, step,
                      path_times.value(path.key, path.seconds), 1000 * dev / std::max(1, mapped.size()),
                      lm.contact_error_mm_after, lm.penetration_mm_after);
        resolution_rows += buf;
      }
      std::ofstream(times_path) << path_times.dump(1);
    }
  }
  std::string md;
  md += "### Quality (same source-target pairs for every method)\n\n";
  md += "| category | method | transfers | contact error (mm) | penetration (cm) | intersection (cm^3) | sim. displacement (cm) | pass | refine time (s) |\n";
  md += "|---|---|---|---|---|---|---|---|---|\n";
  md += quality_rows;
  for (const char* m : {"source grasp, own object", "direct copy", "Adam 1500", "Tink (LM), eq. 4 centroids", "Tink (LM)",
                          "Tink (LM) + selection"})
    if (overall.count(m)) md += row("**all**", m, overall[m]);
  md += "\n### How the LM refinements end\n\n";
  md += "| category | transfers | converged (tolerance) | no step decreased the energy | iteration limit | other | iterations (mean) | penetration after (mm, grid, mean) | deeper than 1 mm |\n";
  md += "|---|---|---|---|---|---|---|---|---|\n";
  md += termination_rows;
  md += all_ends.row("**all**");
  md += args.threads == 1 ? "\n### Time (s, one thread unless noted)\n\n"
                          : "\n### Time (s; path and mapping prep on " + std::to_string(args.threads) +
                                " threads per pair, the rest on one)\n\n";
  md += "| category | pairs | transfers | training (s, once) | path uncached / pair | path cached / pair | mapping prep (ICP) / pair | mapping / grasp | SDF grid / target | LM / transfer | Adam / transfer |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  md += timing_rows;
  {
    const double P = std::max(1, total.pairs), T = std::max(1, total.transfers);
    const double targets = double(args.categories.size()) * args.objects;
    const double contact = total.contact / T;                          // per transfer
    const double mapping = total.map_prepare / T + total.map_grasp / T;  // ICP prep amortised over the pair
    const double sdf = total.sdf / T;                                  // grid amortised over its target
    const double refine = total.refine / T;
    const double fixed = contact + mapping + sdf + refine;
    char buf[1400];
    std::snprintf(buf, sizeof buf,
                  "\nPer transfer, all categories (%d transfers over %d source-target pairs, %.1f per pair): "
                  "source contact %.3f s; mapping %.3f s (the ICP preparation, %.3f s per pair, amortised over "
                  "the pair's grasps); SDF grid %.3f s per target (%.3f s amortised over the transfers onto it); "
                  "LM refinement %.3f s; path %.2f s per pair uncached (%.3f s amortised over the pair's grasps), "
                  "%.3f s from the cache.\n\n"
                  "**Tink per transfer: %.3f s with a cached path, %.3f s with the uncached path amortised over "
                  "the pair, %.2f s for a single grasp with an uncached path and its own SDF grid.** "
                  "Adam 1500 refinement alone: %.3f s per transfer.\n",
                  total.transfers, total.pairs, T / P, contact, mapping, total.map_prepare / P,
                  total.sdf / targets, sdf, refine, total.path_uncached / P, total.path_uncached / T,
                  total.path_cached / P, fixed + total.path_cached / T, fixed + total.path_uncached / T,
                  contact + total.map_prepare / P + total.map_grasp / T + total.sdf / targets + refine +
                      total.path_uncached / P,
                  total.adam / T);
    md += buf;
  }
  if (args.resolution_study) {
    md += "\n### Path resolution against mapping quality (first pair of each category, one hold grasp)\n\n";
    md += "| category | resolution / coarse step | path uncached (s) | mapped points vs res. 64 (mm, mean) | LM contact error (mm) | LM penetration (mm) |\n";
    md += "|---|---|---|---|---|---|\n";
    md += resolution_rows;
  }
  std::fputs(md.c_str(), stdout);
  if (!args.out.empty()) std::ofstream(args.out) << md;
  std::fprintf(stderr, "[%6.0f s] done\n", since(t_all));
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_tink: %s\n", e.what());
  return 1;
}
