// The capture simulator: sequences animated from grasps, rendered masks, corrupted keypoint
// labels and MoCap observations, written in the lab formats of io.hpp / mocap.hpp.
#include "oakink/annotate/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "oakink/annotate/io.hpp"
#include "oakink/annotate/json_util.hpp"
#include "oakink/annotate/mocap.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/render/raster.hpp"
#include "oakink/render/views.hpp"

namespace oakink::annotate {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* kCameraNames[4] = {"north_east_color", "south_east_color", "north_west_color", "south_west_color"};

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// The direction a hand comes from or leaves to: from the object's centre towards the palm,
// and up.
Vec3 away_direction(const hand::RowMatXd& verts, const Vec3& centre, double up) {
  Vec3 away = verts.colwise().mean().transpose() - centre;
  away.z() = std::max(away.z(), 0.0);
  if (away.norm() < 1e-6) away = Vec3::UnitX();
  return (away.normalized() + Vec3(0, 0, up)).normalized();
}

std::string frame_stem(int f) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", f);
  return buf;
}

// A safe folder name of an object id ("mug/s0" -> "mug-s0").
std::string safe_name(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '-';
  return s;
}

// For each pixel of the distorted camera, the pinhole pixel its undistorted ray falls on
// (nearest; -1 outside): rendering is pinhole, so the pictures are resampled through it.
std::vector<int> distortion_map(const CaptureCamera& cam) {
  std::vector<int> map(std::size_t(cam.width) * cam.height, -1);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const Vec2 p = cam.undistort(Vec2(u, v));
      const int x = int(std::lround(p.x())), y = int(std::lround(p.y()));
      if (x >= 0 && y >= 0 && x < cam.width && y < cam.height) map[std::size_t(v) * cam.width + u] = y * cam.width + x;
    }
  return map;
}

}  // namespace

std::vector<CaptureCamera> capture_rig(std::uint64_t seed, bool distortion, double distance) {
  require(distance > 0 && std::isfinite(distance), "capture rig: the distance must be a positive fraction");
  std::mt19937_64 rng(seed * 7919 + 17);
  std::uniform_real_distribution<double> U(-1, 1);
  const Vec3 eyes[4] = {{0.75, 0.6, 0.7}, {0.75, -0.6, 0.7}, {-0.75, 0.6, 0.7}, {-0.75, -0.6, 0.7}};
  std::vector<CaptureCamera> cams;
  for (int i = 0; i < 4; ++i) {
    CaptureCamera c;
    c.name = kCameraNames[i];
    c.width = 848;
    c.height = 480;
    const double f = 615 + 5 * U(rng);
    c.K << f, 0, 423.5 + 4 * U(rng), 0, f + 2 * U(rng), 239.5 + 3 * U(rng), 0, 0, 1;
    c.dist = {0.06 * U(rng), 0.02 * U(rng), 0.001 * U(rng), 0.001 * U(rng), 0.0};
    if (!distortion) c.dist = {0, 0, 0, 0, 0};
    const Vec3 target(0, 0, 0.12);
    const render::Camera look =
        render::look_at(c.render_camera().intrinsics, target + distance * (eyes[i] - target), target, Vec3::UnitZ());
    c.R = look.R;
    c.T = look.t;
    cams.push_back(c);
  }
  return cams;
}

hand::RowMatXd world_vertices(const hand::HandLayer& layer, const hand::Pose48& pose, const Eigen::VectorXd& shape,
                              const Vec3& tsl) {
  hand::HandOutput out = layer.make_output(false);
  layer.forward(pose.data(), shape.size() ? shape.data() : nullptr, tsl.data(), out);
  return out.verts;
}

void hand_to_world(const hand::HandLayer& layer, const Eigen::Matrix4d& T, const hand::Pose48& pose_o,
                   const Eigen::VectorXd& shape, const Vec3& tsl_o, hand::Pose48& pose_w, Vec3& tsl_w) {
  hand::HandOutput rest = layer.make_output(false);
  const hand::Pose48 zero = hand::Pose48::Zero();
  layer.forward(zero.data(), shape.size() ? shape.data() : nullptr, nullptr, rest);
  const Vec3 J0 = rest.joints.row(0).transpose();
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  pose_w = pose_o;
  pose_w.head<3>() = hand::axis_angle(R * hand::rodrigues(pose_o.head<3>()));
  tsl_w = R * (J0 + tsl_o) + T.topRightCorner<3, 1>() - J0;
}

SimulatedSequence animate(const hand::HandLayer& layer, const SimGrasp& g, const SimulateOptions& o, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  SimulatedSequence seq;
  seq.grasp = g;
  seq.name = safe_name(g.object_id) + "_" + ink::released_intent_id(g.intent) + "_" + g.subject;
  seq.seq_id = seq.name;
  const int S = layer.num_shape();
  seq.shape = Eigen::VectorXd::Zero(S);
  for (int i = 0; i < std::min(S, 10); ++i) seq.shape(i) = g.hand.shape(i);
  // The object on the desk: a random turn about z, resting on z = 0, near the centre.
  const double yaw = M_PI * U(rng);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  double zmin = std::numeric_limits<double>::infinity();
  for (int v = 0; v < g.object.num_vertices(); ++v) zmin = std::min(zmin, (R * g.object.vertex(v)).z());
  Eigen::Matrix4d T0 = Eigen::Matrix4d::Identity();
  T0.topLeftCorner<3, 3>() = R;
  T0.topRightCorner<3, 1>() = Vec3(0.05 * U(rng), 0.05 * U(rng), -zmin);
  hand::Pose48 pose_g;
  Vec3 tsl_g;
  hand_to_world(layer, T0, g.hand.pose, seq.shape, g.hand.tsl, pose_g, tsl_g);
  // Where the hand comes from: away from the object, towards the palm, and up.
  geom::AABB box;
  for (int v = 0; v < g.object.num_vertices(); ++v) box.extend(g.object.vertex(v));
  const Vec3 centre = R * box.center() + T0.topRightCorner<3, 1>();
  const Vec3 away = away_direction(world_vertices(layer, pose_g, seq.shape, tsl_g), centre, 0.6);
  const Vec3 start = tsl_g + 0.2 * away;
  hand::HandOutput out = layer.make_output(false);
  for (int f = 0; f < o.frames; ++f) {
    const double tau = o.frames > 1 ? double(f) / (o.frames - 1) : 1.0;
    const double a = smoothstep(tau / 0.55), c = smoothstep((tau - 0.25) / 0.3), l = smoothstep((tau - 0.7) / 0.3);
    const Vec3 lift(0, 0, 0.12 * l);
    TruthFrame tf;
    tf.frame = frame_stem(f);
    tf.pose = pose_g;
    tf.pose.tail<45>() *= c;
    tf.tsl = start + a * (tsl_g - start) + lift;
    tf.T_world_object = T0;
    tf.T_world_object.topRightCorner<3, 1>() += lift;
    layer.forward(tf.pose.data(), seq.shape.data(), tf.tsl.data(), out);
    tf.joints = out.keypoints;
    seq.frames.push_back(tf);
  }
  // A MoCap frame turned and shifted against the world.
  seq.T_world_mocap.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(M_PI / 2 + 0.2 * U(rng), Vec3::UnitZ()) * Eigen::AngleAxisd(0.02 * U(rng), Vec3::UnitX()))
          .toRotationMatrix();
  seq.T_world_mocap.topRightCorner<3, 1>() = Vec3(0.9 + 0.1 * U(rng), -0.4 + 0.1 * U(rng), 0.02 * U(rng));
  return seq;
}

namespace {

Vec3 horizontal(Vec3 v) {
  v.z() = 0;
  return v.norm() < 1e-9 ? Vec3::UnitX() : Vec3(v.normalized());
}

}  // namespace

std::array<SimulatedSequence, 2> animate_handover(const hand::HandLayer& layer, const SimHandover& h,
                                                  const SimulateOptions& o, std::uint64_t seed) {
  require(o.frames >= 3, "capture simulate: at least 3 frames per sequence");
  if (h.giver.object_id != h.receiver.object_id)
    throw InvalidInputError("handover " + h.giver.interaction_id + " / " + h.receiver.interaction_id +
                            ": the giver holds " + h.giver.object_id + ", the receiver " + h.receiver.object_id);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  const SimGrasp* grasp[2] = {&h.giver, &h.receiver};
  std::array<SimulatedSequence, 2> seq;
  const std::string id = safe_name(h.giver.object_id) + "_" + ink::released_intent_id(ink::Intent::HandOut) + "_" +
                         h.giver.subject + "_" + h.receiver.subject;
  const int S = layer.num_shape();
  for (int k = 0; k < 2; ++k) {
    seq[k].grasp = *grasp[k];
    seq[k].seq_id = id;
    seq[k].sbj_flag = k;
    seq[k].name = k == 0 ? id : id + "-receiver";
    seq[k].shape = Eigen::VectorXd::Zero(S);
    for (int i = 0; i < std::min(S, 10); ++i) seq[k].shape(i) = grasp[k]->hand.shape(i);
  }
  // The object in the air: a random turn about z, its box centre 15 cm above the desk, near the
  // rig's centre.
  const geom::Mesh& object = h.giver.object;
  geom::AABB box;
  for (int v = 0; v < object.num_vertices(); ++v) box.extend(object.vertex(v));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI * U(rng), Vec3::UnitZ()).toRotationMatrix();
  Eigen::Matrix4d T0 = Eigen::Matrix4d::Identity();
  T0.topLeftCorner<3, 3>() = R;
  T0.topRightCorner<3, 1>() = Vec3(0.04 * U(rng), 0.04 * U(rng), 0.15) - R * box.center();
  const Vec3 centre = R * box.center() + T0.topRightCorner<3, 1>();
  hand::Pose48 pose[2];
  Vec3 tsl[2], away[2];
  for (int k = 0; k < 2; ++k) {
    hand_to_world(layer, T0, grasp[k]->hand.pose, seq[k].shape, grasp[k]->hand.tsl, pose[k], tsl[k]);
    away[k] = away_direction(world_vertices(layer, pose[k], seq[k].shape, tsl[k]), centre, 0.3);
  }
  // The giver brings the object 6 cm forward (from its side), the receiver takes it 8 cm back.
  const Vec3 bring = -0.06 * horizontal(away[0]), take = 0.08 * horizontal(away[1]);
  hand::HandOutput out = layer.make_output(false);
  for (int f = 0; f < o.frames; ++f) {
    const double tau = double(f) / (o.frames - 1);
    const double forward = smoothstep(tau / 0.45), reach = smoothstep(tau / 0.5), close = smoothstep((tau - 0.2) / 0.3);
    const double release = smoothstep((tau - 0.6) / 0.2), withdraw = smoothstep((tau - 0.65) / 0.35);
    const double taken = smoothstep((tau - 0.75) / 0.25);
    const Vec3 shift = (forward - 1) * bring + taken * take;  // of the object from T0
    TruthFrame tf[2];
    for (int k = 0; k < 2; ++k) {
      tf[k].frame = frame_stem(f);
      tf[k].T_world_object = T0;
      tf[k].T_world_object.topRightCorner<3, 1>() += shift;
      tf[k].pose = pose[k];
    }
    // The giver: moves with the object until it lets go (the receiver takes the object only
    // later), then the fingers open and the hand withdraws from where it let go.
    tf[0].pose.tail<45>() *= 1 - release;
    tf[0].tsl = tsl[0] + (forward - 1) * bring + 0.2 * withdraw * away[0];
    // The receiver: from 20 cm away, the fingers closing on the way, then with the object.
    const Vec3 start = tsl[1] + 0.2 * away[1];
    tf[1].pose.tail<45>() *= close;
    tf[1].tsl = start + reach * (tsl[1] - start) + taken * take;
    for (int k = 0; k < 2; ++k) {
      layer.forward(tf[k].pose.data(), seq[k].shape.data(), tf[k].tsl.data(), out);
      tf[k].joints = out.keypoints;
      seq[k].frames.push_back(tf[k]);
      seq[1 - k].other_hand.push_back(out.verts);
    }
  }
  // One MoCap frame for both (one recording).
  seq[0].T_world_mocap.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(M_PI / 2 + 0.2 * U(rng), Vec3::UnitZ()) * Eigen::AngleAxisd(0.02 * U(rng), Vec3::UnitX()))
          .toRotationMatrix();
  seq[0].T_world_mocap.topRightCorner<3, 1>() = Vec3(0.9 + 0.1 * U(rng), -0.4 + 0.1 * U(rng), 0.02 * U(rng));
  seq[1].T_world_mocap = seq[0].T_world_mocap;
  return seq;
}

namespace {

json truth_json(const SimulatedSequence& s, const SimulateOptions& o, const std::string& side) {
  json frames = json::array();
  for (const auto& f : s.frames) {
    json jf;
    jf["frame"] = f.frame;
    jf["pose"] = std::vector<double>(f.pose.data(), f.pose.data() + 48);
    jf["tsl_m"] = {f.tsl.x(), f.tsl.y(), f.tsl.z()};
    jf["joints21_world_m"] = json_rows(f.joints);
    jf["T_world_object"] = json_rows(f.T_world_object);
    frames.push_back(jf);
  }
  json j;
  j["sequence"] = s.name;
  j["seq_id"] = s.seq_id.empty() ? s.name : s.seq_id;
  j["sbj_flag"] = s.sbj_flag;
  j["interaction_id"] = s.grasp.interaction_id;
  j["object_id"] = s.grasp.object_id;
  j["category"] = s.grasp.category;
  j["intent"] = ink::intent_name(s.grasp.intent);
  j["subject"] = s.grasp.subject;
  j["side"] = side;
  j["hand_model"] = o.hand_model;
  j["fps"] = o.fps;
  j["shape"] = std::vector<double>(s.shape.data(), s.shape.data() + s.shape.size());
  j["T_world_mocap"] = json_rows(s.T_world_mocap);
  j["frames"] = frames;
  j["settings"] = {{"noise_px", o.noise_px},         {"outliers", o.outliers},
                   {"occluded_drop", o.occluded_drop}, {"missing_view", o.missing_view},
                   {"marker_noise_m", o.marker_noise_m}, {"marker_dropout", o.marker_dropout},
                   {"markers", o.markers}};
  return j;
}

// Marker positions on the object: farthest-point samples of its vertices, 6 mm out along
// the vertex normal (markers sit on small posts).
MarkerSet place_markers(const geom::Mesh& object, int n) {
  const geom::MatX3d N = geom::vertex_normals(object);
  MarkerSet m;
  std::vector<double> dist(object.num_vertices(), std::numeric_limits<double>::infinity());
  int pick = 0;
  for (int k = 0; k < std::min(n, object.num_vertices()); ++k) {
    char name[16];
    std::snprintf(name, sizeof name, "M%d", k + 1);  // "M" + to_string() trips GCC 12's -Wrestrict
    m.names.push_back(name);
    m.object_m.push_back(object.vertex(pick) + 0.006 * N.row(pick).transpose().normalized());
    int best = 0;
    for (int v = 0; v < object.num_vertices(); ++v) {
      dist[v] = std::min(dist[v], (object.vertex(v) - object.vertex(pick)).squaredNorm());
      if (dist[v] > dist[best]) best = v;
    }
    pick = best;
  }
  return m;
}

void write_sequence(const hand::HandLayer& layer, const std::vector<CaptureCamera>& cams,
                    const std::vector<std::vector<int>>& maps, const SimulatedSequence& s, const std::string& dir,
                    const SimulateOptions& o, std::uint64_t seed) {
  const std::string side = layer.model().side == hand::Side::Right ? "right" : "left";
  fs::create_directories(dir);
  geom::write_obj(dir + "/object.obj", s.grasp.object);
  // MoCap.
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ull);
  std::normal_distribution<double> N01(0, 1);
  std::uniform_real_distribution<double> U01(0, 1);
  const MarkerSet markers = place_markers(s.grasp.object, o.markers);
  write_markers_json(dir + "/markers.json", markers);
  const Eigen::Matrix4d T_mocap_world = s.T_world_mocap.inverse();
  MocapRecording rec;
  rec.marker_names = markers.names;
  for (std::size_t f = 0; f < s.frames.size(); ++f) {
    rec.frames.push_back(int(f));
    std::vector<Vec3> row;
    for (const Vec3& m : markers.object_m) {
      if (U01(rng) < o.marker_dropout) {
        row.push_back(Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
        continue;
      }
      const Eigen::Vector4d p = T_mocap_world * s.frames[f].T_world_object * m.homogeneous();
      row.push_back(p.head<3>() + o.marker_noise_m * Vec3(N01(rng), N01(rng), N01(rng)));
    }
    rec.positions.push_back(row);
  }
  write_mocap_csv(dir + "/mocap.csv", rec);
  json pairs = json::array();
  for (int k = 0; k < 12; ++k) {
    const Vec3 w(0.6 * (2 * U01(rng) - 1), 0.5 * (2 * U01(rng) - 1), 0.5 * U01(rng));
    const Vec3 m = (T_mocap_world * w.homogeneous()).head<3>() + 0.3 * o.marker_noise_m * Vec3(N01(rng), N01(rng), N01(rng));
    pairs.push_back({{"world", {w.x(), w.y(), w.z()}}, {"mocap", {m.x(), m.y(), m.z()}}});
  }
  std::ofstream(dir + "/mocap_calibration.json") << json{{"unit", "m"}, {"pairs", pairs}}.dump(1) << "\n";
  std::ofstream(dir + "/truth.json") << truth_json(s, o, side).dump(1) << "\n";

  // Per frame and view: render, labels, masks (frames in parallel, each with its own stream).
  for (const auto& c : cams) {
    fs::create_directories(dir + "/keypoints/" + c.name);
    fs::create_directories(dir + "/masks/" + c.name);
    if (o.images) fs::create_directories(dir + "/images/" + c.name);
  }
  const int F = int(s.frames.size());
  parallel_for(F, o.threads, [&](int f, int) {
    std::mt19937_64 r(seed * 1000003ull + std::uint64_t(f) * 7777ull + 1);
    std::normal_distribution<double> n01(0, 1);
    std::uniform_real_distribution<double> u01(0, 1);
    const TruthFrame& tf = s.frames[f];
    geom::Mesh object = s.grasp.object;
    geom::transform(object, tf.T_world_object.topLeftCorner<3, 3>(), tf.T_world_object.topRightCorner<3, 1>());
    geom::Mesh hand_mesh;
    hand_mesh.V = world_vertices(layer, tf.pose, s.shape, tf.tsl);
    hand_mesh.F = layer.model().faces;
    render::Scene scene;
    scene.add(object, render::Coloring::Auto);
    scene.add(hand_mesh, render::Coloring::Uniform).color = render::kSkin;
    geom::Mesh other_mesh;  // a handover's other hand (scene object 2; the scene keeps a pointer)
    if (!s.other_hand.empty()) {
      other_mesh.V = s.other_hand[std::size_t(f)];
      other_mesh.F = layer.model().faces;
      scene.add(other_mesh, render::Coloring::Uniform).color = render::kSkin;
    }
    for (std::size_t ci = 0; ci < cams.size(); ++ci) {
      const CaptureCamera& cam = cams[ci];
      const std::vector<int>& map = maps[ci];
      const render::Camera rc = cam.render_camera();
      const render::GeometryBuffers gb = render::render_geometry(scene, rc);
      render::Image mask(cam.width, cam.height, 1, 0);
      for (std::size_t i = 0; i < map.size(); ++i)
        if (map[i] >= 0 && gb.object[map[i]] >= 0) mask.data[i] = 255;
      render::write_png(dir + "/masks/" + cam.name + "/" + tf.frame + ".png", mask);
      if (o.images) {
        render::RenderOptions ro;
        ro.background = render::Color(0.55f, 0.5f, 0.45f);
        const render::Image pin = render::render(scene, rc, ro);
        render::Image img = render::Image::filled(cam.width, cam.height, ro.background);
        for (std::size_t i = 0; i < map.size(); ++i)
          if (map[i] >= 0) std::copy_n(pin.data.data() + 3 * std::size_t(map[i]), 3, img.data.data() + 3 * i);
        render::write_png(dir + "/images/" + cam.name + "/" + tf.frame + ".png", img);
      }
      if (u01(r) < o.missing_view) continue;  // no label file for this view
      HandKeypoints kp;
      for (int j = 0; j < 21; ++j) {
        const Vec3 Xc = cam.to_camera(tf.joints.row(j).transpose());
        if (Xc.z() <= 0.01) continue;
        const Vec2 uv = cam.project_camera(Xc);
        if (uv.x() < 0 || uv.y() < 0 || uv.x() > cam.width - 1 || uv.y() > cam.height - 1) continue;
        // Visibility from the pinhole z-buffer: covered by the object or the other hand, or by
        // the hand's surface more than 12 mm in front of the joint (a finger's half-thickness is ~9 mm).
        const Vec3 ph = cam.K * (Xc / Xc.z());
        const int x = std::clamp(int(std::lround(ph.x())), 0, cam.width - 1);
        const int y = std::clamp(int(std::lround(ph.y())), 0, cam.height - 1);
        const std::size_t i = std::size_t(y) * gb.width + x;
        const double z = gb.depth.z[i];
        const bool occluded = gb.object[i] >= 0 && ((gb.object[i] != 1 && z < Xc.z() - 0.002) ||
                                                    (gb.object[i] == 1 && z < Xc.z() - 0.012));
        double conf = 0.75 + 0.25 * u01(r), sigma = o.noise_px;
        if (occluded) {
          if (u01(r) < o.occluded_drop) continue;
          conf = 0.3 + 0.2 * u01(r);
          sigma *= 2;
        }
        Vec2 p = uv + sigma * Vec2(n01(r), n01(r));
        if (u01(r) < o.outliers) {
          if (u01(r) < 0.5) {  // another joint's position
            const int other = (j + 1 + int(u01(r) * 20)) % 21;
            const Vec3 Xo = cam.to_camera(tf.joints.row(other).transpose());
            p = cam.project_camera(Xo) + o.noise_px * Vec2(n01(r), n01(r));
          } else {  // a random point near the hand
            p = uv + Vec2(60 * (2 * u01(r) - 1), 60 * (2 * u01(r) - 1));
          }
          conf = 0.6 + 0.4 * u01(r);
        }
        kp.uvc.row(j) << p.x(), p.y(), conf;
      }
      const bool right = side == "right";
      write_openpose_json(dir + "/keypoints/" + cam.name + "/" + tf.frame + ".json", right ? &kp : nullptr,
                          right ? nullptr : &kp);
    }
  });
}

}  // namespace

std::vector<SimulatedSequence> animate_all(const hand::HandLayer& layer, const std::vector<SimGrasp>& grasps,
                                           const SimulateOptions& o, const std::vector<SimHandover>& handovers) {
  require(!grasps.empty() || !handovers.empty(), "capture simulate: no grasps to animate");
  require(o.frames >= 3, "capture simulate: at least 3 frames per sequence");
  std::vector<SimulatedSequence> seqs;
  // Unique seq ids when an object, intent and subject repeat.
  const auto unique_id = [&](const std::string& id) {
    std::string u = id;
    for (int k = 1; std::any_of(seqs.begin(), seqs.end(), [&](const auto& q) { return q.seq_id == u; }); ++k)
      u = id + "_" + std::to_string(k);
    return u;
  };
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    SimulatedSequence s = animate(layer, grasps[i], o, o.seed * 1000 + i);
    s.name = s.seq_id = unique_id(s.seq_id);
    seqs.push_back(std::move(s));
  }
  for (std::size_t k = 0; k < handovers.size(); ++k) {
    std::array<SimulatedSequence, 2> pair = animate_handover(layer, handovers[k], o, o.seed * 1000 + grasps.size() + k);
    const std::string id = unique_id(pair[0].seq_id);
    for (SimulatedSequence& s : pair) {
      s.name = id + s.name.substr(s.seq_id.size());  // the receiver's "-receiver" kept
      s.seq_id = id;
      seqs.push_back(std::move(s));
    }
  }
  return seqs;
}

std::vector<SimulatedSequence> simulate_capture(const hand::HandLayer& layer, const std::vector<SimGrasp>& grasps,
                                                const std::string& dir, const SimulateOptions& o,
                                                const std::function<void(int, int)>& progress,
                                                const std::vector<SimHandover>& handovers) {
  std::vector<SimulatedSequence> seqs = animate_all(layer, grasps, o, handovers);
  const std::vector<CaptureCamera> cams = capture_rig(o.seed, o.distortion, o.rig_distance);
  fs::create_directories(dir + "/cameras");
  write_easymocap_cameras(dir + "/cameras", cams);
  write_cameras_json(dir + "/cameras/cameras.json", cams);
  std::vector<std::vector<int>> maps(cams.size());
  parallel_for(int(cams.size()), o.threads, [&](int c, int) { maps[c] = distortion_map(cams[c]); });
  json list = json::array();
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    const SimulatedSequence& s = seqs[i];
    write_sequence(layer, cams, maps, s, dir + "/" + s.name, o, o.seed * 1000 + i);
    list.push_back({{"sequence", s.name},
                    {"seq_id", s.seq_id},
                    {"sbj_flag", s.sbj_flag},
                    {"interaction_id", s.grasp.interaction_id},
                    {"frames", s.frames.size()}});
    if (progress) progress(int(i + 1), int(seqs.size()));
  }
  std::ofstream(dir + "/sequences.json") << json{{"cameras", "cameras"}, {"sequences", list}}.dump(1) << "\n";
  return seqs;
}

std::optional<std::vector<SimulatedEntry>> simulated_sequences(const std::string& dir) {
  const std::string path = dir + "/sequences.json";
  if (!fs::exists(path)) return std::nullopt;
  const json j = read_json(path);
  require(j.contains("sequences") && j["sequences"].is_array(), path + ": no \"sequences\" list");
  std::vector<SimulatedEntry> entries;
  for (const auto& s : j["sequences"]) {
    require(s.contains("sequence") && s["sequence"].is_string(), path + ": a sequence without its \"sequence\" name");
    SimulatedEntry e;
    e.folder = s["sequence"].get<std::string>();
    e.seq_id = s.contains("seq_id") && s["seq_id"].is_string() ? s["seq_id"].get<std::string>() : e.folder;
    require(!s.contains("sbj_flag") || (s["sbj_flag"].is_number_integer() && (s["sbj_flag"] == 0 || s["sbj_flag"] == 1)),
            path + ": sequence " + e.folder + ": sbj_flag must be 0 or 1");
    e.sbj_flag = s.value("sbj_flag", 0);
    entries.push_back(std::move(e));
  }
  return entries;
}

SimulatedSequence read_truth(const std::string& seq_dir) {
  const std::string path = seq_dir + "/truth.json";
  const json j = read_json(path);
  SimulatedSequence s;
  s.name = j.value("sequence", "");
  s.seq_id = j.value("seq_id", s.name);
  s.sbj_flag = j.value("sbj_flag", 0);
  s.grasp.interaction_id = j.value("interaction_id", "");
  s.grasp.object_id = j.value("object_id", "");
  s.grasp.category = j.value("category", "");
  s.grasp.intent = ink::parse_intent(j.value("intent", "hold"));
  s.grasp.subject = j.value("subject", "");
  s.side = j.value("side", "right");
  s.hand_model = j.value("hand_model", "open");
  s.fps = j.value("fps", 30.0);
  const auto shape = j.at("shape").get<std::vector<double>>();
  s.shape = Eigen::Map<const Eigen::VectorXd>(shape.data(), Eigen::Index(shape.size()));
  s.T_world_mocap = rows_from_json(j.at("T_world_mocap"), 4, path + ": T_world_mocap", 4);
  for (const auto& jf : j.at("frames")) {
    TruthFrame f;
    f.frame = jf.at("frame").get<std::string>();
    const auto pose = jf.at("pose").get<std::vector<double>>();
    require(pose.size() == 48, path + ": frame " + f.frame + ": pose must have 48 values");
    f.pose = Eigen::Map<const hand::Pose48>(pose.data());
    const auto tsl = jf.at("tsl_m").get<std::vector<double>>();
    require(tsl.size() == 3, path + ": frame " + f.frame + ": tsl_m must have 3 values");
    f.tsl = Vec3(tsl[0], tsl[1], tsl[2]);
    f.joints = rows_from_json(jf.at("joints21_world_m"), 3, path + ": joints21_world_m", 21);
    f.T_world_object = rows_from_json(jf.at("T_world_object"), 4, path + ": T_world_object", 4);
    s.frames.push_back(f);
  }
  return s;
}

}  // namespace oakink::annotate
