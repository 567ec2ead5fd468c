// `oakink metrics grasp`: the standalone grasp evaluator for files outside any repository.
// The object is any mesh (a closed one, or an open scan that gets a watertight copy for the
// volume and the simulation); the hands are parameter sets posed with a hand model, in the
// object's frame. Per grasp: penetration depth (cm), solid intersection volume (cm^3),
// simulation displacement (cm) and contact; the summary adds the contact ratio.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/metrics/evaluator.hpp"

using nlohmann::json;

namespace oakink::cli {
namespace {

struct GraspArgs {
  std::string object, model = "open", params;
  bool json = false;
  std::vector<double> gravity{0, 9.8, 0};
  std::string penetration = "surface";
  int volume_resolution = 128;
  double volume_pitch_mm = 0;
  std::string collision = "decomposition";
  bool no_sim = false;
  double contact_mm = 5;
  int threads = 0;
};

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

json grasp_metrics_json(const metrics::GraspMetrics& g, bool simulated) {
  return {{"penetration_depth_cm", g.penetration_depth_cm},
          {"intersection_volume_cm3", g.intersection_volume_cm3},
          {"sim_displacement_cm", number_or_null(simulated ? g.sim_displacement_cm : NAN)},
          {"sim_rotation_deg", number_or_null(simulated ? g.sim_rotation_deg : NAN)},
          {"in_contact", g.in_contact},
          {"inside_vertices", g.inside_vertices},
          {"min_distance_cm", g.min_distance_cm}};
}

namespace {

void metrics_grasp(const GraspArgs& a) {
  using namespace oakink::metrics;
  if (a.gravity.size() != 3) throw InvalidInputError("--gravity needs three values (m/s^2), e.g. 0,0,-9.8.");
  MetricsOptions o;
  if (a.penetration == "surface") o.penetration = PenetrationMethod::SurfaceDistance;
  else if (a.penetration == "oakink-vertex") o.penetration = PenetrationMethod::NearestObjectVertex;
  else throw InvalidInputError("--penetration must be 'surface' or 'oakink-vertex', not '" + a.penetration + "'.");
  if (a.collision == "decomposition") o.collision = ObjectCollision::ConvexDecomposition;
  else if (a.collision == "hull") o.collision = ObjectCollision::ConvexHull;
  else throw InvalidInputError("--collision must be 'decomposition' or 'hull', not '" + a.collision + "'.");
  if (a.volume_resolution <= 0) throw InvalidInputError("--volume-resolution must be positive.");
  if (a.volume_pitch_mm < 0) throw InvalidInputError("--volume-pitch-mm must be positive.");
  if (a.contact_mm < 0) throw InvalidInputError("--contact-mm must be >= 0.");
  o.intersection.resolution = a.volume_resolution;
  o.intersection.pitch_m = a.volume_pitch_mm * 1e-3;
  o.simulate = !a.no_sim;
  o.simulation.gravity = geom::Vec3(a.gravity[0], a.gravity[1], a.gravity[2]);
  o.contact_threshold_m = a.contact_mm * 1e-3;

  if (!std::filesystem::exists(a.object)) throw IOError("object file " + a.object + " does not exist.");
  // Hands first: a bad parameter file fails before the object's preprocessing.
  const hand::HandModel model = hand::model_from_spec(a.model);
  const std::vector<hand::HandParams> sets = hand::read_hand_params(model, a.params);
  const hand::HandLayer layer(model);

  geom::ReadOptions ro;
  ro.weld = true;  // scans split vertices at texture seams
  const geom::Mesh object = geom::read_mesh(a.object, ro);
  const GraspEvaluator evaluator(object, o);
  // The hands are posed and scored kChunk at a time: memory stays at one chunk's meshes however
  // many sets the file holds (100,000 hand meshes at once were 8 GB).
  constexpr std::size_t kChunk = 256;
  std::vector<GraspMetrics> results;
  results.reserve(sets.size());
  std::vector<geom::Mesh> hands;
  // Posed as the Python layer and `hand forward` pose a batch (HandLayer::forward_many), so the
  // same parameters give the same bits there and here: the simulation is chaotic for a
  // marginal grasp, and a last-bit difference of a vertex can move its displacement by mm.
  const int S = model.num_shape(), V = model.num_vertices();
  std::vector<double> poses, shapes, tsls, verts;
  Progress progress("grasps", sets.size(), sets.size() > 1);
  for (std::size_t c0 = 0; c0 < sets.size(); c0 += kChunk) {
    const std::size_t n = std::min(kChunk, sets.size() - c0);
    hand::pack_hand_params(sets, c0, n, S, poses, shapes, tsls);
    verts.resize(n * std::size_t(V) * 3);
    layer.forward_many(int(n), poses.data(), shapes.data(), tsls.data(), verts.data(), nullptr);
    hands.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      hands[i].V = Eigen::Map<const geom::MatX3d>(verts.data() + i * std::size_t(V) * 3, V, 3);
      hands[i].F = model.faces;
    }
    for (GraspMetrics& g : evaluator.evaluate(hands, a.threads)) results.push_back(std::move(g));
    progress.advance(n);
  }
  progress.finish();
  const MetricsSummary summary = summarize(results);
  std::cerr << evaluator.report().summary() << "\n";

  if (a.json) {
    json list = json::array();
    for (std::size_t i = 0; i < results.size(); ++i) {
      const GraspMetrics& g = results[i];
      json e = grasp_metrics_json(g, o.simulate);
      e["index"] = i;
      e["time_ms"] = g.total_ms;
      list.push_back(std::move(e));
    }
    print_line(list.dump(2));
    std::cerr << summary.summary() << "\n";
  } else {
    std::ostringstream s;
    for (std::size_t i = 0; i < results.size(); ++i) s << "grasp " << i << ": " << results[i].summary() << "\n";
    s << summary.summary();
    print_line(s.str());
  }
}

void add_metrics_commands(CLI::App& app) {
  auto* metrics = app.add_subcommand("metrics", "Grasp quality metrics (penetration, intersection volume, simulation "
                                                "displacement, contact) of hands and objects from files");
  metrics->require_subcommand(1);

  auto* grasp = metrics->add_subcommand(
      "grasp", "Metrics of posed hands grasping one object (hand and object in the same frame, metres)");
  static GraspArgs a;
  grasp->add_option("--object", a.object, "Object mesh (OBJ or PLY; open scans are made watertight for the volume "
                                          "and the simulation)")
      ->required();
  grasp->add_option("--model", a.model, "Hand model: a MANO_RIGHT.pkl / MANO_LEFT.pkl, an .oakhand file, or "
                                        "'open' / 'open-left' (embedded)")
      ->capture_default_str();
  grasp->add_option("--params", a.params,
                    "JSON list of {\"pose\": 48 | \"quat\": 64 | \"pca\": N (+ \"root\": 3), \"shape\": 10, "
                    "\"tsl\": 3, \"flat_hand_mean\": true}, as for `hand forward`")
      ->required();
  grasp->add_flag("--json", a.json, "Print a JSON list, one object per grasp (units in field names)");
  grasp->add_option("--gravity", a.gravity, "Gravity x,y,z (m/s^2); +y as in the reference scripts, 0,0,-9.8 for z-up")
      ->delimiter(',')
      ->expected(3)
      ->capture_default_str();
  grasp->add_option("--penetration", a.penetration,
                    "Depth to the object surface ('surface', ObMan) or to the nearest object vertex "
                    "('oakink-vertex', OakInk's evaluation)")
      ->capture_default_str();
  grasp->add_option("--volume-resolution", a.volume_resolution,
                    "Object voxels along its longest side for the intersection volume (OakInk: 128)")
      ->capture_default_str();
  grasp->add_option("--volume-pitch-mm", a.volume_pitch_mm,
                    "Fixed voxel pitch (mm) instead of --volume-resolution (ObMan: 5)");
  grasp->add_option("--collision", a.collision,
                    "Object collision shape in the simulation: 'decomposition' (convex parts) or 'hull' (one "
                    "convex hull)")
      ->capture_default_str();
  grasp->add_flag("--no-sim", a.no_sim, "Skip the simulation (sim_displacement_cm is null)");
  grasp->add_option("--contact-mm", a.contact_mm, "A hand vertex this close to the object (or inside) is contact")
      ->capture_default_str();
  grasp->add_option("--threads", a.threads, "Worker threads (0: all cores)")->capture_default_str();
  grasp->callback([] { metrics_grasp(a); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(60, add_metrics_commands);

}  // namespace oakink::cli
