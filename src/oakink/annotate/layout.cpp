// The OakInk-Image annotation layout: numpy pickles written with the project's pickle
// writer, and their JSON twins.
#include "oakink/annotate/layout.hpp"
#include "oakink/annotate/json_util.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/hand/pickle.hpp"

namespace oakink::annotate {
namespace fs = std::filesystem;
using nlohmann::json;

const std::array<const char*, 4> kOakInkCameras = {"north_east_color", "south_east_color", "north_west_color",
                                                   "south_west_color"};

std::string sample_stem(const ImageSampleInfo& i) {
  std::string s = i.seq_id + "/" + i.timestamp + "__" + std::to_string(i.sbj_flag) + "__" + std::to_string(i.frame) +
                  "__" + std::to_string(i.cam_id);
  std::string out;
  for (char c : s) {
    if (c == '/')
      out += "__";
    else
      out += c;
  }
  return out;
}

Eigen::Matrix<double, 16, 4> pose_quaternions(const hand::Pose48& pose) {
  Eigen::Matrix<double, 16, 4> q;
  for (int j = 0; j < 16; ++j) {
    const Eigen::Quaterniond Q(hand::rodrigues(pose.segment<3>(3 * j)));
    q.row(j) << Q.w(), Q.x(), Q.y(), Q.z();
  }
  return q;
}

namespace {

std::string f8_bytes(const double* p, std::size_t n) {
  std::string raw(n * 8, '\0');
  std::memcpy(raw.data(), p, n * 8);  // x86-64 and aarch64 are little-endian, as "<f8" says
  return raw;
}

template <class M>
void put_array(hand::pickle::Writer& w, const M& m) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
  std::vector<int64_t> shape{int64_t(r.rows())};
  if (r.cols() != 1) shape.push_back(int64_t(r.cols()));
  w.ndarray(shape, "<f8", f8_bytes(r.data(), std::size_t(r.size())));
  w.put();
}

template <class M>
void write_array_pickle(const std::string& path, const M& m) {
  hand::pickle::Writer w(3);
  put_array(w, m);
  std::ofstream out(path, std::ios::binary);
  if (!out) throw IOError(path + ": cannot write");
  out << w.finish();
}

Eigen::Matrix4d object_transform(const ImageSampleAnno& s, bool camera) {
  Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
  C.topRightCorner<3, 1>() = s.object_aabb_center;
  const Eigen::Matrix4d T_wo = s.T_world_object.value_or(Eigen::Matrix4d::Identity()) * C;
  return camera ? Eigen::Matrix4d(s.T_cam_world * T_wo) : T_wo;
}

Eigen::MatrixXd array_of(const hand::pickle::Value& v, const std::string& what) {
  if (v.kind != hand::pickle::Kind::Array) throw IOError(what + ": not a numpy array");
  const auto& a = v.array;
  const std::vector<double> d = a.to_double();
  const int r = a.shape.empty() ? 1 : int(a.shape[0]);
  const int c = a.shape.size() > 1 ? int(a.shape[1]) : 1;
  Eigen::MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = d[std::size_t(i) * c + j];
  return M;
}

}  // namespace

void write_image_anno(const std::string& dir, const ImageSampleAnno& s) {
  const std::string stem = sample_stem(s.info);
  for (const char* sub : {"cam_intr", "hand_j", "hand_v", "obj_transf", "general_info"}) fs::create_directories(dir + "/" + sub);
  fs::create_directories(dir + "/../anno_json");
  write_array_pickle(dir + "/cam_intr/" + stem + ".pkl", s.K);
  write_array_pickle(dir + "/hand_j/" + stem + ".pkl", s.joints_cam);
  write_array_pickle(dir + "/hand_v/" + stem + ".pkl", s.verts_cam);
  write_array_pickle(dir + "/obj_transf/" + stem + ".pkl", object_transform(s, true));
  {
    hand::pickle::Writer w(3);
    w.empty_dict();
    w.put();
    w.mark();
    w.unicode("hand_anno");
    w.put();
    w.empty_dict();
    w.put();
    w.mark();
    w.unicode("hand_pose");
    w.put();
    put_array(w, s.hand_pose_quat);
    w.unicode("hand_shape");
    w.put();
    put_array(w, s.hand_shape);
    w.unicode("hand_tsl");
    w.put();
    put_array(w, s.hand_tsl);
    w.setitems();
    w.unicode("cam_extr");
    w.put();
    put_array(w, s.T_cam_world);
    w.unicode("cam_intr");
    w.put();
    put_array(w, s.K);
    w.unicode("obj_anno");
    w.put();
    put_array(w, object_transform(s, false));
    w.setitems();
    const std::string path = dir + "/general_info/" + stem + ".pkl";
    std::ofstream out(path, std::ios::binary);
    if (!out) throw IOError(path + ": cannot write");
    out << w.finish();
  }
  json j;
  j["info"] = {s.info.seq_id + "/" + s.info.timestamp, s.info.sbj_flag, s.info.frame, s.info.cam_id};
  j["cam_intr"] = json_rows(s.K);
  j["hand_j"] = json_rows(s.joints_cam);
  j["hand_v"] = json_rows(s.verts_cam);
  j["obj_transf"] = json_rows(object_transform(s, true));
  j["general_info"] = {{"hand_anno",
                        {{"hand_pose", json_rows(s.hand_pose_quat)},
                         {"hand_shape", std::vector<double>(s.hand_shape.data(), s.hand_shape.data() + 10)},
                         {"hand_tsl", {s.hand_tsl.x(), s.hand_tsl.y(), s.hand_tsl.z()}}}},
                       {"cam_extr", json_rows(s.T_cam_world)},
                       {"cam_intr", json_rows(s.K)},
                       {"obj_anno", json_rows(object_transform(s, false))}};
  j["units"] = "metres; quaternions w, x, y, z";
  // Last and atomic: a whole twin marks a whole sample (image export resumes by it).
  write_file_atomic(dir + "/../anno_json/" + stem + ".json", j.dump() + "\n");
}

ImageSampleAnno read_image_anno(const std::string& dir, const std::string& stem) {
  ImageSampleAnno s;
  auto load = [&](const std::string& sub) { return hand::pickle::parse_file(dir + "/" + sub + "/" + stem + ".pkl"); };
  const auto K = load("cam_intr");
  s.K = array_of(K.root(), stem + " cam_intr");
  const auto J = load("hand_j");
  s.joints_cam = array_of(J.root(), stem + " hand_j");
  const auto V = load("hand_v");
  s.verts_cam = array_of(V.root(), stem + " hand_v");
  const auto G = load("general_info");
  const auto* ha = G.root().get("hand_anno");
  if (!ha) throw IOError(dir + "/general_info/" + stem + ".pkl: no hand_anno");
  s.hand_pose_quat = array_of(*ha->get("hand_pose"), stem + " hand_pose");
  s.hand_shape = array_of(*ha->get("hand_shape"), stem + " hand_shape");
  s.hand_tsl = array_of(*ha->get("hand_tsl"), stem + " hand_tsl");
  s.T_cam_world = array_of(*G.root().get("cam_extr"), stem + " cam_extr");
  s.T_world_object = Eigen::Matrix4d(array_of(*G.root().get("obj_anno"), stem + " obj_anno"));
  return s;
}

}  // namespace oakink::annotate
