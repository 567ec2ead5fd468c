// How much of a built repository's filter pass rate is the simulation's luck: every stored
// interaction of the chosen provenance is measured again (the repository's metrics, gravity
// -z) as stored and with its hand moved 1 um along x, y and z in turn, optionally also with its
// fingers closed (or opened) by each of --squeeze angles (tink::squeeze_fingers). The
// simulation is chaotic for a marginal grasp (1 um can turn 1.9 cm into 5.7 cm), and the
// synthesis and the transfers keep the best of several measured candidates, so the pass rate
// of the moved hands is the honest one (docs/tink.md, docs/ink.md).
//   bench_repo_sturdiness --repo DIR [--provenance transferred|synthesised] [--squeeze -1,1,2]
//                         [--objects SUBSTRING] [--threads 2]
// Prints a row per variant (as stored, each squeeze, and the best of them per interaction by
// metrics::candidate_score, as a selection would keep it).
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "moved_check.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/tink/transfer.hpp"

using namespace oakink;

namespace {

struct Row {
  bool pass = false;
  double pass_moved = 0, disp = 0, disp_moved = 0, vol = 0, pen = 0, score = 0;
};

double finite_or_zero(double v) { return std::isfinite(v) ? v : 0.0; }

}  // namespace

int main(int argc, char** argv) try {
  std::string dir, provenance = "transferred", objects;
  std::vector<double> squeezes;
  int threads = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(k + " needs a value");
      return argv[++i];
    };
    if (k == "--repo") dir = next();
    else if (k == "--provenance") provenance = next();
    else if (k == "--squeeze")
      for (const auto& v : bench::split_commas(next())) squeezes.push_back(std::stod(v));
    else if (k == "--objects") objects = next();
    else if (k == "--threads") threads = std::stoi(next());
    else throw std::runtime_error("unknown option " + k);
  }
  if (dir.empty()) throw std::runtime_error("--repo DIR is required");
  const repo::Repository r = repo::Repository::open(dir);
  repo::InteractionQuery q;
  q.provenance = provenance;
  std::vector<ink::Interaction> xs;
  for (auto& x : r.find_interactions(q))
    if (objects.empty() || x.object_id.find(objects) != std::string::npos) xs.push_back(std::move(x));
  if (xs.empty()) throw std::runtime_error("no " + provenance + " interactions in " + dir);
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec("open");
  std::map<std::string, std::vector<int>> by_object;
  for (int i = 0; i < int(xs.size()); ++i) by_object[xs[i].object_id].push_back(i);
  const int V = int(squeezes.size()) + 1;
  std::vector<std::vector<Row>> rows(xs.size(), std::vector<Row>(std::size_t(V)));
  const auto t0 = bench::Clock::now();
  for (const auto& [object_id, ids] : by_object) {
    const metrics::GraspEvaluator evaluator(r.load_object(object_id).mesh, pipeline::repository_metrics_options());
    parallel_for(int(ids.size()) * V, threads, [&](int t, int) {
      const int i = ids[std::size_t(t / V)], v = t % V;
      const hand::HandLayer& layer = layers.get().get(xs[std::size_t(i)].hand.side);
      const hand::Anatomy anatomy(layer.model());
      const ink::HandParams h =
          v == 0 ? xs[std::size_t(i)].hand : tink::squeeze_fingers(anatomy, xs[std::size_t(i)].hand, squeezes[std::size_t(v - 1)]);
      const geom::Mesh hand = ink::hand_mesh(layer, h);
      const metrics::GraspMetrics m = evaluator.evaluate(hand);
      Row& w = rows[std::size_t(i)][std::size_t(v)];
      w.pass = metrics::passes_filter(m);
      w.disp = finite_or_zero(m.sim_displacement_cm);
      w.vol = m.intersection_volume_cm3;
      w.pen = m.penetration_depth_cm;
      w.score = metrics::candidate_score(m);
      const bench::MovedCheck moved = bench::moved_check(evaluator, hand, 1e-6);
      w.pass_moved = moved.passing;
      w.disp_moved = moved.displacement_cm;
    });
    std::fprintf(stderr, "[%5.0f s] %s: %zu interactions\n", bench::since(t0), object_id.c_str(), ids.size());
  }
  const int n = int(xs.size());
  auto print = [&](const std::string& name, auto pick) {
    Row s;
    int passed = 0;
    for (int i = 0; i < n; ++i) {
      const Row& w = rows[std::size_t(i)][std::size_t(pick(i))];
      passed += w.pass;
      s.pass_moved += w.pass_moved, s.disp += w.disp, s.disp_moved += w.disp_moved, s.vol += w.vol, s.pen += w.pen;
    }
    std::printf("| %s | %d / %d | %.1f | %.3f | %.3f | %.2f | %.2f |\n", name.c_str(), passed, n, s.pass_moved, s.pen / n,
                s.vol / n, s.disp / n, s.disp_moved / n);
  };
  std::printf("%s interactions of %s\n\n", provenance.c_str(), dir.c_str());
  std::printf("| hands | passing filter | passing moved 1 um (mean of x, y, z) | penetration (cm) | volume (cm3) | "
              "displacement (cm) | displacement moved (cm) |\n|---|---|---|---|---|---|---|\n");
  print("as stored", [](int) { return 0; });
  for (int v = 1; v < V; ++v) {
    char name[64];
    std::snprintf(name, sizeof name, "fingers closed %g deg", squeezes[std::size_t(v - 1)]);
    print(name, [v](int) { return v; });
  }
  if (V > 1)
    print("best of these by candidate_score", [&](int i) {
      int b = 0;
      for (int v = 1; v < V; ++v)
        if (rows[std::size_t(i)][std::size_t(v)].score < rows[std::size_t(i)][std::size_t(b)].score) b = v;
      return b;
    });
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_repo_sturdiness: %s\n", e.what());
  return 1;
}
