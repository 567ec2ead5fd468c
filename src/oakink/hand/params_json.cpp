#include "oakink/hand/params_json.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/hand/model_io.hpp"
#include "oakink/hand/open_hand.hpp"

namespace oakink::hand {

namespace {

using nlohmann::json;

// Flattens nested numeric arrays (e.g. 16 x 3 or 16 x 4) into values; throws naming `what`.
// Iterative and at most kMaxDepth levels deep: a file nested 100,000 deep crashed the
// recursive version (issue 17). Values must be finite and within +-limit.
constexpr int kMaxDepth = 4;
std::vector<double> numbers(const json& j, const std::string& what, double limit) {
  std::vector<double> out;
  struct Frame {
    const json* array;
    std::size_t next;
  };
  std::vector<Frame> stack;
  auto visit = [&](const json& x) {
    if (x.is_array()) {
      if (int(stack.size()) >= kMaxDepth)
        throw InvalidInputError(what + " is nested deeper than " + std::to_string(kMaxDepth) +
                                " levels (give a flat list, or e.g. 16 x 3 values).");
      stack.push_back({&x, 0});
    } else if (x.is_number()) {
      const double v = x.get<double>();
      if (!std::isfinite(v) || std::abs(v) > limit)
        throw InvalidInputError(what + "[" + std::to_string(out.size()) + "] is " + x.dump() + ", outside +-" +
                                json(limit).dump() + ".");
      out.push_back(v);
    } else {
      throw InvalidInputError(what + " holds a non-number (" + std::string(x.type_name()) + ").");
    }
  };
  visit(j);
  while (!stack.empty()) {
    Frame& f = stack.back();
    if (f.next == f.array->size()) {
      stack.pop_back();
      continue;
    }
    visit((*f.array)[f.next++]);
  }
  return out;
}

// Bounds of the values (finite, and not absurd: a pose of 1e308 gave NaN vertices reported as
// fine): angles in rad, shape coefficients in standard deviations, translations in m.
double limit_of(const std::string& key) { return key == "shape" ? 1e2 : 1e3; }

std::vector<double> exact(const json& obj, const char* key, std::size_t n, const std::string& where) {
  std::vector<double> v = numbers(obj.at(key), where + key, limit_of(key));
  if (v.size() != n)
    throw InvalidInputError(where + key + " has " + std::to_string(v.size()) + " values, expected " +
                            std::to_string(n) + ".");
  return v;
}

}  // namespace

HandParams parse_hand_params(const HandModel& m, const json& e, std::size_t index) {
  const std::string where = "params[" + std::to_string(index) + "]: ";
  if (!e.is_object()) throw InvalidInputError(where + "expected an object with \"pose\", \"shape\", \"tsl\".");
  HandParams p;
  const auto flat_it = e.find("flat_hand_mean");
  if (flat_it != e.end() && !flat_it->is_boolean())
    throw InvalidInputError(where + "flat_hand_mean must be true or false.");
  const bool flat = flat_it == e.end() || flat_it->get<bool>();
  const int has = int(e.contains("pose")) + int(e.contains("quat")) + int(e.contains("pca"));
  if (has != 1) throw InvalidInputError(where + "give exactly one of \"pose\" (48), \"quat\" (64) or \"pca\" (N).");
  if (e.contains("pose")) {
    const auto v = exact(e, "pose", 48, where);
    p.pose = pose_from_axis_angle(m, v.data(), flat);
  } else if (e.contains("quat")) {
    const auto v = exact(e, "quat", 64, where);
    p.pose = pose_from_quaternions(v.data());
  } else {
    const auto c = numbers(e.at("pca"), where + "pca", limit_of("pca"));
    if (int(c.size()) > m.hands_components.rows())
      throw InvalidInputError(where + "pca has " + std::to_string(c.size()) + " values, expected at most " +
                              std::to_string(m.hands_components.rows()) + " (the model's components).");
    Eigen::Vector3d root = Eigen::Vector3d::Zero();
    if (e.contains("root")) {
      const auto r = exact(e, "root", 3, where);
      root = Eigen::Vector3d(r[0], r[1], r[2]);
    }
    p.pose = pose_from_pca(m, root, Eigen::Map<const Eigen::VectorXd>(c.data(), Eigen::Index(c.size())), flat);
  }
  p.shape = Eigen::VectorXd::Zero(m.num_shape());
  if (e.contains("shape")) {
    const auto s = exact(e, "shape", std::size_t(m.num_shape()), where);
    p.shape = Eigen::Map<const Eigen::VectorXd>(s.data(), m.num_shape());
  }
  if (e.contains("tsl")) {
    const auto t = exact(e, "tsl", 3, where);
    p.tsl = Eigen::Vector3d(t[0], t[1], t[2]);
  }
  return p;
}

std::vector<HandParams> read_hand_params(const HandModel& m, const std::string& path) {
  const std::string text = read_file(path, "parameter file");
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw IOError(path + " is not valid JSON: " + e.what());
  }
  std::vector<HandParams> out;
  if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) out.push_back(parse_hand_params(m, j[i], i));
  } else {
    out.push_back(parse_hand_params(m, j, 0));
  }
  if (out.empty()) throw InvalidInputError(path + " holds no parameter sets.");
  return out;
}

HandModel model_from_spec(const std::string& spec) { return model_from_spec(spec, LoadOptions{}); }

HandModel model_from_spec(const std::string& spec, const LoadOptions& options) {
  if (spec == "open" || spec == "open-right") return open_hand(Side::Right);
  if (spec == "open-left") return open_hand(Side::Left);
  if (!std::filesystem::exists(spec))
    throw IOError("model file " + spec + " does not exist (use a MANO_RIGHT.pkl / MANO_LEFT.pkl, an .oakhand file, "
                  "or 'open' / 'open-left' for the embedded open hand).");
  return load_model(spec, options);
}

void pack_hand_params(const std::vector<HandParams>& sets, std::size_t begin, std::size_t n, int S,
                      std::vector<double>& poses, std::vector<double>& shapes, std::vector<double>& tsls) {
  poses.resize(n * 48), shapes.resize(n * std::size_t(S)), tsls.resize(n * 3);
  for (std::size_t i = 0; i < n; ++i) {
    const HandParams& p = sets[begin + i];
    std::copy(p.pose.data(), p.pose.data() + 48, poses.begin() + std::ptrdiff_t(48 * i));
    std::copy(p.shape.data(), p.shape.data() + S, shapes.begin() + std::ptrdiff_t(std::size_t(S) * i));
    std::copy(p.tsl.data(), p.tsl.data() + 3, tsls.begin() + std::ptrdiff_t(3 * i));
  }
}

}  // namespace oakink::hand
