// `oakink capture simulate`, `oakink annotate fit`, `oakink annotate eval` and `oakink
// annotate store`: the annotation pipeline of a multi-view capture (docs/annotate.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "oakink/annotate/capture.hpp"
#include "oakink/annotate/evaluate.hpp"
#include "oakink/annotate/fit.hpp"
#include "oakink/annotate/io.hpp"
#include "oakink/annotate/layout.hpp"
#include "oakink/annotate/mocap.hpp"
#include "oakink/annotate/overlay.hpp"
#include "oakink/annotate/results.hpp"
#include "oakink/annotate/simulate.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/render/image.hpp"
#include "oakink/render/views.hpp"
#include "oakink/repo/store.hpp"

using nlohmann::json;
namespace fs = std::filesystem;

namespace oakink::cli {
namespace {

using namespace oakink::annotate;

// ---- capture simulate ----
struct SimulateArgs {
  std::string repo, out, model = "open";
  int sequences = 4, handovers = 0;
  SimulateOptions o;
  bool no_progress = false;
};

void capture_simulate(SimulateArgs& a) {
  const repo::Repository r = repo::Repository::open(a.repo);
  const std::vector<SimGrasp> grasps = grasps_for_simulation(r, a.sequences);
  const std::vector<SimHandover> handovers = handovers_for_simulation(r, a.handovers);
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
  a.o.hand_model = a.model;
  Progress progress("capture simulate", grasps.size() + 2 * handovers.size(), !a.no_progress);
  const auto seqs =
      simulate_capture(*layers.right, grasps, a.out, a.o, [&](int, int) { progress.advance(); }, handovers);
  progress.finish();
  std::cout << "simulated " << seqs.size() << " sequences x " << a.o.frames << " frames x 4 views into " << a.out
            << " (noise " << a.o.noise_px << " px, outliers " << a.o.outliers * 100 << " %)\n";
}

// ---- annotate fit ----
struct FitArgs {
  std::string capture, cameras, keypoints, masks, object, object_poses, markers, mocap, mocap_to_world, out;
  std::string side = "right", model = "open", temporal = "second-difference", solver = "lm", format = "auto";
  std::string sequence_id, timestamp = "1970-01-01-00-00-00";
  std::string layout_id;  // the layout's seq id when it is not sequence_id (a handover's receiver)
  int sbj_flag = 0;
  bool no_silhouette = false, no_penetration = false, no_object_smoothing = false, triangulate_only = false, no_layout = false, no_progress = false;
  int threads = 0, person = -1;
  double fps = 30;
};

KeypointFormat parse_format(const std::string& s) {
  if (s == "auto") return KeypointFormat::Auto;
  if (s == "openpose") return KeypointFormat::OpenPose;
  if (s == "coco-wholebody" || s == "coco") return KeypointFormat::CocoWholeBody;
  if (s == "plain") return KeypointFormat::Plain;
  throw InvalidInputError("--keypoint-format must be auto, openpose, coco-wholebody or plain, not '" + s + "'");
}

CaptureFiles files_of(const FitArgs& a, hand::Side side) {
  CaptureFiles c;
  c.name = a.sequence_id;
  c.cameras = a.cameras;
  c.keypoints = a.keypoints;
  c.masks = a.masks;
  c.object = a.object;
  c.object_poses = a.object_poses;
  c.markers = a.markers;
  c.mocap = a.mocap;
  c.mocap_to_world = a.mocap_to_world;
  c.format = parse_format(a.format);
  c.person = a.person;
  c.side = side;
  c.smooth_object = !a.no_object_smoothing;
  c.fps = a.fps;
  c.threads = a.threads;
  return c;
}

// The fit of one sequence into `out` (fit.json and the OakInk-Image layout).
json fit_one(const FitArgs& a, const hand::HandLayer& layer, LoadedCapture& s, const std::string& out) {
  FitOptions o;
  o.temporal = parse_temporal(a.temporal);
  if (a.solver == "adam") o.solver = Solver::Adam;
  else if (a.solver != "lm") throw InvalidInputError("--solver must be lm or adam, not '" + a.solver + "'");
  o.use_silhouette = !a.no_silhouette;
  o.use_penetration = !a.no_penetration;
  o.threads = a.threads;
  o.fps = a.fps;
  FitWriteInfo info;
  info.sequence = s.name;
  info.hand_model = a.model;
  info.solver = a.solver;
  info.temporal = a.temporal;
  info.fps = a.fps;
  info.object_path = a.object;
  info.object_poses_from = s.poses_from;
  info.object_poses = s.object_poses;
  fs::create_directories(out);
  if (a.triangulate_only) {
    std::vector<TriangulatedHand> tri;
    for (const auto& v : s.input.keypoints.views) tri.push_back(triangulate_hand(s.input.cameras, v, o.triangulate));
    write_triangulation_json(out + "/fit.json", s.input.keypoints.frames, tri, info);
    return {{"sequence", s.name}, {"frames", tri.size()}, {"solver", "triangulation"}};
  }
  const SequenceFit fit = fit_sequence(layer, s.input, o);
  write_fit_json(out + "/fit.json", fit, s.input.cameras, info);
  if (!a.no_layout) {
    // OakInk-Image layout: one sample per frame and camera (cam_id = index of the camera).
    geom::AABB box;
    if (s.object)
      for (int v = 0; v < s.object->mesh.num_vertices(); ++v) box.extend(s.object->mesh.vertex(v));
    for (std::size_t f = 0; f < fit.frames.size(); ++f) {
      const FrameFit& fr = fit.frames[f];
      for (std::size_t c = 0; c < s.input.cameras.size(); ++c) {
        const CaptureCamera& cam = s.input.cameras[c];
        ImageSampleAnno an;
        an.info = {a.layout_id.empty() ? s.name : a.layout_id, a.timestamp, a.sbj_flag, int(f), int(c)};
        an.K = cam.K;
        an.T_cam_world = cam.T_cam_world();
        an.joints_cam = (fr.joints * cam.R.transpose()).rowwise() + cam.T.transpose();
        an.verts_cam = (fr.verts * cam.R.transpose()).rowwise() + cam.T.transpose();
        an.hand_pose_quat = pose_quaternions(fr.pose);
        for (int i = 0; i < std::min<int>(10, int(fit.shape.size())); ++i) an.hand_shape(i) = fit.shape(i);
        an.hand_tsl = fr.tsl;
        if (s.object) {
          an.T_world_object = s.object_poses[f].T_world_object;
          an.object_aabb_center = box.center();
        }
        write_image_anno(out + "/oakink_image/anno", an);
      }
    }
  }
  int flagged = 0;
  double repj = 0;
  for (const auto& f : fit.frames) {
    flagged += !f.converged || f.too_few_views || f.interpolated;
    repj += f.terms.repj_px;
  }
  return {{"sequence", s.name},
          {"frames", fit.frames.size()},
          {"flagged_frames", flagged},
          {"mean_reprojection_px", repj / double(fit.frames.size())},
          {"seconds", fit.times.total_s},
          {"frames_per_second", double(fit.frames.size()) / std::max(fit.times.total_s, 1e-9)}};
}

// --capture SEQ fills the inputs from a simulator's sequence folder.
FitArgs with_capture(FitArgs a, const std::string& seq) {
  const CaptureFiles c = capture_files(seq);
  a.keypoints = c.keypoints;
  if (a.cameras.empty()) a.cameras = c.cameras;
  if (a.masks.empty()) a.masks = c.masks;
  if (a.object.empty() && !c.object.empty()) {
    a.object = c.object;
    a.markers = c.markers;
    a.mocap = c.mocap;
    a.mocap_to_world = c.mocap_to_world;
  }
  a.sequence_id = c.name;
  return a;
}

void annotate_fit(const FitArgs& a) {
  if (a.out.empty()) throw InvalidInputError("annotate fit needs --out DIR");
  const hand::Side side = a.side == "left" ? hand::Side::Left : hand::Side::Right;
  if (a.side != "left" && a.side != "right") throw InvalidInputError("--side must be right or left, not '" + a.side + "'");
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
  const hand::HandLayer& layer = side == hand::Side::Right ? *layers.right : *layers.left;
  // A simulator root (sequences.json) fits every sequence into OUT/<sequence>/.
  std::vector<std::pair<FitArgs, std::string>> jobs;
  if (!a.capture.empty()) {
    if (const auto entries = simulated_sequences(a.capture)) {
      for (const SimulatedEntry& e : *entries) {
        FitArgs one = with_capture(a, a.capture + "/" + e.folder);
        one.layout_id = e.seq_id;
        one.sbj_flag = e.sbj_flag;
        jobs.emplace_back(one, a.out + "/" + e.folder);
      }
    } else {
      jobs.emplace_back(with_capture(a, a.capture), a.out);
    }
  } else {
    if (a.cameras.empty() || a.keypoints.empty()) throw InvalidInputError("annotate fit needs --cameras and --keypoints (or --capture)");
    jobs.emplace_back(a, a.out);
  }
  // Read and check every input before writing anything.
  std::vector<LoadedCapture> loaded;
  for (const auto& [args, out] : jobs) loaded.push_back(load_capture(files_of(args, side)));
  Progress progress("annotate fit", jobs.size(), !a.no_progress);
  json results = json::array();
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    results.push_back(fit_one(jobs[i].first, layer, loaded[i], jobs[i].second));
    progress.advance(1, loaded[i].name);
  }
  progress.finish();
  for (const auto& r : results) {
    if (r.contains("frames_per_second"))
      std::printf("%s: %d frames, %d flagged, reprojection %.2f px, %.2f s (%.1f frames/s)\n",
                  r["sequence"].get<std::string>().c_str(), r["frames"].get<int>(), r["flagged_frames"].get<int>(),
                  r["mean_reprojection_px"].get<double>(), r["seconds"].get<double>(),
                  r["frames_per_second"].get<double>());
    else
      std::printf("%s: %d frames triangulated\n", r["sequence"].get<std::string>().c_str(), r["frames"].get<int>());
  }
  std::printf("wrote %s\n", a.out.c_str());
}

// ---- annotate eval ----
struct EvalArgs {
  std::string truth, fit, pictures;
  bool json = false;
};

json num(double v) { return std::isfinite(v) ? json(std::round(v * 1e4) / 1e4) : json(nullptr); }

json score_json(const FrameScore& s) {
  return {{"frame", s.frame},
          {"mpjpe_mm", num(s.mpjpe_mm)},
          {"mpjpe_wrist_relative_mm", num(s.mpjpe_rel_mm)},
          {"pa_mpjpe_mm", num(s.pa_mpjpe_mm)},
          {"mpvpe_mm", num(s.mpvpe_mm)},
          {"mpvpe_wrist_relative_mm", num(s.mpvpe_rel_mm)},
          {"penetration_mm", num(s.penetration_mm)},
          {"truth_penetration_mm", num(s.truth_penetration_mm)},
          {"contact_iou", num(s.contact_iou)},
          {"object_translation_mm", num(s.object_t_mm)},
          {"object_rotation_deg", num(s.object_r_deg)},
          {"flagged", s.flagged}};
}

void picture(const std::string& seq_dir, const SimulatedSequence& truth, const FitRecord& fit,
             const std::string& path) {
  const std::vector<CaptureCamera> cams = read_cameras((fs::path(seq_dir).parent_path() / "cameras").string());
  std::vector<std::string> names;
  for (const auto& c : cams) names.push_back(c.name);
  const KeypointFrames kp = read_keypoint_folders(seq_dir + "/keypoints", names, truth.side == "left" ? hand::Side::Left : hand::Side::Right);
  const int f = int(std::lround(0.62 * (truth.frames.size() - 1)));  // holding the object
  std::vector<render::Image> views;
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const std::string frame = truth.frames[f].frame;
    render::Image base;
    const std::string img = seq_dir + "/images/" + cams[c].name + "/" + frame + ".png";
    if (fs::exists(img))
      base = render::read_png(img, 3);
    else if (fs::exists(seq_dir + "/masks/" + cams[c].name + "/" + frame + ".png"))
      base = render::read_png(seq_dir + "/masks/" + cams[c].name + "/" + frame + ".png", 1);
    OverlayLayers L;
    L.truth = &truth.frames[f].joints;
    L.fit = &fit.frames[f].joints;
    if (fit.frames[f].has_hand) L.fit_verts = &fit.frames[f].verts;
    const auto it = std::find(kp.frames.begin(), kp.frames.end(), frame);
    if (it != kp.frames.end()) L.labels = &kp.views[it - kp.frames.begin()][c];
    const render::Image full = overlay_view(cams[c], base, L);
    // The whole view and a zoom on the hand (the truth's joints, 60 px around).
    Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
    for (int j = 0; j < 21; ++j) {
      const Eigen::Vector2d uv = cams[c].project(truth.frames[f].joints.row(j).transpose());
      lo = lo.cwiseMin(uv), hi = hi.cwiseMax(uv);
    }
    const double half = std::max(0.5 * (hi - lo).maxCoeff() + 60, 60.0);
    views.push_back(render::add_caption(full, cams[c].name + " frame " + frame));
    views.push_back(render::add_caption(crop_zoom(full, 0.5 * (lo + hi), half, full.width, full.height), "zoom"));
  }
  render::Image sheet = render::tile(views, 4, render::Color(1, 1, 1), 4);
  sheet = render::add_caption(sheet, truth.name + ": green = truth, red = fit (pink dots: its vertices), blue = 2D labels "
                                     "(paler = lower confidence)");
  render::write_png(path, sheet);
}

void annotate_eval(const EvalArgs& a) {
  std::vector<std::pair<std::string, std::string>> pairs;  // (sequence folder, fit.json)
  if (const auto entries = simulated_sequences(a.truth)) {
    for (const SimulatedEntry& e : *entries) pairs.emplace_back(a.truth + "/" + e.folder, a.fit + "/" + e.folder + "/fit.json");
  } else {
    pairs.emplace_back(a.truth, a.fit + "/fit.json");
  }
  EvalReport report;
  std::map<std::string, ink::OwnedHandLayers> layers;
  for (const auto& [seq_dir, fit_path] : pairs) {
    const SimulatedSequence truth = read_truth(seq_dir);
    const FitRecord fit = read_fit_json(fit_path);
    if (!layers.count(truth.hand_model)) layers.emplace(truth.hand_model, ink::hand_layers_from_spec(truth.hand_model));
    const hand::HandLayer& layer = truth.side == "left" ? *layers.at(truth.hand_model).left : *layers.at(truth.hand_model).right;
    std::optional<ObjectModel> object;
    if (fs::exists(seq_dir + "/object.obj")) object = load_object_model(seq_dir + "/object.obj");
    report.sequences.push_back(score_sequence(layer, truth, fit, object ? &*object : nullptr));
    if (!a.pictures.empty()) {
      fs::create_directories(a.pictures);
      picture(seq_dir, truth, fit, a.pictures + "/" + truth.name + ".png");
    }
  }
  summarise(report);
  if (a.json) {
    json j;
    json seqs = json::array();
    for (const auto& s : report.sequences) {
      json frames = json::array();
      for (const auto& f : s.frames) frames.push_back(score_json(f));
      seqs.push_back({{"sequence", s.sequence},
                      {"mean", score_json(s.mean)},
                      {"jitter_fit_m_s2", num(s.jitter_fit)},
                      {"jitter_truth_m_s2", num(s.jitter_truth)},
                      {"flagged_frames", s.flagged},
                      {"fit_seconds", s.fit_seconds},
                      {"frames", frames}});
    }
    j["sequences"] = seqs;
    j["overall"] = score_json(report.overall.mean);
    j["overall"]["jitter_fit_m_s2"] = num(report.overall.jitter_fit);
    j["overall"]["jitter_truth_m_s2"] = num(report.overall.jitter_truth);
    j["overall"]["flagged_frames"] = report.overall.flagged;
    j["overall"]["fit_seconds"] = report.overall.fit_seconds;
    std::cout << j.dump(1) << "\n";
    return;
  }
  auto cell = [](double v) {
    char b[32];
    if (std::isfinite(v)) std::snprintf(b, sizeof b, "%7.2f", v);
    else std::snprintf(b, sizeof b, "%7s", "-");
    return std::string(b);
  };
  // The first column as wide as the longest name (a handover receiver's is long), at least 32.
  int w = 32;
  for (const auto& s : report.sequences) w = std::max(w, int(s.sequence.size()));
  std::printf("%-*s %7s %7s %7s %7s %7s %7s %7s %7s %7s %7s %7s\n", w, "sequence", "MPJPE", "rel", "PA", "MPVPE", "rel",
              "pen", "IoU", "obj mm", "obj deg", "jitter", "truth");
  auto row = [&](const SequenceScore& s) {
    const FrameScore& m = s.mean;
    std::printf("%-*s %s %s %s %s %s %s %s %s %s %s %s\n", w, s.sequence.c_str(), cell(m.mpjpe_mm).c_str(),
                cell(m.mpjpe_rel_mm).c_str(), cell(m.pa_mpjpe_mm).c_str(), cell(m.mpvpe_mm).c_str(),
                cell(m.mpvpe_rel_mm).c_str(), cell(m.penetration_mm).c_str(), cell(m.contact_iou).c_str(),
                cell(m.object_t_mm).c_str(), cell(m.object_r_deg).c_str(), cell(s.jitter_fit).c_str(),
                cell(s.jitter_truth).c_str());
  };
  for (const auto& s : report.sequences) row(s);
  row(report.overall);
  std::printf("(mm; IoU of contact vertices; jitter = mean joint acceleration, m/s^2; %d flagged frames)\n",
              report.overall.flagged);
}

// ---- annotate store ----
struct StoreArgs {
  std::string fit, repo, object_id, intent = "hold", subject, frame = "auto", model, pair_with;
};

void annotate_store(const StoreArgs& a) {
  const FitRecord fit = read_fit_json(a.fit + (fs::is_directory(a.fit) ? "/fit.json" : ""));
  repo::Repository r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  const oak::Object object = r.load_object(a.object_id);
  const ink::Intent intent = ink::parse_intent(a.intent);
  // The frame: given, or the converged frame whose hand is nearest the object (most vertices
  // within 5 mm), earliest on ties.
  int pick = -1;
  if (a.frame != "auto") {
    for (std::size_t f = 0; f < fit.frames.size(); ++f)
      if (fit.frames[f].frame == a.frame) pick = int(f);
    if (pick < 0) throw InvalidInputError(a.fit + ": no frame '" + a.frame + "'");
  } else {
    const geom::SignedDistance sd(object.mesh);
    int best = -1;
    for (std::size_t f = 0; f < fit.frames.size(); ++f) {
      const FitFrameRecord& fr = fit.frames[f];
      if (!fr.has_hand || fr.too_few_views || fr.interpolated || !fr.T_world_object) continue;
      const Eigen::Matrix4d T_ow = fr.T_world_object->inverse();
      int near = 0;
      for (int v = 0; v < fr.verts.rows(); v += 3)
        near += sd(Vec3(T_ow.topLeftCorner<3, 3>() * fr.verts.row(v).transpose() + T_ow.topRightCorner<3, 1>())) < 0.005;
      if (near > best) best = near, pick = int(f);
    }
    if (pick < 0) throw InvalidInputError(a.fit + ": no fitted frame with an object pose to store");
  }
  const FitFrameRecord& fr = fit.frames[pick];
  if (!fr.T_world_object) throw InvalidInputError(a.fit + ": frame " + fr.frame + " has no object pose");
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model.empty() ? fit.hand_model : a.model);
  const hand::HandLayer& layer = fit.side == "left" ? *layers.left : *layers.right;
  ink::Interaction x;
  x.object_id = a.object_id;
  x.category = object.category;
  x.intent = intent;
  x.subject_id = a.subject;
  x.hand.side = fit.side == "left" ? hand::Side::Left : hand::Side::Right;
  hand::Pose48 pose_o;
  Vec3 tsl_o;
  hand_to_world(layer, fr.T_world_object->inverse(), fr.pose, fit.shape, fr.tsl, pose_o, tsl_o);
  x.hand.pose = pose_o;
  for (int i = 0; i < std::min<int>(10, int(fit.shape.size())); ++i) x.hand.shape(i) = fit.shape(i);
  x.hand.tsl = tsl_o;
  x.object_pose = *fr.T_world_object;
  x.provenance.kind = ink::ProvenanceKind::Recorded;
  x.provenance.source_sequence = fit.sequence;
  x.provenance.settings = {{"sequence", fit.sequence},
                           {"frame", fr.frame},
                           {"subject", a.subject},
                           {"intent", ink::intent_name(intent)},
                           {"fit", {{"reprojection_px", fr.terms.repj_px},
                                    {"silhouette_px", fr.terms.sh_px},
                                    {"penetration_mm", fr.terms.intp_mm},
                                    {"anatomy_deg", fr.terms.anat_deg},
                                    {"converged", fr.converged}}}};
  x.id = "rec/" + a.object_id + "/" + fit.sequence + "/" + fr.frame;
  if (r.contains_interaction(x.id)) {
    std::printf("%s is already in %s\n", x.id.c_str(), a.repo.c_str());
    return;
  }
  // A handover half is paired with the other hand's interaction (stored before it).
  std::optional<ink::HandoverPair> pair;
  if (!a.pair_with.empty()) {
    const ink::Interaction other = r.load_interaction(a.pair_with);
    const bool giver = intent == ink::Intent::HandOut, receiver = intent == ink::Intent::Receive;
    if (!(giver && other.intent == ink::Intent::Receive) && !(receiver && other.intent == ink::Intent::HandOut))
      throw InvalidInputError("--pair-with pairs a hand-out with a receive: " + a.pair_with + " is " +
                              ink::intent_name(other.intent) + ", this one " + ink::intent_name(intent));
    if (other.object_id != a.object_id)
      throw InvalidInputError("--pair-with: " + a.pair_with + " is on object " + other.object_id + ", not " + a.object_id);
    pair = giver ? ink::HandoverPair{x.id, other.id} : ink::HandoverPair{other.id, x.id};
  }
  repo::Transaction tx(r);
  tx.add_interaction(x);
  if (pair) tx.add_handover_pair(*pair);
  tx.commit();
  std::printf("stored %s (frame %s, reprojection %.2f px)%s\n", x.id.c_str(), fr.frame.c_str(), fr.terms.repj_px,
              pair ? (", paired with " + a.pair_with).c_str() : "");
}

void add_annotate_commands(CLI::App& app) {
  static SimulateArgs sa;
  auto* capture = app.add_subcommand("capture", "Synthetic multi-view captures with ground truth (docs/annotate.md)");
  capture->require_subcommand(1);
  auto* sim = capture->add_subcommand("simulate", "Sequences of a hand approaching, grasping and lifting a repository's "
                                                  "objects, as 4 calibrated views with labels, masks and MoCap");
  sim->add_option("--repo", sa.repo, "Repository whose grasps are animated")->required();
  sim->add_option("--out", sa.out, "Output folder")->required();
  sim->add_option("--sequences", sa.sequences, "Number of sequences (one grasp each)")->capture_default_str();
  sim->add_option("--handovers", sa.handovers,
                  "Number of handover pairs (two hands: a sequence per hand, the other hand in the pictures)")
      ->capture_default_str();
  sim->add_option("--frames", sa.o.frames, "Frames per sequence (30 per second)")->capture_default_str();
  sim->add_option("--noise-px", sa.o.noise_px, "Gaussian noise of the 2D labels (px)")->capture_default_str();
  sim->add_option("--outliers", sa.o.outliers, "Fraction of gross outliers among the labels")->capture_default_str();
  sim->add_option("--missing-view", sa.o.missing_view, "Probability that a view has no label file in a frame")
      ->capture_default_str();
  sim->add_option("--seed", sa.o.seed, "Random seed")->capture_default_str();
  sim->add_flag("--images", sa.o.images, "Colour images too (images/<camera>/<frame>.png)");
  sim->add_option("--model", sa.model, "Hand model (MANO pickle, .oakhand or 'open')")->capture_default_str();
  sim->add_option("--threads", sa.o.threads, "Worker threads (0: all cores)")->capture_default_str();
  sim->add_flag("--no-progress", sa.no_progress, "No progress output");
  sim->callback([] { capture_simulate(sa); });

  auto* annotate = app.add_subcommand("annotate", "Fit MANO hands to multi-view captures and score the fits");
  annotate->require_subcommand(1);
  static FitArgs fa;
  auto* fit = annotate->add_subcommand("fit", "Multi-view MANO fit of a sequence: keypoints (+ masks, object) -> fit.json "
                                              "and the OakInk-Image annotation layout");
  fit->add_option("--capture", fa.capture, "A simulated capture: a sequence folder, or the root with sequences.json "
                                           "(fills the options below)");
  fit->add_option("--cameras", fa.cameras, "intri.yml + extri.yml (EasyMocap), or cameras.json (folder or file)");
  fit->add_option("--keypoints", fa.keypoints, "Folder with one folder per camera, one JSON per frame");
  fit->add_option("--keypoint-format", fa.format, "auto, openpose, coco-wholebody or plain")->capture_default_str();
  fit->add_option("--masks", fa.masks, "Folder with one folder per camera, <frame>.png (hand + object foreground)");
  fit->add_option("--object", fa.object, "Object mesh (mesh frame, metres)");
  fit->add_option("--object-poses", fa.object_poses, "Object pose per frame (JSON, T_world_object)");
  fit->add_option("--markers", fa.markers, "Marker positions on the object (markers.json)");
  fit->add_option("--mocap", fa.mocap, "Marker observations (CSV: frame,marker,x,y,z or Motive's export)");
  fit->add_option("--mocap-to-world", fa.mocap_to_world, "MoCap-to-world transform, or a calibration recording (pairs)");
  fit->add_option("--side", fa.side, "right or left")->capture_default_str();
  fit->add_option("--person", fa.person, "Which person's hand in the keypoint files (0, 1, ...; a handover's giver "
                                         "and receiver are fitted one at a time); default: the first that has it");
  fit->add_option("--model", fa.model, "Hand model (MANO pickle, .oakhand or 'open')")->capture_default_str();
  fit->add_option("--temporal", fa.temporal, "second-difference, rts (Rauch-Tung-Striebel smoother) or none")->capture_default_str();
  fit->add_option("--solver", fa.solver, "lm (Levenberg-Marquardt) or adam (the POEM-style reference, 300 iterations)")
      ->capture_default_str();
  fit->add_flag("--no-silhouette", fa.no_silhouette, "Leave out the silhouette term");
  fit->add_flag("--no-penetration", fa.no_penetration, "Leave out the penetration term");
  fit->add_flag("--no-object-smoothing", fa.no_object_smoothing, "Use the per-frame MoCap object poses as they are "
                                                                 "(default: RTS-smoothed over the sequence)");
  fit->add_flag("--triangulate-only", fa.triangulate_only, "Only triangulate the joints (a baseline)");
  fit->add_flag("--no-layout", fa.no_layout, "Do not write the OakInk-Image annotation layout");
  fit->add_option("--sequence-id", fa.sequence_id, "Sequence id of the layout (default: the capture folder's name)");
  fit->add_option("--timestamp", fa.timestamp, "Timestamp part of the layout's sample ids")->capture_default_str();
  fit->add_option("--sbj-flag", fa.sbj_flag, "sbj_flag of the layout's sample ids (1: a handover's receiver)")
      ->check(CLI::Range(0, 1))
      ->capture_default_str();
  fit->add_option("--fps", fa.fps, "Frame rate")->capture_default_str();
  fit->add_option("--threads", fa.threads, "Worker threads (0: all cores)")->capture_default_str();
  fit->add_option("--out", fa.out, "Output folder")->required();
  fit->add_flag("--no-progress", fa.no_progress, "No progress output");
  fit->callback([] { annotate_fit(fa); });

  static EvalArgs ea;
  auto* ev = annotate->add_subcommand("eval", "Score fits against a simulated capture's ground truth");
  ev->add_option("--truth", ea.truth, "Simulated capture (root or sequence folder)")->required();
  ev->add_option("--fit", ea.fit, "Output folder of annotate fit")->required();
  ev->add_option("--pictures", ea.pictures, "Write one picture per sequence (views with truth, fit and labels)");
  ev->add_flag("--json", ea.json, "Print JSON (per frame and per sequence)");
  ev->callback([] { annotate_eval(ea); });

  static StoreArgs st;
  auto* store = annotate->add_subcommand("store", "Store a fitted frame into a repository as a recorded interaction");
  store->add_option("--fit", st.fit, "fit.json or its folder")->required();
  store->add_option("--repo", st.repo, "Repository")->required();
  store->add_option("--object-id", st.object_id, "The repository object that was captured")->required();
  store->add_option("--intent", st.intent, "use, hold, lift-up, hand-out or receive")->capture_default_str();
  store->add_option("--subject", st.subject, "Subject id");
  store->add_option("--frame", st.frame, "Frame to store, or auto (the one nearest the object)")->capture_default_str();
  store->add_option("--model", st.model, "Hand model (default: the fit's)");
  store->add_option("--pair-with", st.pair_with, "The other hand of a handover (an interaction id): hand-out with receive");
  store->callback([] { annotate_store(st); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(80, add_annotate_commands);

}  // namespace oakink::cli
