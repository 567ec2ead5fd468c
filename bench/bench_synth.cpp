// Intent-oriented grasp synthesis: time per grasp (initialisation + Levenberg-Marquardt) on
// procedural library objects, and the object preparation (SDF grid, part BVHs).
// `bench_synth --images=DIR` also writes one picture per (object, intent) of the synthesised
// grasps to DIR/synth_<name>.png and prints their reports, then runs the benchmarks.
// `bench_synth --grid=DIR` writes DIR/synth_grid_<category>.png for five categories: rows the
// five intents, columns three grasps (200 px each; a receive grasp is drawn with the giver's
// hand of the same handover pair in grey), and prints the reports.
// Metrics time per grasp (GraspEvaluator::evaluate with simulation) is measured too.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>

#include "oakink/hand/open_hand.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/oak/knowledge.hpp"
#include "oakink/ink/synthesis.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/render/camera.hpp"
#include "oakink/render/image.hpp"
#include "oakink/render/views.hpp"

using namespace oakink;

namespace {

const hand::HandLayer& layer() {
  static const hand::HandLayer l(hand::open_hand(hand::Side::Right));
  return l;
}

oak::Object object(const std::string& category) {
  oak::GenerateOptions g;
  g.target_vertices = 3000;
  return oak::generate_object(category, 7, g);
}

// Arg: candidates (1: one start, the optimiser alone; 4: the default, each candidate measured
// with the metrics and the best kept). The object's evaluator is built before the timing.
void BM_SynthesiseOneGrasp(benchmark::State& state, const char* category, const char* intent) {
  const oak::Object obj = object(category);
  ink::SynthesisOptions o;
  o.num_grasps = 1;
  o.candidates = int(state.range(0));
  const ink::GraspSynthesizer synth(layer(), obj, o);
  int tried = 0;
  benchmark::DoNotOptimize(synth.synthesise(intent));  // warm: the ranking's evaluator
  for (auto _ : state) tried = synth.synthesise(intent)[0].report.candidates_tried;
  state.counters["candidates_tried"] = tried;
}
BENCHMARK_CAPTURE(BM_SynthesiseOneGrasp, can_hold, "can", "hold")->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SynthesiseOneGrasp, mug_use, "mug", "use")->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SynthesiseOneGrasp, knife_use, "knife", "use")->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond);

void BM_PrepareObject(benchmark::State& state) {
  const oak::Object obj = object("mug");
  for (auto _ : state) benchmark::DoNotOptimize(ink::GraspSynthesizer(layer(), obj));
}
BENCHMARK(BM_PrepareObject)->Unit(benchmark::kMillisecond);

void BM_MetricsOneGrasp(benchmark::State& state, bool simulate) {
  const oak::Object obj = object("can");
  ink::SynthesisOptions o;
  o.num_grasps = 1;
  const ink::GraspSynthesizer synth(layer(), obj, o);
  const geom::Mesh hand = ink::hand_mesh(layer(), synth.synthesise("hold")[0].interaction.hand);
  metrics::MetricsOptions mo;
  mo.simulate = simulate;
  const metrics::GraspEvaluator ev(obj.mesh, mo);
  for (auto _ : state) benchmark::DoNotOptimize(ev.evaluate(hand));
}
BENCHMARK_CAPTURE(BM_MetricsOneGrasp, can_hold_sim, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MetricsOneGrasp, can_hold_nosim, false)->Unit(benchmark::kMillisecond);

void print_report(const char* category, const char* intent, int k, const ink::SynthesisReport& rep) {
  std::printf("%s %s #%d: %s, %d iterations, penetration %.2f mm, target distance %.1f mm, %zu regions, "
              "joint excess %.1f deg, %.0f ms%s%s\n",
              category, intent, k, rep.success ? "success" : "FAILED", rep.iterations, rep.penetration_depth_mm,
              rep.mean_target_distance_mm, rep.contact_regions.size(), rep.max_anatomy_excess_deg, rep.time_ms,
              rep.success ? "" : ": ", rep.failure.c_str());
}

// One 200 px view of the object with the hand (and a grey second hand), from the hand's side.
render::Image grasp_view(const oak::Object& obj, const geom::Mesh& hand, const geom::Mesh* other,
                         const Eigen::Vector3d& approach, const std::string& label) {
  render::Scene scene;
  scene.add(obj.mesh, render::Coloring::Label);
  scene.add(hand, render::Coloring::Uniform).color = render::Color(0.93f, 0.74f, 0.6f);
  if (other) scene.add(*other, render::Coloring::Uniform).color = render::Color(0.6f, 0.6f, 0.65f);
  const render::Sphere sphere = render::bounding_sphere(scene.meshes());
  const render::Intrinsics K = render::intrinsics_from_fov(200, 200, 30);
  const Eigen::Vector3d a = -approach;
  const double az = std::atan2(a.y(), a.x()) * 180 / std::numbers::pi;
  render::OrbitOptions oo;
  oo.front = Eigen::Vector3d::UnitX();
  render::RenderOptions ro;
  ro.supersample = 2;
  return render::render_views(scene, {render::orbit_camera(K, sphere, az + 35, 25, oo)}, ro, {label}, 1, 0);
}

void write_grids(const std::string& dir) {
  const char* categories[] = {"mug", "trigger sprayer", "knife", "can", "cylinder bottle"};
  const ink::Intent intents[] = {ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp, ink::Intent::HandOut,
                                 ink::Intent::Receive};
  const oak::Vocabulary vocabulary = oak::Vocabulary::builtin();
  for (const char* category : categories) {
    const oak::Object obj = object(category);
    ink::SynthesisOptions o;
    o.num_grasps = 3;
    o.seed = 1;
    const ink::GraspSynthesizer synth(layer(), obj, o);
    const auto supports = oak::intents_of(obj, vocabulary);
    std::vector<render::Image> rows;
    std::vector<ink::SynthesisResult> givers;
    for (std::size_t i = 0; i < 5; ++i) {
      const ink::Intent intent = intents[i];
      const std::string name = ink::intent_name(intent);
      std::vector<render::Image> cells;
      if (!supports[i].supported) {
        std::printf("%s %s: not supported (%s)\n", category, name.c_str(), supports[i].reason.c_str());
        continue;
      }
      for (int k = 0; k < o.num_grasps; ++k) {
        ink::SynthesisResult r;
        geom::Mesh giver;
        if (intent == ink::Intent::Receive && k < int(givers.size())) {
          ink::SynthesisObstacle obstacle;
          obstacle.mesh = ink::hand_mesh(layer(), givers[std::size_t(k)].interaction.hand);
          giver = obstacle.mesh;
          r = synth.synthesise_one(intent, k, &obstacle);
        } else {
          r = synth.synthesise_one(intent, k);
        }
        if (intent == ink::Intent::HandOut) givers.push_back(r);
        print_report(category, name.c_str(), k, r.report);
        char label[32];
        std::snprintf(label, sizeof label, "#%d %s", k, r.report.success ? "ok" : "fail");
        cells.push_back(grasp_view(obj, ink::hand_mesh(layer(), r.interaction.hand),
                                   giver.empty() ? nullptr : &giver, r.report.approach, label));
      }
      rows.push_back(render::add_caption(render::tile(cells, int(cells.size())),
                                         name + " (" + supports[i].part + ")"));
    }
    const render::Image grid = render::add_caption(render::tile(rows, 1), std::string(category));
    std::string file = category;
    for (char& c : file)
      if (c == ' ') c = '_';
    render::write_png(dir + "/synth_grid_" + file + ".png", grid);
  }
}

void write_pictures(const std::string& dir) {
  const char* cases[][3] = {{"mug", "use", "mug_use"},
                            {"can", "hold", "can_hold"},
                            {"knife", "use", "knife_use"},
                            {"cylinder bottle", "hand-out", "bottle_handout"},
                            {"trigger sprayer", "use", "sprayer_use"}};
  for (const auto& c : cases) {
    const oak::Object obj = object(c[0]);
    ink::SynthesisOptions o;
    o.num_grasps = 4;
    o.seed = 1;
    const ink::GraspSynthesizer synth(layer(), obj, o);
    const auto results = synth.synthesise(c[1]);
    std::vector<geom::Mesh> hands;
    for (const auto& r : results) hands.push_back(ink::hand_mesh(layer(), r.interaction.hand));
    std::vector<render::Image> row;
    std::string caption = std::string(c[0]) + " / " + c[1] + ":";
    for (std::size_t i = 0; i < results.size(); ++i) {
      const auto& rep = results[i].report;
      std::printf("%s %s #%zu: %s, %d iterations, E %.3g -> %.3g, penetration %.2f mm, target distance %.1f mm, "
                  "%zu regions in contact, joint excess %.1f deg, %.0f ms%s%s\n",
                  c[0], c[1], i, rep.success ? "success" : "FAILED", rep.iterations, rep.before.total(),
                  rep.after.total(), rep.penetration_depth_mm, rep.mean_target_distance_mm, rep.contact_regions.size(),
                  rep.max_anatomy_excess_deg, rep.time_ms, rep.success ? "" : ": ", rep.failure.c_str());
      const std::string label = std::string("#").append(std::to_string(i));
      caption.append(" ").append(label).append(rep.success ? " ok" : " fail");
      render::Scene scene;
      scene.add(obj.mesh, render::Coloring::Label);
      scene.add(hands[i], render::Coloring::Uniform).color = render::Color(0.93f, 0.74f, 0.6f);
      const render::Sphere sphere = render::bounding_sphere(scene.meshes());
      const render::Intrinsics K = render::intrinsics_from_fov(320, 320, 30);
      // Two views per grasp: from the hand's side (against the approach) and from above-side.
      const Eigen::Vector3d a = -rep.approach;
      const double az = std::atan2(a.y(), a.x()) * 180 / std::numbers::pi;
      render::OrbitOptions oo;
      oo.front = Eigen::Vector3d::UnitX();
      std::vector<render::Camera> cams{render::orbit_camera(K, sphere, az + 40, 25, oo),
                                       render::orbit_camera(K, sphere, az + 160, 10, oo)};
      render::RenderOptions ro;
      ro.supersample = 2;
      row.push_back(render::render_views(scene, cams, ro, {label, ""}, 1, 2));
    }
    const render::Image all = render::tile(row, int(row.size()));
    render::write_png(dir + "/synth_" + c[2] + ".png", render::add_caption(all, caption));
  }
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--images=", 9) == 0) write_pictures(argv[i] + 9);
    else if (std::strncmp(argv[i], "--grid=", 7) == 0) write_grids(argv[i] + 7);
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i)
    if (std::strncmp(argv[i], "--images=", 9) != 0 && std::strncmp(argv[i], "--grid=", 7) != 0) args.push_back(argv[i]);
  int n = int(args.size());
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
