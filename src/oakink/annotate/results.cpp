// fit.json and the object model of a fit.
#include "oakink/annotate/results.hpp"
#include "oakink/annotate/json_util.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/watertight.hpp"

namespace oakink::annotate {
using nlohmann::json;

namespace {

double round7(double x) { return std::round(x * 1e7) / 1e7; }

template <class M>
json rows_json(const M& m) {
  return json_rows(m, 1e-7);
}

template <class V>
json vec_json(const V& v) {
  json a = json::array();
  for (int i = 0; i < int(v.size()); ++i) a.push_back(round7(v(i)));
  return a;
}

Eigen::MatrixXd read_rows(const json& j, int cols, const std::string& what) { return rows_from_json(j, cols, what); }

json terms_json(const FrameTerms& t) {
  return {{"repj_px", round7(t.repj_px)}, {"sh_px", round7(t.sh_px)},           {"intp_mm", round7(t.intp_mm)},
          {"anat_deg", round7(t.anat_deg)}, {"smooth_mm", round7(t.smooth_mm)}, {"energy", round7(t.energy)}};
}

json header(const FitWriteInfo& info, const std::vector<CaptureCamera>& cameras) {
  json j;
  j["format"] = "oakink-annotate-fit-1";
  j["sequence"] = info.sequence;
  j["hand_model"] = info.hand_model;
  j["solver"] = info.solver;
  j["temporal"] = info.temporal;
  j["fps"] = info.fps;
  j["units"] = "metres, radians (axis-angle, flat hand mean), pixels";
  json names = json::array();
  for (const auto& c : cameras) names.push_back(c.name);
  j["cameras"] = names;
  if (!info.object_path.empty()) j["object"] = {{"mesh", info.object_path}, {"poses_from", info.object_poses_from}};
  return j;
}

}  // namespace

ObjectModel load_object_model(const std::string& path) {
  ObjectModel m;
  m.path = path;
  m.mesh = geom::read_mesh(path);
  require(!m.mesh.empty(), path + ": the object mesh has no faces");
  const geom::TopologyReport topo = geom::check_topology(m.mesh);
  geom::Mesh closed = m.mesh;
  if (!(topo.watertight && topo.oriented)) {
    closed = geom::make_watertight(m.mesh);
    m.made_watertight = true;
  }
  const geom::SignedDistance sd(closed);
  m.sdf = std::make_shared<geom::SdfGrid>(sd, geom::bounding_box(closed), 0.002, 0.015);
  return m;
}

void write_fit_json(const std::string& path, const SequenceFit& fit, const std::vector<CaptureCamera>& cameras,
                    const FitWriteInfo& info) {
  json j = header(info, cameras);
  j["side"] = fit.side;
  j["shape"] = vec_json(fit.shape);
  j["times_s"] = {{"triangulate", fit.times.triangulate_s}, {"shape", fit.times.shape_s}, {"init", fit.times.init_s},
                  {"frames", fit.times.frames_s},           {"temporal", fit.times.temporal_s}, {"total", fit.times.total_s}};
  json frames = json::array();
  for (std::size_t f = 0; f < fit.frames.size(); ++f) {
    const FrameFit& fr = fit.frames[f];
    json jf;
    jf["frame"] = fr.frame;
    jf["pose"] = vec_json(fr.pose);
    jf["shape"] = vec_json(fit.shape);
    jf["tsl"] = vec_json(fr.tsl);
    jf["joints21_world_m"] = rows_json(fr.joints);
    jf["verts_world_m"] = rows_json(fr.verts);
    if (f < info.object_poses.size()) {
      jf["T_world_object"] = rows_json(info.object_poses[f].T_world_object);
      jf["object_pose"] = {{"markers_used", info.object_poses[f].markers_used},
                           {"rms_mm", round7(info.object_poses[f].rms_m * 1000)},
                           {"ok", info.object_poses[f].ok}};
    }
    json cams = json::object();
    for (const CaptureCamera& c : cameras) {
      const hand::Mat21x3 jc = ((fr.joints * c.R.transpose()).rowwise() + c.T.transpose());
      const hand::RowMatXd vc = ((fr.verts * c.R.transpose()).rowwise() + c.T.transpose());
      cams[c.name] = {{"joints21_cam_m", rows_json(jc)}, {"verts_cam_m", rows_json(vc)}};
    }
    jf["in_cameras"] = cams;
    jf["residuals"] = terms_json(fr.terms);
    jf["flags"] = {{"converged", fr.converged}, {"too_few_views", fr.too_few_views}, {"interpolated", fr.interpolated}};
    jf["views"] = fr.views;
    jf["triangulated_joints"] = fr.triangulated;
    jf["dropped_keypoints"] = fr.dropped;
    jf["iterations"] = fr.iterations;
    frames.push_back(std::move(jf));
  }
  j["frames"] = std::move(frames);
  std::ofstream out(path);
  if (!out) throw IOError(path + ": cannot write");
  out << j.dump() << "\n";
  if (!out) throw IOError(path + ": write failed");
}

void write_triangulation_json(const std::string& path, const std::vector<std::string>& frames,
                              const std::vector<TriangulatedHand>& tri, const FitWriteInfo& info) {
  json j = header(info, {});
  j["solver"] = "triangulation";
  json jf = json::array();
  for (std::size_t f = 0; f < frames.size(); ++f) {
    json rows = json::array();
    for (int k = 0; k < 21; ++k) {
      if (tri[f].conf(k) > 0)
        rows.push_back({round7(tri[f].X(k, 0)), round7(tri[f].X(k, 1)), round7(tri[f].X(k, 2))});
      else
        rows.push_back({nullptr, nullptr, nullptr});
    }
    json fr = {{"frame", frames[f]}, {"joints21_world_m", rows}, {"triangulated_joints", tri[f].joints()}};
    if (f < info.object_poses.size()) fr["T_world_object"] = rows_json(info.object_poses[f].T_world_object);
    jf.push_back(fr);
  }
  j["frames"] = jf;
  std::ofstream out(path);
  if (!out) throw IOError(path + ": cannot write");
  out << j.dump() << "\n";
}

FitRecord read_fit_json(const std::string& path) {
  const json j = read_json(path);
  FitRecord r;
  r.sequence = j.value("sequence", "");
  r.side = j.value("side", "right");
  r.hand_model = j.value("hand_model", "open");
  r.solver = j.value("solver", "");
  r.temporal = j.value("temporal", "");
  r.fps = j.value("fps", 30.0);
  if (j.contains("shape")) {
    const auto s = j["shape"].get<std::vector<double>>();
    r.shape = Eigen::Map<const Eigen::VectorXd>(s.data(), Eigen::Index(s.size()));
  }
  if (j.contains("times_s")) r.times.total_s = j["times_s"].value("total", 0.0);
  require(j.contains("frames") && j["frames"].is_array(), path + ": no 'frames' list");
  for (const auto& jf : j["frames"]) {
    FitFrameRecord f;
    f.frame = jf.at("frame").get<std::string>();
    const std::string where = path + ": frame " + f.frame;
    const Eigen::MatrixXd J = read_rows(jf.at("joints21_world_m"), 3, where + ": joints21_world_m");
    require(J.rows() == 21, where + ": joints21_world_m must have 21 rows");
    for (int k = 0; k < 21; ++k) {
      f.joint_valid(k) = J.row(k).allFinite() ? 1 : 0;
      f.joints.row(k) = J.row(k).allFinite() ? Eigen::RowVector3d(J.row(k)) : Eigen::RowVector3d::Zero();
    }
    if (jf.contains("pose")) {
      f.has_hand = true;
      const auto p = jf["pose"].get<std::vector<double>>();
      require(p.size() == 48, where + ": pose must have 48 values");
      f.pose = Eigen::Map<const hand::Pose48>(p.data());
      const auto t = jf.at("tsl").get<std::vector<double>>();
      require(t.size() == 3, where + ": tsl must have 3 values");
      f.tsl = Vec3(t[0], t[1], t[2]);
      f.shape = r.shape;
      f.verts = read_rows(jf.at("verts_world_m"), 3, where + ": verts_world_m");
    }
    if (jf.contains("T_world_object")) f.T_world_object = read_rows(jf["T_world_object"], 4, where + ": T_world_object");
    if (jf.contains("residuals")) {
      const json& t = jf["residuals"];
      f.terms.repj_px = t.value("repj_px", 0.0);
      f.terms.sh_px = t.value("sh_px", 0.0);
      f.terms.intp_mm = t.value("intp_mm", 0.0);
      f.terms.anat_deg = t.value("anat_deg", 0.0);
      f.terms.smooth_mm = t.value("smooth_mm", 0.0);
      f.terms.energy = t.value("energy", 0.0);
    }
    if (jf.contains("flags")) {
      f.converged = jf["flags"].value("converged", false);
      f.too_few_views = jf["flags"].value("too_few_views", false);
      f.interpolated = jf["flags"].value("interpolated", false);
    }
    r.frames.push_back(std::move(f));
  }
  return r;
}

}  // namespace oakink::annotate
