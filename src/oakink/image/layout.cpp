#include "oakink/image/layout.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>

#include "oakink/annotate/layout.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/hand/pickle.hpp"

namespace fs = std::filesystem;

namespace oakink::image {

std::string SampleKey::stem() const { return annotate::sample_stem({seq_id(), timestamp(), subject_flag, frame, camera}); }

std::string SampleKey::seq_id() const { return seq_ts.substr(0, seq_ts.find('/')); }

std::string SampleKey::timestamp() const {
  const auto slash = seq_ts.find('/');
  return slash == std::string::npos ? std::string() : seq_ts.substr(slash + 1);
}

nlohmann::json SampleKey::to_json() const { return {seq_ts, subject_flag, frame, camera}; }

SampleKey SampleKey::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 4 || !j[0].is_string() || !j[1].is_number_integer() || !j[2].is_number_integer() ||
      !j[3].is_number_integer())
    throw InvalidInputError(where + ": a sample must be [\"<seq_id>/<timestamp>\", subject flag, frame, camera], not " +
                            j.dump().substr(0, 120));
  SampleKey k{j[0].get<std::string>(), j[1].get<int>(), j[2].get<int>(), j[3].get<int>()};
  if (k.camera < 0 || k.camera > 3 || k.subject_flag < 0 || k.subject_flag > 1 || k.frame < 0)
    throw InvalidInputError(where + ": sample " + j.dump() + " has a camera outside 0-3, a subject flag outside 0-1 or "
                            "a negative frame");
  return k;
}

namespace {
const std::array<std::pair<const char*, const char*>, 4> kIntents{
    {{"0001", "use"}, {"0002", "hold"}, {"0003", "liftup"}, {"0004", "handover"}}};
}

std::string SequenceId::intent() const {
  for (const auto& [code, name] : kIntents)
    if (intent_code == code) return name;
  return "";
}

std::string SequenceId::str() const {
  return object + "_" + intent_code + "_" + subject + (receiver.empty() ? "" : "_" + receiver);
}

SequenceId SequenceId::parse(const std::string& s) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == '_') parts.push_back(s.substr(start, i - start)), start = i + 1;
  if (parts.size() < 3 || parts.size() > 4)
    throw InvalidInputError("sequence id '" + s + "' is not <object>_<intent>_<subject>[_<receiver>]");
  SequenceId id{parts[0], parts[1], parts[2], parts.size() == 4 ? parts[3] : ""};
  if (id.intent().empty())
    throw InvalidInputError("sequence id '" + s + "': intent code '" + id.intent_code +
                            "' is not one of 0001 (use), 0002 (hold), 0003 (liftup), 0004 (handover)");
  if ((id.intent_code == "0004") != !id.receiver.empty())
    throw InvalidInputError("sequence id '" + s + "': a receiver is given exactly for handover (0004)");
  return id;
}

std::string intent_code(const std::string& intent) {
  for (const auto& [code, name] : kIntents)
    if (intent == name) return code;
  throw InvalidInputError("intent '" + intent + "' is not one of use, hold, liftup, handover");
}

std::string split_folder(const std::string& p) {
  if (p == "SP0") return "split0";
  if (p == "SP1") return "split1";
  if (p == "SP2") return "split2";
  if (p == "SP0-HO") return "split0_ho";
  throw InvalidInputError("split '" + p + "' is not one of SP0, SP1, SP2, SP0-HO");
}

Dataset::Dataset(const std::string& root) {
  const fs::path r(root);
  if (fs::is_directory(r / "image" / "anno"))
    image_ = (r / "image").string();
  else if (fs::is_directory(r / "anno"))
    image_ = r.string();
  else
    throw IOError("'" + root + "' is not an OakInk-Image dataset: it has neither image/anno/ nor anno/");
  const fs::path meta = fs::path(image_) / "obj" / "meta.json";
  if (fs::exists(meta)) {
    try {
      meta_ = nlohmann::json::parse(read_file(meta.string(), "object metadata"));
    } catch (const nlohmann::json::exception& e) {
      throw IOError(meta.string() + ": not valid JSON (" + e.what() + ")");
    }
  }
}

std::vector<SampleKey> Dataset::split(const std::string& protocol, const std::string& part) const {
  if (part != "train" && part != "test") throw InvalidInputError("split part '" + part + "' is not train or test");
  const fs::path f = fs::path(image_) / "anno" / "split" / split_folder(protocol) / ("seq_" + part + ".json");
  if (!fs::exists(f))
    throw IOError("split " + protocol + " has no " + part + " list: " + f.string() +
                  " is missing (`oakink image split --data DIR --protocol " + protocol + "` writes it)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(f.string(), "split file"));
  } catch (const nlohmann::json::exception& e) {
    throw IOError(f.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_array()) throw IOError(f.string() + ": a split file is a JSON list of samples");
  std::vector<SampleKey> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) out.push_back(SampleKey::from_json(j[i], f.string() + " item " + std::to_string(i)));
  return out;
}

SampleKey SampleKey::from_stem(const std::string& stem) {
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const std::size_t at = stem.find("__", start);
    parts.push_back(stem.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) break;
    start = at + 2;
  }
  const auto integer = [&](const std::string& s) {
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw InvalidInputError("sample stem '" + stem + "' is not <seq_id>__<timestamp>__<flag>__<frame>__<camera>");
    return std::stoi(s);
  };
  if (parts.size() != 5 || parts[0].empty() || parts[1].empty())
    throw InvalidInputError("sample stem '" + stem + "' is not <seq_id>__<timestamp>__<flag>__<frame>__<camera>");
  SampleKey k{parts[0] + "/" + parts[1], integer(parts[2]), integer(parts[3]), integer(parts[4])};
  if (k.camera > 3) throw InvalidInputError("sample stem '" + stem + "': camera " + parts[4] + " is not 0-3");
  return k;
}

std::vector<SampleKey> Dataset::samples() const {
  std::set<std::string> stems;
  for (const auto& [dir, ext] : {std::pair{fs::path(image_) / "anno" / "hand_j", ".pkl"},
                                 std::pair{fs::path(image_) / "anno_json", ".json"}}) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ext) stems.insert(e.path().stem().string());
  }
  std::vector<SampleKey> out;
  for (const auto& s : stems) out.push_back(SampleKey::from_stem(s));
  return out;
}

std::vector<std::string> Dataset::protocols() const {
  std::vector<std::string> out;
  for (const char* p : {"SP0", "SP1", "SP2", "SP0-HO"})
    if (fs::is_directory(fs::path(image_) / "anno" / "split" / split_folder(p))) out.push_back(p);
  return out;
}

namespace {

// Nested lists of numbers, flattened in order (at most `limit` + 1 values; 0: no limit).
void flatten(const nlohmann::json& root, const std::string& src, std::size_t limit, std::vector<double>& v) {
  std::vector<const nlohmann::json*> stack{&root};
  while (!stack.empty()) {
    const nlohmann::json* x = stack.back();
    stack.pop_back();
    if (x->is_number()) {
      v.push_back(x->get<double>());
    } else if (x->is_array()) {
      for (auto it = x->rbegin(); it != x->rend(); ++it) stack.push_back(&*it);
    } else {
      throw IOError(src + ": holds " + std::string(x->type_name()) + ", not nested lists of numbers");
    }
    if (limit > 0 && v.size() > limit) break;
  }
}

nlohmann::json parse_json_file(const std::string& path, const char* what) {
  try {
    return nlohmann::json::parse(read_file(path, what));
  } catch (const nlohmann::json::exception& e) {
    throw IOError(path + ": not valid JSON (" + e.what() + ")");
  }
}

Eigen::Matrix<double, 48, 1> axis_angles(const Eigen::Matrix<double, 16, 4>& q, const Eigen::Matrix3d* R_root) {
  Eigen::Matrix<double, 48, 1> p;
  for (int j = 0; j < 16; ++j) {
    Eigen::Matrix3d R = Eigen::Quaterniond(q(j, 0), q(j, 1), q(j, 2), q(j, 3)).normalized().toRotationMatrix();
    if (j == 0 && R_root) R = *R_root * R;
    const Eigen::AngleAxisd aa(R);
    p.segment<3>(3 * j) = aa.angle() * aa.axis();
  }
  return p;
}

}  // namespace

Eigen::Matrix<double, 48, 1> GeneralInfo::pose_world() const { return axis_angles(hand_pose_quat, nullptr); }
Eigen::Matrix<double, 48, 1> GeneralInfo::pose_camera() const {
  const Eigen::Matrix3d R = T_cam_world.topLeftCorner<3, 3>();
  return axis_angles(hand_pose_quat, &R);
}

GeneralInfo Dataset::general_info(const SampleKey& k) const {
  const fs::path pkl = fs::path(image_) / "anno" / "general_info" / (k.stem() + ".pkl");
  const fs::path js = fs::path(image_) / "anno_json" / (k.stem() + ".json");
  // The numbers of a field, `n` of them.
  std::function<std::vector<double>(const std::string&, std::size_t)> field;
  std::optional<hand::pickle::Document> doc;
  nlohmann::json twin;
  std::string src;
  if (fs::exists(pkl)) {
    src = pkl.string();
    doc.emplace(hand::pickle::parse_file(src));
    field = [&](const std::string& path, std::size_t n) {
      const hand::pickle::Value* v = &doc->root();
      for (std::size_t at = 0; v;) {
        const std::size_t dot = path.find('.', at);
        v = v->get(path.substr(at, dot == std::string::npos ? std::string::npos : dot - at));
        if (dot == std::string::npos) break;
        at = dot + 1;
      }
      if (!v) throw IOError(src + ": general_info has no " + path);
      if (v->kind != hand::pickle::Kind::Array)
        throw IOError(src + ": general_info " + path + " is " + v->describe() + ", not an array");
      std::vector<double> out = v->array.to_double();
      if (out.size() != n) throw IOError(src + ": general_info " + path + " has " + std::to_string(out.size()) + " values, not " + std::to_string(n));
      return out;
    };
  } else if (fs::exists(js)) {
    src = js.string();
    twin = parse_json_file(src, "annotation");
    if (!twin.is_object() || !twin.contains("general_info")) throw IOError(src + ": the twin has no \"general_info\"");
    field = [&](const std::string& path, std::size_t n) {
      const nlohmann::json* x = &twin["general_info"];
      for (std::size_t at = 0;;) {
        const std::size_t dot = path.find('.', at);
        const std::string key = path.substr(at, dot == std::string::npos ? std::string::npos : dot - at);
        if (!x->is_object() || !x->contains(key)) throw IOError(src + ": general_info has no " + path);
        x = &(*x)[key];
        if (dot == std::string::npos) break;
        at = dot + 1;
      }
      std::vector<double> out;
      flatten(*x, src, n, out);
      if (out.size() != n) throw IOError(src + ": general_info " + path + " has " + std::to_string(out.size()) + " values, not " + std::to_string(n));
      return out;
    };
  } else {
    throw IOError("sample " + k.stem() + " has no general_info annotation (" + pkl.string() + ", or the twin " + js.string() + ")");
  }
  GeneralInfo g;
  auto fill = [&](auto& m, const std::string& path) {
    const std::vector<double> v = field(path, std::size_t(m.size()));
    for (double x : v)
      if (!std::isfinite(x)) throw IOError(src + ": general_info " + path + " holds a value that is not finite");
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < m.cols(); ++c) m(r, c) = v[std::size_t(r * m.cols() + c)];
  };
  fill(g.hand_pose_quat, "hand_anno.hand_pose");
  fill(g.hand_shape, "hand_anno.hand_shape");
  fill(g.hand_tsl, "hand_anno.hand_tsl");
  fill(g.T_cam_world, "cam_extr");
  fill(g.K, "cam_intr");
  fill(g.T_world_object, "obj_anno");
  return g;
}

std::vector<double> Dataset::read_array(const std::string& folder, const SampleKey& k, std::size_t n) const {
  const fs::path pkl = fs::path(image_) / "anno" / folder / (k.stem() + ".pkl");
  const fs::path js = fs::path(image_) / "anno_json" / (k.stem() + ".json");
  std::vector<double> v;
  std::string src;
  if (fs::exists(pkl)) {
    src = pkl.string();
    const hand::pickle::Document doc = hand::pickle::parse_file(src);
    if (doc.root().kind != hand::pickle::Kind::Array)
      throw IOError(src + ": expected a numpy array or a torch tensor, found " + doc.root().describe());
    v = doc.root().array.to_double();
  } else if (fs::exists(js)) {
    src = js.string();
    const nlohmann::json j = parse_json_file(src, "annotation");
    if (!j.is_object() || !j.contains(folder)) throw IOError(src + ": the twin has no \"" + folder + "\"");
    flatten(j[folder], src, n, v);
  } else {
    throw IOError("sample " + k.stem() + " has no " + folder + " annotation (" + pkl.string() + ", or the twin " +
                  js.string() + ")");
  }
  if (n > 0 && v.size() != n)
    throw IOError(src + ": " + std::to_string(v.size()) + " values where " + folder + " has " + std::to_string(n));
  if (n == 0 && (v.empty() || v.size() % 3 != 0))
    throw IOError(src + ": " + std::to_string(v.size()) + " values where " + folder + " has rows of 3");
  for (double x : v)
    if (!std::isfinite(x)) throw IOError(src + ": holds a value that is not finite");
  return v;
}

Eigen::Matrix3d Dataset::intrinsics(const SampleKey& k) const {
  const auto v = read_array("cam_intr", k, 9);
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
}

Joints21 Dataset::hand_joints(const SampleKey& k) const {
  const auto v = read_array("hand_j", k, 63);
  return Eigen::Map<const Joints21>(v.data());
}

Points Dataset::hand_verts(const SampleKey& k) const {
  const auto v = read_array("hand_v", k, 0);
  return Eigen::Map<const Points>(v.data(), Eigen::Index(v.size() / 3), 3);
}

Eigen::Matrix4d Dataset::object_transform(const SampleKey& k) const {
  const auto v = read_array("obj_transf", k, 16);
  return Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(v.data());
}

std::string Dataset::image_path(const SampleKey& k) const {
  return (fs::path(image_) / "stream_release_v2" / k.seq_id() / k.timestamp() /
          (std::string(annotate::kOakInkCameras[std::size_t(k.camera)]) + "_" + std::to_string(k.frame) + ".png"))
      .string();
}

const geom::Mesh& Dataset::object_mesh(const std::string& id) const {
  const auto it = meshes_.find(id);
  if (it != meshes_.end()) return it->second;
  for (const char* ext : {".obj", ".ply"}) {
    const fs::path p = fs::path(image_) / "obj" / (id + ext);
    if (fs::exists(p)) return meshes_[id] = geom::read_mesh(p.string());
  }
  throw IOError("object " + id + " has no mesh in " + (fs::path(image_) / "obj").string() + " (.obj or .ply)");
}

std::string Dataset::object_category(const std::string& id) const {
  if (meta_.is_object() && meta_.contains(id) && meta_[id].is_object() && meta_[id].contains("category") &&
      meta_[id]["category"].is_string())
    return meta_[id]["category"].get<std::string>();
  return id;
}

std::array<bool, 21> joints_in_image(const Joints21& X, const Eigen::Matrix3d& K) {
  std::array<bool, 21> in{};
  for (int j = 0; j < 21; ++j) {
    const Eigen::Vector3d p = K * X.row(j).transpose();
    const double z = X(j, 2);
    const double u = p.x() / (p.z() + 1e-6), v = p.y() / (p.z() + 1e-6);
    in[std::size_t(j)] = z > 0 && u >= 0 && u < kImageWidth && v >= 0 && v < kImageHeight;
  }
  return in;
}

}  // namespace oakink::image
