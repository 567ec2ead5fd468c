// The OakInk-Image exporter: the capture simulator's sequences rendered in the released layout.
#include "oakink/image/export.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "oakink/annotate/layout.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/render/raster.hpp"
#include "oakink/render/views.hpp"

namespace oakink::image {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The cameras at 0.55 of the simulator's distance (0.64 m from the desk's centre): the hand
// fills about as much of the picture as in OakInk-Image's views.
constexpr double kRigDistance = 0.55;

// The appearance of one sequence.
struct Look {
  render::Color wall_top, wall_bottom, desk, skin;
  float tint[3] = {1, 1, 1};
  double ambient = 0.3, diffuse = 0.7, noise = 0.01;
};

render::Color scaled(const render::Color& c, double s) {
  return (c * float(s)).cwiseMax(0.0f).cwiseMin(1.0f);
}

Look look_of(std::uint64_t seed, std::size_t sequence) {
  std::mt19937_64 rng(seed * 2654435761ull + sequence * 40503ull + 7);
  std::uniform_real_distribution<double> U(0, 1);
  Look l;
  // Muted walls (grey to beige to blue-grey), a darker desk, the skin tone of the subject.
  const double g = 0.35 + 0.45 * U(rng);
  const render::Color wall(float(g * (0.9 + 0.2 * U(rng))), float(g * (0.9 + 0.2 * U(rng))), float(g * (0.9 + 0.2 * U(rng))));
  l.wall_top = scaled(wall, 1.1);
  l.wall_bottom = scaled(wall, 0.8 + 0.15 * U(rng));
  const double d = 0.25 + 0.35 * U(rng);
  l.desk = render::Color(float(d * (1.0 + 0.3 * U(rng))), float(d * (0.85 + 0.2 * U(rng))), float(d * (0.7 + 0.25 * U(rng))));
  l.skin = scaled(render::kSkin, 0.7 + 0.4 * U(rng));
  for (float& t : l.tint) t = float(0.9 + 0.2 * U(rng));
  l.ambient = 0.2 + 0.25 * U(rng);
  l.diffuse = 0.5 + 0.35 * U(rng);
  l.noise = (1.0 + 3.0 * U(rng)) / 255.0;
  return l;
}

// The desk: a 4 x 4 m quad (it fills the lower part of every view) half a millimetre below
// z = 0 (objects rest on z = 0).
geom::Mesh desk_mesh() {
  geom::Mesh m;
  m.V.resize(4, 3);
  m.V << -2, -2, -5e-4, 2, -2, -5e-4, 2, 2, -5e-4, -2, 2, -5e-4;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  return m;
}

// The sample's JSON twin exists: it was finished (write_image_anno writes the twin last,
// atomically).
bool twin_whole(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::uint64_t folder_bytes(const fs::path& dir) {
  std::uint64_t n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); it != fs::recursive_directory_iterator(); it.increment(ec))
    if (it->is_regular_file(ec)) n += it->file_size(ec);
  return n;
}

}  // namespace

std::string export_object_id(const std::string& id) {
  std::string s = id;
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '-';
  return s;
}

ExportReport export_dataset(const hand::HandLayer& layer, std::vector<annotate::SimGrasp> grasps,
                            std::vector<annotate::SimHandover> handovers, const std::string& root,
                            const ExportOptions& o, const std::function<void(int, int)>& progress) {
  if (o.views < 1 || o.views > 4) throw InvalidInputError("image export: --views must be 1 to 4, not " + std::to_string(o.views));
  if (o.frames < 3) throw InvalidInputError("image export: --frames must be at least 3, not " + std::to_string(o.frames));
  if (o.subjects < 1) throw InvalidInputError("image export: --subjects must be at least 1");
  if (!handovers.empty() && o.subjects < 2)
    throw InvalidInputError("image export: a handover needs two subjects; give --subjects 2 or more");
  if (grasps.empty() && handovers.empty()) throw InvalidInputError("image export: no grasps to render");
  if (layer.model().side != hand::Side::Right)
    throw InvalidInputError("image export: OakInk-Image holds right hands only; give a right-hand model");
  // Each grasp's object id becomes the exported one (sequence ids split at '_').
  std::map<std::string, std::string> repo_ids;  // exported id -> repository id
  const auto export_id = [&](annotate::SimGrasp& g) {
    const std::string id = export_object_id(g.object_id);
    const auto [it, fresh] = repo_ids.emplace(id, g.object_id);
    if (!fresh && it->second != g.object_id)
      throw InvalidInputError("image export: objects '" + it->second + "' and '" + g.object_id +
                              "' have the same exported id '" + id + "'");
    g.object_id = id;
  };
  for (auto& g : grasps) export_id(g);
  for (auto& h : handovers) export_id(h.giver), export_id(h.receiver);
  // Subjects cycle: sequence i takes subject i mod N + 1 (a handover's receiver the next one),
  // or the next that has not yet recorded that object with that intent (and receiver): a
  // sequence id names one recording.
  std::set<std::string> taken;
  const auto subject_name = [&](std::size_t k) {
    char b[16];
    std::snprintf(b, sizeof b, "%04d", int(k % std::size_t(o.subjects)) + 1);
    return std::string(b);
  };
  const auto full = [&](const std::string& object, const char* intent) {
    return InvalidInputError("image export: all " + std::to_string(o.subjects) + " subjects already " + intent + " " +
                             object + "; give more --subjects");
  };
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const std::string what = grasps[i].object_id + "_" + ink::released_intent_id(grasps[i].intent) + "_";
    bool placed = false;
    for (int k = 0; k < o.subjects && !placed; ++k)
      if (taken.insert(what + subject_name(i + std::size_t(k))).second) grasps[i].subject = subject_name(i + std::size_t(k)), placed = true;
    if (!placed) throw full(grasps[i].object_id, "hold");
  }
  for (std::size_t i = 0; i < handovers.size(); ++i) {
    const std::size_t n = grasps.size() + i;
    const std::string what = handovers[i].giver.object_id + "_" + ink::released_intent_id(ink::Intent::HandOut) + "_";
    bool placed = false;
    for (int k = 0; k < o.subjects && !placed; ++k) {
      const std::string g = subject_name(n + std::size_t(k)), r = subject_name(n + std::size_t(k) + 1);
      if (taken.insert(what + g + "_" + r).second) handovers[i].giver.subject = g, handovers[i].receiver.subject = r, placed = true;
    }
    if (!placed) throw full(handovers[i].giver.object_id, "hand over");
  }
  annotate::SimulateOptions so;
  so.frames = o.frames;
  so.seed = o.seed;
  so.threads = o.threads;
  so.distortion = false;
  so.rig_distance = kRigDistance;
  const std::vector<annotate::SimulatedSequence> seqs = annotate::animate_all(layer, grasps, so, handovers);
  // One recording per seq id: one hand, or a handover's two (giver first).
  std::vector<std::vector<const annotate::SimulatedSequence*>> recordings;
  for (const auto& s : seqs) {
    if (s.sbj_flag == 1 && !recordings.empty() && recordings.back().front()->seq_id == s.seq_id)
      recordings.back().push_back(&s);
    else
      recordings.push_back({&s});
  }
  std::vector<annotate::CaptureCamera> cams = annotate::capture_rig(o.seed, false, kRigDistance);
  cams.resize(std::size_t(o.views));

  const fs::path img = fs::path(root) / "image";
  fs::create_directories(img / "obj");
  json meta = json::object();
  for (const auto& s : seqs) {
    const std::string& id = s.grasp.object_id;
    meta[id] = {{"category", s.grasp.category}, {"repo_object_id", repo_ids.at(id)}};
    const fs::path mesh = img / "obj" / (id + ".obj");
    if (!fs::exists(mesh)) {
      geom::write_obj(mesh.string() + ".tmp", s.grasp.object);
      fs::rename(mesh.string() + ".tmp", mesh);
    }
  }
  write_file_atomic((img / "obj" / "meta.json").string(), meta.dump(1) + "\n");

  ExportReport rep;
  rep.sequences = int(recordings.size());
  for (const auto& r : recordings) {
    rep.sequence_ids.push_back(r.front()->seq_id);
    rep.handovers += r.size() == 2;
    rep.annotations += int(r.size()) * o.frames * o.views;
  }
  const int F = o.frames, V = o.views;
  rep.samples = rep.sequences * F * V;
  std::atomic<int> written{0}, kept{0}, done{0};
  const std::string anno = (img / "anno").string();
  const geom::Mesh desk = desk_mesh();
  const auto start = std::chrono::steady_clock::now();
  parallel_for(rep.sequences * F, o.threads, [&](int job, int) {
    const std::size_t si = std::size_t(job / F);
    const std::vector<const annotate::SimulatedSequence*>& hands = recordings[si];
    const annotate::SimulatedSequence& s = *hands.front();
    const int frame = job % F;
    const fs::path seq_dir = fs::path(s.seq_id) / o.timestamp;
    // What is already whole: the picture and every hand's twin.
    std::vector<int> todo;
    for (int c = 0; c < V; ++c) {
      const std::string name = std::string(annotate::kOakInkCameras[std::size_t(c)]) + "_" + std::to_string(frame) + ".png";
      bool whole = fs::exists(img / "stream_release_v2" / seq_dir / name);
      for (const auto* h : hands) {
        const annotate::ImageSampleInfo info{h->seq_id, o.timestamp, h->sbj_flag, frame, c};
        whole = whole && twin_whole((img / "anno_json" / (annotate::sample_stem(info) + ".json")).string());
      }
      if (whole)
        ++kept;
      else
        todo.push_back(c);
    }
    if (todo.empty()) {
      if (progress) progress(done += V, rep.samples);
      return;
    }
    const Look look = look_of(o.seed, si);
    const Eigen::Matrix4d& T_wo = s.frames[std::size_t(frame)].T_world_object;
    geom::Mesh object = s.grasp.object;
    geom::transform(object, T_wo.topLeftCorner<3, 3>(), T_wo.topRightCorner<3, 1>());
    render::Scene scene;
    scene.add(desk, render::Coloring::Uniform).color = look.desk;  // scene object 0
    scene.add(object, render::Coloring::Auto);                      // 1
    std::vector<geom::Mesh> hand_meshes(hands.size());              // 2 + sbj_flag (the scene keeps pointers)
    for (std::size_t k = 0; k < hands.size(); ++k) {
      const annotate::TruthFrame& tf = hands[k]->frames[std::size_t(frame)];
      hand::HandOutput out = layer.make_output(false);
      layer.forward(tf.pose.data(), hands[k]->shape.data(), tf.tsl.data(), out);
      hand_meshes[k].V = out.verts;
      hand_meshes[k].F = layer.model().faces;
    }
    for (const geom::Mesh& m : hand_meshes) scene.add(m, render::Coloring::Uniform).color = look.skin;
    geom::AABB box;
    for (int v = 0; v < s.grasp.object.num_vertices(); ++v) box.extend(s.grasp.object.vertex(v));
    for (int c : todo) {
      const annotate::CaptureCamera& cam = cams[std::size_t(c)];
      const render::Camera rc = cam.render_camera();
      const render::GeometryBuffers gb = render::render_geometry(scene, rc);
      render::RenderOptions ro;
      ro.ambient = look.ambient;
      ro.diffuse = look.diffuse;
      render::Image colour = render::render(scene, rc, ro);
      render::Image mask(cam.width, cam.height, 1, 0);
      render::DepthMap depth(cam.width, cam.height);
      std::mt19937_64 rng(o.seed * 1000003ull + std::uint64_t(job) * 31ull + std::uint64_t(c));
      std::normal_distribution<float> noise(0.0f, float(look.noise));
      for (int v = 0; v < cam.height; ++v) {
        const double t = double(v) / (cam.height - 1);
        const render::Color wall = look.wall_top + float(t) * (look.wall_bottom - look.wall_top);
        for (int u = 0; u < cam.width; ++u) {
          const std::size_t i = std::size_t(v) * cam.width + u;
          const int obj = gb.object[i];
          mask.data[i] = obj == 2 ? 255 : obj == 3 ? 192 : obj == 1 ? 128 : 0;
          depth.z[i] = obj >= 0 ? gb.depth.z[i] : 0.0f;
          const render::Color lit = obj >= 0 ? colour.get(u, v) : wall;
          const float ch[3] = {lit.x(), lit.y(), lit.z()};
          std::uint8_t* p = colour.pixel(u, v);
          for (int k = 0; k < 3; ++k) {
            const float x = (obj >= 0 ? ch[k] * look.tint[k] : ch[k]) + noise(rng);
            p[k] = std::uint8_t(std::lround(std::clamp(x, 0.0f, 1.0f) * 255.0f));
          }
        }
      }
      const std::string name = std::string(annotate::kOakInkCameras[std::size_t(c)]) + "_" + std::to_string(frame) + ".png";
      for (const char* stream : {"stream_release_v2", "stream_mask", "stream_depth"}) fs::create_directories(img / stream / seq_dir);
      render::write_png((img / "stream_release_v2" / seq_dir / name).string(), colour);
      render::write_png((img / "stream_mask" / seq_dir / name).string(), mask);
      render::write_depth_mm_png((img / "stream_depth" / seq_dir / name).string(), depth);
      for (std::size_t k = 0; k < hands.size(); ++k) {
        const annotate::SimulatedSequence& h = *hands[k];
        const annotate::TruthFrame& tf = h.frames[std::size_t(frame)];
        annotate::ImageSampleAnno an;
        an.info = {h.seq_id, o.timestamp, h.sbj_flag, frame, c};
        an.K = cam.K;
        an.T_cam_world = cam.T_cam_world();
        an.joints_cam = (tf.joints * cam.R.transpose()).rowwise() + cam.T.transpose();
        an.verts_cam = (hand_meshes[k].V * cam.R.transpose()).rowwise() + cam.T.transpose();
        an.hand_pose_quat = annotate::pose_quaternions(tf.pose);
        for (int i = 0; i < std::min<int>(10, int(h.shape.size())); ++i) an.hand_shape(i) = h.shape(i);
        an.hand_tsl = tf.tsl;
        an.T_world_object = tf.T_world_object;
        an.object_aabb_center = box.center();
        annotate::write_image_anno(anno, an);
      }
      ++written;
    }
    if (progress) progress(done += V, rep.samples);
  });
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rep.written = written;
  rep.kept = kept;
  if (o.capture) annotate::simulate_capture(layer, grasps, (fs::path(root) / "capture").string(), so, {}, handovers);
  json seq_list = json::array();
  for (const auto& r : recordings) {
    const annotate::SimulatedSequence& s = *r.front();
    json e = {{"seq_id", s.seq_id},
              {"timestamp", o.timestamp},
              {"interaction_id", s.grasp.interaction_id},
              {"object_id", s.grasp.object_id},
              {"repo_object_id", repo_ids.at(s.grasp.object_id)},
              {"category", s.grasp.category},
              {"intent", r.size() == 2 ? "handover" : ink::intent_name(s.grasp.intent)},
              {"subject", s.grasp.subject}};
    if (r.size() == 2) {
      e["receiver_interaction_id"] = r[1]->grasp.interaction_id;
      e["receiver"] = r[1]->grasp.subject;
    }
    seq_list.push_back(e);
  }
  const json report = {{"sequences", seq_list},
                       {"frames_per_sequence", F},
                       {"views", V},
                       {"cameras", std::vector<std::string>(annotate::kOakInkCameras.begin(), annotate::kOakInkCameras.begin() + V)},
                       {"seed", o.seed},
                       {"timestamp", o.timestamp},
                       {"image_size_px", {848, 480}},
                       {"capture", o.capture ? "capture/" : ""},
                       {"masks", "stream_mask: 0 background and desk, 128 object, 255 hand (sbj_flag 0), 192 a handover's "
                                 "receiver (sbj_flag 1)"},
                       {"depth", "stream_depth: uint16 PNG, camera z in mm, 0 empty"}};
  write_file_atomic((fs::path(root) / "export.json").string(), report.dump(1) + "\n");
  rep.bytes = folder_bytes(img);
  return rep;
}

}  // namespace oakink::image
