// The synthetic capture benchmark of the annotation fit (docs/annotate.md section 4,
// docs/benchmarks.md): sequences simulated from a repository's grasps at several label noise
// and outlier levels, fitted by the full fit and its ablations, all scored against the truth
// in the same run:
//   full          LM, all terms, second-difference temporal term (the default)
//   rts           LM, all terms, the RTS smoother after the per-frame fits instead
//   per-frame     LM, all terms, no temporal stage
//   no E_sh       the default without the silhouette term
//   no E_intp     the default without the penetration term
//   triangulation DLT with outlier rejection only (joints, no hand model)
//   adam-300      the POEM protocol: the same per-frame energy, Adam, 300 iterations per frame
// Speed: frames per second of each fit over all sequences on the threads given.
//   bench_annotate --repo R [--sequences 4] [--frames 45] [--threads 2] [--work DIR] [--quick]
//                  [--levels 2:5,10:15]
// --quick: one noise level (2 px, 5 %), no ablation except triangulation and adam; --levels:
// these (noise px : outlier %) levels only (the ablations run at 2:5).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "oakink/annotate/capture.hpp"
#include "oakink/annotate/evaluate.hpp"
#include "oakink/annotate/fit.hpp"
#include "oakink/annotate/simulate.hpp"
#include "oakink/annotate/triangulate.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/ink/posed_hand.hpp"

using namespace oakink;
using namespace oakink::annotate;
namespace fs = std::filesystem;

namespace {

struct Variant {
  std::string name;
  FitOptions options;
  bool triangulation = false;
};

struct Row {
  std::string capture, variant;
  FrameScore mean;
  double jitter = NAN, fps = NAN;
};

// Fits and scores every sequence of a capture with one variant.
Row run_variant(const hand::HandLayer& layer, const std::vector<SimulatedSequence>& truth,
                std::vector<LoadedCapture>& loaded, const Variant& v, const std::string& capture) {
  EvalReport report;
  double seconds = 0;
  int frames = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    FitRecord rec;
    rec.fps = 30;
    const auto t0 = bench::Clock::now();
    if (v.triangulation) {
      for (std::size_t f = 0; f < loaded[i].input.keypoints.frames.size(); ++f) {
        const TriangulatedHand t = triangulate_hand(loaded[i].input.cameras, loaded[i].input.keypoints.views[f]);
        FitFrameRecord fr;
        fr.frame = loaded[i].input.keypoints.frames[f];
        fr.joints = t.X;
        for (int k = 0; k < 21; ++k) fr.joint_valid(k) = t.conf(k) > 0;
        fr.converged = true;
        if (f < loaded[i].object_poses.size()) fr.T_world_object = loaded[i].object_poses[f].T_world_object;
        rec.frames.push_back(fr);
      }
    } else {
      const SequenceFit fit = fit_sequence(layer, loaded[i].input, v.options);
      rec.shape = fit.shape;
      for (std::size_t f = 0; f < fit.frames.size(); ++f) {
        const FrameFit& ff = fit.frames[f];
        FitFrameRecord fr;
        fr.frame = ff.frame;
        fr.has_hand = true;
        fr.pose = ff.pose;
        fr.tsl = ff.tsl;
        fr.shape = fit.shape;
        fr.joints = ff.joints;
        fr.verts = ff.verts;
        fr.terms = ff.terms;
        fr.converged = ff.converged || v.options.solver == Solver::Adam;
        fr.too_few_views = ff.too_few_views;
        fr.interpolated = ff.interpolated;
        if (f < loaded[i].object_poses.size()) fr.T_world_object = loaded[i].object_poses[f].T_world_object;
        rec.frames.push_back(fr);
      }
    }
    seconds += bench::since(t0);
    frames += int(rec.frames.size());
    report.sequences.push_back(score_sequence(layer, truth[i], rec, loaded[i].object ? &*loaded[i].object : nullptr));
  }
  summarise(report);
  return {capture, v.name, report.overall.mean, report.overall.jitter_fit, frames / seconds};
}

std::string cell(double v, const char* fmt = "%.2f") {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

}  // namespace

int main(int argc, char** argv) try {
  std::string repo_dir, work;
  int sequences = 4, frames = 45, threads = 2;
  bool quick = false;
  std::string levels_arg;  // "2:5,10:15" = (noise px : outlier %) pairs
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw InvalidInputError(a + " needs a value");
      return argv[++i];
    };
    if (a == "--repo") repo_dir = next();
    else if (a == "--sequences") sequences = std::stoi(next());
    else if (a == "--frames") frames = std::stoi(next());
    else if (a == "--threads") threads = std::stoi(next());
    else if (a == "--work") work = next();
    else if (a == "--quick") quick = true;
    else if (a == "--levels") levels_arg = next();
    else throw InvalidInputError("unknown argument " + a);
  }
  if (repo_dir.empty()) throw InvalidInputError("bench_annotate needs --repo R (e.g. the default `oakink build-repo`)");
  if (work.empty()) work = (fs::temp_directory_path() / ("bench_annotate_" + std::to_string(::getpid()))).string();
  const repo::Repository r = repo::Repository::open(repo_dir);
  const std::vector<SimGrasp> grasps = grasps_for_simulation(r, sequences);
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec("open");
  const hand::HandLayer& layer = *layers.right;
  std::printf("bench_annotate: %zu sequences x %d frames x 4 views (848 x 480, masks), %d threads, repository %s\n",
              grasps.size(), frames, threads, repo_dir.c_str());

  std::vector<Variant> variants;
  auto add = [&](const std::string& name, auto&& edit, bool tri = false) {
    Variant v;
    v.name = name;
    v.options.threads = threads;
    edit(v.options);
    v.triangulation = tri;
    variants.push_back(v);
  };
  add("full (LM, second difference)", [](FitOptions&) {});
  if (!quick) {
    add("rts smoother", [](FitOptions& o) { o.temporal = Temporal::Rts; });
    add("per-frame (no temporal)", [](FitOptions& o) { o.temporal = Temporal::None; });
    add("no E_sh", [](FitOptions& o) { o.use_silhouette = false; });
    add("no E_intp", [](FitOptions& o) { o.use_penetration = false; });
  }
  add("triangulation only", [](FitOptions&) {}, true);
  add("adam-300 (POEM protocol)", [](FitOptions& o) { o.solver = Solver::Adam; });

  struct Level {
    double noise, outliers;
  };
  std::vector<Level> levels;
  if (!levels_arg.empty()) {
    for (const std::string& l : bench::split_commas(levels_arg)) {
      const auto colon = l.find(':');
      if (colon == std::string::npos) throw InvalidInputError("--levels takes noise:outlier% pairs, e.g. 2:5,10:15");
      levels.push_back({std::stod(l.substr(0, colon)), std::stod(l.substr(colon + 1)) / 100});
    }
  } else if (quick) levels = {{2, 0.05}};
  else
    for (double o : {0.0, 0.05, 0.15})
      for (double n : {0.0, 2.0, 5.0, 10.0}) levels.push_back({n, o});

  std::vector<Row> rows;
  std::vector<double> load_fps;  // reading keypoints, masks (PNG + distance transform), MoCap
  for (const Level& L : levels) {
    char name[64];
    std::snprintf(name, sizeof name, "%.0f px, %.0f %%", L.noise, 100 * L.outliers);
    SimulateOptions so;
    so.frames = frames;
    so.noise_px = L.noise;
    so.outliers = L.outliers;
    so.threads = threads;
    const std::string dir = work + "/cap_" + std::to_string(int(L.noise)) + "_" + std::to_string(int(100 * L.outliers));
    const auto t0 = bench::Clock::now();
    const std::vector<SimulatedSequence> truth = simulate_capture(layer, grasps, dir, so);
    const double sim_s = bench::since(t0);
    std::vector<LoadedCapture> loaded;
    const auto t1 = bench::Clock::now();
    for (const auto& s : truth) {
      CaptureFiles files = capture_files(dir + "/" + s.name);
      files.threads = threads;
      loaded.push_back(load_capture(files));
    }
    const double load_s = bench::since(t1);
    int load_frames = 0;
    for (const auto& l : loaded) load_frames += int(l.input.keypoints.frames.size());
    load_fps.push_back(load_frames / load_s);
    // The ablations at the level the goals are stated for; the full fit and the baselines at every level.
    const bool ablate = L.noise == 2 && L.outliers == 0.05;
    for (const Variant& v : variants) {
      const bool core = v.name.rfind("full", 0) == 0 || v.triangulation;
      if (!core && !ablate) continue;
      if (v.options.solver == Solver::Adam && !ablate) continue;
      rows.push_back(run_variant(layer, truth, loaded, v, name));
      const Row& x = rows.back();
      std::fprintf(stderr, "  %-10s %-30s MPJPE %s mm, %s frames/s\n", name, v.name.c_str(), cell(x.mean.mpjpe_mm).c_str(),
                   cell(x.fps, "%.1f").c_str());
    }
    std::fprintf(stderr, "  (simulated %s in %.1f s)\n", name, sim_s);
  }
  std::printf("\n| labels | fit | MPJPE mm | rel mm | PA-MPJPE mm | MPVPE mm | rel mm | penetration mm | contact IoU | "
              "object mm | object deg | jitter m/s^2 | frames/s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& x : rows) {
    const FrameScore& m = x.mean;
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", x.capture.c_str(), x.variant.c_str(),
                cell(m.mpjpe_mm).c_str(), cell(m.mpjpe_rel_mm).c_str(), cell(m.pa_mpjpe_mm).c_str(),
                cell(m.mpvpe_mm).c_str(), cell(m.mpvpe_rel_mm).c_str(), cell(m.penetration_mm).c_str(),
                cell(m.contact_iou).c_str(), cell(m.object_t_mm).c_str(), cell(m.object_r_deg).c_str(),
                cell(x.jitter).c_str(), cell(x.fps, "%.1f").c_str());
  }
  // Speed ratio at the goal level: the full fit against the Adam reference, same frames.
  double full = NAN, adam = NAN;
  for (const Row& x : rows)
    if (x.capture == "2 px, 5 %") {
      if (x.variant.rfind("full", 0) == 0) full = x.fps;
      if (x.variant.rfind("adam", 0) == 0) adam = x.fps;
    }
  std::printf("\nfull fit %.1f frames/s vs adam-300 %.1f frames/s: %.1fx (same frames, same energy, %d threads)\n", full,
              adam, full / adam, threads);
  double lf = 0;
  for (double x : load_fps) lf += x / double(load_fps.size());
  std::printf("reading the files (keypoints, 4 masks per frame with their distance transforms, MoCap): %.1f frames/s; "
              "full fit including it: %.1f frames/s\n", lf, 1.0 / (1.0 / full + 1.0 / lf));
  std::printf("truth penetration of the animated grasps: %s mm (the repository's grasps themselves)\n",
              cell(rows.empty() ? NAN : rows[0].mean.truth_penetration_mm).c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_annotate: %s\n", e.what());
  return 1;
}
