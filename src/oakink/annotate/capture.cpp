// Loading a capture's files for the fit, and picking a repository's grasps to simulate.
#include "oakink/annotate/capture.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>

#include "oakink/annotate/silhouette.hpp"
#include "oakink/annotate/temporal.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"

namespace oakink::annotate {
namespace fs = std::filesystem;

CaptureFiles capture_files(const std::string& seq) {
  CaptureFiles c;
  c.name = fs::path(seq).filename().string();
  c.keypoints = seq + "/keypoints";
  c.cameras = (fs::path(seq).parent_path() / "cameras").string();
  if (fs::is_directory(seq + "/masks")) c.masks = seq + "/masks";
  if (fs::exists(seq + "/object.obj")) {
    c.object = seq + "/object.obj";
    c.markers = seq + "/markers.json";
    c.mocap = seq + "/mocap.csv";
    c.mocap_to_world = seq + "/mocap_calibration.json";
  }
  return c;
}

LoadedCapture load_capture(const CaptureFiles& a) {
  LoadedCapture s;
  s.name = a.name.empty() ? fs::path(fs::absolute(a.keypoints)).parent_path().filename().string() : a.name;
  s.input.cameras = read_cameras(a.cameras);
  std::vector<std::string> names;
  for (const auto& c : s.input.cameras) names.push_back(c.name);
  s.input.keypoints = read_keypoint_folders(a.keypoints, names, a.side, a.format, a.person);
  const int F = int(s.input.keypoints.frames.size());
  if (F == 0) throw InvalidInputError(a.keypoints + ": no keypoint files (expected <camera>/<frame>.json)");
  if (!a.masks.empty()) {
    if (!fs::is_directory(a.masks)) throw IOError(a.masks + ": the masks folder does not exist");
    // PNG decoding and the distance transforms, frames over the threads.
    s.input.masks.assign(F, std::vector<DistanceField>(s.input.cameras.size()));
    parallel_for(F, a.threads, [&](int f, int) {
      for (std::size_t c = 0; c < s.input.cameras.size(); ++c) {
        const render::Image m = read_mask(a.masks, s.input.cameras[c], s.input.keypoints.frames[f]);
        if (!m.empty()) s.input.masks[f][c] = outside_distance(m, a.mask_margin_px);
      }
    });
  }
  if (!a.object.empty()) {
    s.object = load_object_model(a.object);
    if (!a.object_poses.empty()) {
      s.object_poses = read_object_poses_json(a.object_poses);
      s.poses_from = "given";
    } else {
      if (a.markers.empty() || a.mocap.empty() || a.mocap_to_world.empty())
        throw InvalidInputError("an object needs its poses (--object-poses), or --markers, --mocap and --mocap-to-world");
      s.object_poses = object_poses_from_mocap(read_markers_json(a.markers), read_mocap_csv(a.mocap),
                                               read_mocap_to_world(a.mocap_to_world));
      s.poses_from = "mocap";
      if (a.smooth_object) {
        smooth_object_poses(s.object_poses, a.fps);
        s.poses_from = "mocap, RTS-smoothed";
      }
    }
    if (int(s.object_poses.size()) != F)
      throw InvalidInputError((a.object_poses.empty() ? a.mocap : a.object_poses) + ": " +
                              std::to_string(s.object_poses.size()) + " object poses for " + std::to_string(F) +
                              " keypoint frames (one per frame, in file-name order)");
    for (const auto& p : s.object_poses) s.input.T_world_object.push_back(p.T_world_object);
    s.input.object_sdf = s.object->sdf.get();
  }
  return s;
}

namespace {

// What the simulator animates: not rejected, a right hand, not generated.
bool usable_for_simulation(const ink::Interaction& x) {
  return x.review.status != ink::ReviewStatus::Rejected && x.hand.side == hand::Side::Right &&
         x.provenance.kind != ink::ProvenanceKind::Generated;
}

// Round robin over queues: element 0 of each queue in turn, then element 1, ..., up to n.
template <class T>
std::vector<T> interleave(const std::vector<std::vector<T>>& queues, std::size_t n) {
  std::vector<T> out;
  for (std::size_t round = 0; out.size() < n; ++round) {
    bool any = false;
    for (const auto& q : queues)
      if (round < q.size() && out.size() < n) out.push_back(q[round]), any = true;
    if (!any) break;
  }
  return out;
}

// A grasp for the simulator, its mesh read once per object.
SimGrasp sim_grasp(const repo::Repository& r, const ink::Interaction& x, int subject,
                   std::map<std::string, geom::Mesh>& meshes) {
  SimGrasp g;
  g.interaction_id = x.id;
  g.object_id = x.object_id;
  g.category = x.category;
  g.intent = x.intent;
  char name[16];
  std::snprintf(name, sizeof name, "%04d", subject);
  g.subject = name;
  if (!meshes.count(x.object_id)) meshes.emplace(x.object_id, r.load_object(x.object_id).mesh);
  g.object = meshes.at(x.object_id);
  g.hand = x.hand;
  return g;
}

}  // namespace

std::vector<SimGrasp> grasps_for_simulation(const repo::Repository& r, int n) {
  // category -> object -> its grasps (sorted by id, so the choice is deterministic).
  std::map<std::string, std::map<std::string, std::vector<ink::Interaction>>> by_category;
  for (auto& x : r.find_interactions()) {
    if (!usable_for_simulation(x) || x.intent == ink::Intent::HandOut || x.intent == ink::Intent::Receive) continue;
    by_category[x.category][x.object_id].push_back(std::move(x));
  }
  if (by_category.empty()) throw InvalidInputError(r.root() + ": no accepted right-hand grasp to animate");
  // Round robin: one grasp per category in turn, each category cycling through its objects,
  // each object through its grasps.
  std::vector<std::vector<const ink::Interaction*>> queues;
  for (const auto& [category, objects] : by_category) {
    std::vector<std::vector<const ink::Interaction*>> per_object;
    for (const auto& [id, xs] : objects) {
      per_object.emplace_back();
      for (const auto& x : xs) per_object.back().push_back(&x);
    }
    queues.push_back(interleave(per_object, std::numeric_limits<std::size_t>::max()));
  }
  std::vector<SimGrasp> grasps;
  std::map<std::string, geom::Mesh> meshes;
  for (const ink::Interaction* x : interleave(queues, std::size_t(std::max(n, 0))))
    grasps.push_back(sim_grasp(r, *x, int(grasps.size()) + 1, meshes));
  return grasps;
}

std::vector<SimHandover> handovers_for_simulation(const repo::Repository& r, int n) {
  // category -> the usable pairs, in the repository's order (by object, then giver id).
  std::map<std::string, std::vector<std::pair<ink::Interaction, ink::Interaction>>> by_category;
  for (const ink::HandoverPair& p : r.handover_pairs()) {
    std::optional<ink::Interaction> g = r.find_interaction(p.giver), x = r.find_interaction(p.receiver);
    if (!g || !x || !usable_for_simulation(*g) || !usable_for_simulation(*x)) continue;
    by_category[g->category].emplace_back(std::move(*g), std::move(*x));
  }
  std::vector<std::vector<const std::pair<ink::Interaction, ink::Interaction>*>> queues;
  for (const auto& [category, pairs] : by_category) {
    queues.emplace_back();
    for (const auto& p : pairs) queues.back().push_back(&p);
  }
  std::vector<SimHandover> out;
  std::map<std::string, geom::Mesh> meshes;
  for (const auto* pair : interleave(queues, std::size_t(std::max(n, 0)))) {
    const int k = int(out.size());
    out.push_back({sim_grasp(r, pair->first, 2 * k + 1, meshes), sim_grasp(r, pair->second, 2 * k + 2, meshes)});
  }
  return out;
}

}  // namespace oakink::annotate
