#include "oakink/image/layout.hpp"

#include <cmath>
#include <filesystem>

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

std::vector<std::string> Dataset::protocols() const {
  std::vector<std::string> out;
  for (const char* p : {"SP0", "SP1", "SP2", "SP0-HO"})
    if (fs::is_directory(fs::path(image_) / "anno" / "split" / split_folder(p))) out.push_back(p);
  return out;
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
      throw IOError(src + ": expected a numpy array, found " + doc.root().describe() +
                    " (a torch tensor pickle: convert it with numpy, tensor.numpy())");
    v = doc.root().array.to_double();
  } else if (fs::exists(js)) {
    src = js.string();
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(read_file(src, "annotation"));
    } catch (const nlohmann::json::exception& e) {
      throw IOError(src + ": not valid JSON (" + e.what() + ")");
    }
    if (!j.is_object() || !j.contains(folder)) throw IOError(src + ": the twin has no \"" + folder + "\"");
    // Nested lists of numbers, flattened in order.
    std::vector<const nlohmann::json*> stack{&j[folder]};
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
      if (v.size() > n) break;
    }
  } else {
    throw IOError("sample " + k.stem() + " has no " + folder + " annotation (" + pkl.string() + ", or the twin " +
                  js.string() + ")");
  }
  if (v.size() != n)
    throw IOError(src + ": " + std::to_string(v.size()) + " values where " + folder + " has " + std::to_string(n));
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
  const auto v = read_array("hand_v", k, 778 * 3);
  return Eigen::Map<const Points>(v.data(), 778, 3);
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
