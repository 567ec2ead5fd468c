// Capture files of a lab: EasyMocap's OpenCV YAML cameras and cameras.json, 2D hand
// keypoints (OpenPose, COCO-WholeBody, plain JSON) per camera and frame, and masks. Every
// reader checks what it reads and names the file and the field when something is wrong.
#include "oakink/annotate/io.hpp"
#include "oakink/annotate/json_util.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"

namespace oakink::annotate {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace {

std::string read_bytes(const std::string& path) { return read_file(path); }

std::string file_name(const std::string& path) { return fs::path(path).filename().string(); }

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A whole string as a number: std::strtod (so "1." and "-0." as OpenCV writes them) plus
// YAML's / OpenCV's ".nan", ".inf", "-.inf". False when anything is left over.
bool parse_number(const std::string& s, double& out) {
  const std::string l = lower(s);
  if (l == ".nan") return out = std::nan(""), true;
  if (l == ".inf" || l == "+.inf") return out = HUGE_VAL, true;
  if (l == "-.inf") return out = -HUGE_VAL, true;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size();
}

// ---- OpenCV FileStorage YAML ----

// The file parsed by yaml-cpp. OpenCV's first line `%YAML:1.0` is not a valid YAML
// directive, so it is dropped (with its \r\n) before parsing.
YAML::Node load_opencv_yaml(const std::string& path) {
  std::string text = read_bytes(path);
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
  int skipped_lines = 0;
  if (text.rfind("%YAML", 0) == 0) {
    const std::size_t eol = text.find('\n');
    text.erase(0, eol == std::string::npos ? text.size() : eol + 1);
    skipped_lines = 1;
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const std::string where = e.mark.is_null() ? "" : "line " + std::to_string(e.mark.line + 1 + skipped_lines) + ": ";
    throw IOError(path + ": not valid YAML (" + where + e.msg + ").");
  }
  if (!root.IsMap()) throw IOError(path + ": expected OpenCV FileStorage YAML (a map of named entries).");
  return root;
}

double yaml_number(const YAML::Node& node, const std::string& what, const std::string& path) {
  double v = 0;
  if (!node.IsScalar() || !parse_number(node.Scalar(), v))
    throw IOError(path + ": " + what + " is not a number" + (node.IsScalar() ? " ('" + node.Scalar() + "')" : "") +
                  ".");
  return v;
}

// A positive integer entry (H_<n>, W_<n>, rows, cols).
int yaml_count(const YAML::Node& node, const std::string& what, const std::string& path) {
  const double v = yaml_number(node, what, path);
  if (!(v > 0) || v != std::floor(v) || v > 1e9)
    throw InvalidInputError(path + ": " + what + " must be a positive integer (got " + node.Scalar() + ").");
  return int(v);
}

// An `!!opencv-matrix` entry (rows, cols, data row-major); nullopt when `key` is absent.
std::optional<Eigen::MatrixXd> opencv_matrix(const YAML::Node& root, const std::string& key, const std::string& path) {
  const YAML::Node node = root[key];
  if (!node) return std::nullopt;
  if (!node.IsMap() || !node["rows"] || !node["cols"] || !node["data"] || !node["data"].IsSequence())
    throw IOError(path + ": " + key + " is not an !!opencv-matrix with rows, cols and data.");
  const int rows = yaml_count(node["rows"], key + ".rows", path), cols = yaml_count(node["cols"], key + ".cols", path);
  const YAML::Node data = node["data"];
  if (data.size() != std::size_t(rows) * std::size_t(cols))
    throw IOError(path + ": " + key + " has " + std::to_string(data.size()) + " data values for rows " +
                  std::to_string(rows) + " x cols " + std::to_string(cols) + ".");
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows * cols; ++i) {
    const std::string what = key + ".data[" + std::to_string(i) + "]";
    const double v = yaml_number(data[std::size_t(i)], what, path);
    if (!std::isfinite(v))
      throw InvalidInputError(path + ": " + what + " is not finite (" + data[std::size_t(i)].Scalar() + ").");
    m(i / cols, i % cols) = v;
  }
  return m;
}

std::string shape(const Eigen::MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

// A 3-vector stored as 3x1 or 1x3.
Vec3 vector3(const Eigen::MatrixXd& m, const std::string& key, const std::string& path, const char* meaning) {
  if (m.size() != 3 || (m.rows() != 1 && m.cols() != 1))
    throw InvalidInputError(path + ": " + key + " is " + shape(m) + ", expected 3x1 (" + meaning + ").");
  return Vec3(m.data()[0], m.data()[1], m.data()[2]);
}

std::vector<std::string> yaml_names(const YAML::Node& root, const std::string& path) {
  const YAML::Node names = root["names"];
  if (!names || !names.IsSequence()) throw InvalidInputError(path + ": no 'names' list of camera names.");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!names[i].IsScalar() || names[i].Scalar().empty())
      throw InvalidInputError(path + ": names[" + std::to_string(i) + "] is not a camera name.");
    if (names[i].Scalar() == "none") continue;  // EasyMocap's reader skips it too
    if (std::find(out.begin(), out.end(), names[i].Scalar()) != out.end())
      throw InvalidInputError(path + ": names lists camera '" + names[i].Scalar() + "' twice.");
    out.push_back(names[i].Scalar());
  }
  if (out.empty()) throw InvalidInputError(path + ": the 'names' list is empty.");
  return out;
}

// Distortion k1 k2 p1 p2 [k3 [k4 k5 k6 ...]] as 1xN or Nx1; terms beyond k3 must be zero.
std::array<double, 5> distortion(const Eigen::MatrixXd& m, const std::string& key, const std::string& path) {
  if ((m.rows() != 1 && m.cols() != 1) || m.size() < 4)
    throw InvalidInputError(path + ": " + key + " is " + shape(m) + ", expected 1x5 (k1 k2 p1 p2 k3).");
  std::array<double, 5> d{};
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    if (i < 5)
      d[std::size_t(i)] = m.data()[i];
    else if (m.data()[i] != 0)
      throw InvalidInputError(
          path + ": " + key + " has " + std::to_string(m.size()) +
          " coefficients with non-zero terms beyond k3, which oakink's model (k1 k2 p1 p2 k3) lacks.");
  }
  return d;
}

void append_matrix(std::string& out, const std::string& key, const double* row_major, int rows, int cols) {
  out += key + ": !!opencv-matrix\r\n  rows: " + std::to_string(rows) + "\r\n  cols: " + std::to_string(cols) +
         "\r\n  dt: d\r\n  data: [";
  char buf[64];
  for (int i = 0; i < rows * cols; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.6f", i ? ", " : "", row_major[i]);
    out += buf;
  }
  out += "]\r\n";
}

// Camera names become YAML keys (K_<name>) and folder names: letters, digits, '_' and '-'.
void check_name(const std::string& name, const std::string& what) {
  const bool ok = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  if (!ok) throw InvalidInputError(what + ": camera name '" + name + "' must be letters, digits, '_' or '-'.");
}

// ---- JSON ----

// A JSON file parsed; the bare NaN / Infinity tokens Python's json module writes become
// null first, so that the field holding them is named instead of a parse position.
json parse_json(const std::string& path) {
  std::string text = read_bytes(path);
  std::string clean;
  clean.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      clean += c;
      if (c == '\\' && i + 1 < text.size())
        clean += text[++i];
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    bool replaced = false;
    for (const char* token : {"-Infinity", "Infinity", "-NaN", "NaN"}) {
      const std::size_t n = std::char_traits<char>::length(token);
      if (text.compare(i, n, token) == 0) {
        clean += "null";
        i += n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) clean += c;
  }
  try {
    return json::parse(clean);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw IOError(path + ": not valid JSON (" + e.what() + ").");
  }
}

// The numbers of `v`, flat or as rows; null (NaN in the file) and non-numbers are errors.
std::vector<double> json_numbers(const json& v, const std::string& what) {
  if (!v.is_array()) throw InvalidInputError(what + " is not a list of numbers.");
  std::vector<double> out;
  auto take = [&](const json& x) {
    if (x.is_null()) throw InvalidInputError(what + " holds NaN or null at value " + std::to_string(out.size()) + ".");
    if (!x.is_number())
      throw InvalidInputError(what + " holds a non-number at value " + std::to_string(out.size()) + ".");
    out.push_back(x.get<double>());
  };
  for (const json& e : v) {
    if (e.is_array())
      for (const json& x : e) take(x);
    else
      take(e);
  }
  return out;
}

template <int R, int C>
Eigen::Matrix<double, R, C> json_matrix(const json& obj, const char* key, const std::string& where) {
  if (!obj.contains(key)) throw InvalidInputError(where + " has no \"" + key + "\".");
  const std::string what = where + "." + key;
  const std::vector<double> v = json_numbers(obj.at(key), what);
  if (v.size() != std::size_t(R * C))
    throw InvalidInputError(what + " has " + std::to_string(v.size()) + " values, expected " + std::to_string(R) + "x" +
                            std::to_string(C) + ".");
  Eigen::Matrix<double, R, C> m;
  for (int i = 0; i < R * C; ++i) m(i / C, i % C) = v[std::size_t(i)];
  return m;
}

int json_size(const json& obj, const char* key, const std::string& where) {
  const auto it = obj.find(key);
  // Bounded before the conversion: a whole float beyond int's range (1e30) converted to int is
  // undefined behaviour.
  if (it == obj.end() || !it->is_number() || it->get<double>() <= 0 ||
      it->get<double>() != std::floor(it->get<double>()) || it->get<double>() > 1e6)
    throw InvalidInputError(where + "." + key + " must be a positive integer (px), at most 1000000.");
  return int(it->get<double>());
}

template <typename M>
ordered_json rows_json(const M& m) {
  ordered_json rows = ordered_json::array();
  for (int r = 0; r < m.rows(); ++r) {
    ordered_json row = ordered_json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

// ---- Keypoints ----

// 21 joints (x, y, c) from values[3 * first, 3 * (first + 21)); a negative confidence is an
// error, one above 1 (COCO's visibility flag 2, some detectors' scores) is read as 1.
HandKeypoints hand_from_values(const std::vector<double>& values, std::size_t first, const std::string& what) {
  HandKeypoints h;
  for (int j = 0; j < 21; ++j)
    for (int k = 0; k < 3; ++k) h.uvc(j, k) = values[3 * (first + std::size_t(j)) + std::size_t(k)];
  for (int j = 0; j < 21; ++j) {
    if (h.uvc(j, 2) < 0)
      throw InvalidInputError(what + ": joint " + std::to_string(j) + " has a negative confidence (" +
                              std::to_string(h.uvc(j, 2)) + ").");
    h.uvc(j, 2) = std::min(h.uvc(j, 2), 1.0);
  }
  return h;
}

// One hand field: 63 numbers or 21 rows of (x, y, c); null or [] = the hand is absent.
HandKeypoints hand_field(const json& v, const std::string& what) {
  if (v.is_null() || (v.is_array() && v.empty())) return {};
  const std::vector<double> values = json_numbers(v, what);
  if (values.size() != 63)
    throw InvalidInputError(what + " has " + std::to_string(values.size()) +
                            " values, expected 63 (21 joints x, y, confidence).");
  return hand_from_values(values, 0, what);
}

const char* side_name(hand::Side side) { return side == hand::Side::Right ? "right" : "left"; }

// The first candidate that has the hand (some confidence > 0), or candidate `person` when
// it is >= 0 (a handover: two people in the file); every one is checked.
struct FirstHand {
  int person = -1;
  HandKeypoints found;
  void offer(std::size_t i, const HandKeypoints& h) {
    if (person >= 0) {
      if (int(i) == person) found = h;
    } else if (!found.any() && h.any()) {
      found = h;
    }
  }
};

const json& list_field(const json& j, const char* key, const std::string& path) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_array())
    throw InvalidInputError(path + ": no \"" + key + "\" list.");
  return j.at(key);
}

HandKeypoints read_openpose(const json& j, const std::string& path, hand::Side side, int person) {
  const json& people = list_field(j, "people", path);
  const std::string key = std::string("hand_") + side_name(side) + "_keypoints_2d";
  FirstHand first{person, {}};
  for (std::size_t i = 0; i < people.size(); ++i)
    if (people[i].is_object() && people[i].contains(key))
      first.offer(i, hand_field(people[i].at(key), path + ": people[" + std::to_string(i) + "]." + key));
  return first.found;
}

// One COCO-WholeBody instance: "lefthand_kpts" / "righthand_kpts" (the data set's own
// files), or "keypoints" 133 x (x, y, c), or 133 x (x, y) beside "keypoint_scores" (mmpose).
HandKeypoints coco_instance(const json& a, const std::string& where, hand::Side side) {
  const char* own = side == hand::Side::Right ? "righthand_kpts" : "lefthand_kpts";
  if (a.contains(own)) return hand_field(a.at(own), where + "." + own);
  if (!a.contains("keypoints")) throw InvalidInputError(where + " has no \"keypoints\".");
  std::vector<double> values = json_numbers(a.at("keypoints"), where + ".keypoints");
  if (a.contains("keypoint_scores")) {
    const std::vector<double> scores = json_numbers(a.at("keypoint_scores"), where + ".keypoint_scores");
    if (values.size() != 266 || scores.size() != 133)
      throw InvalidInputError(where + ".keypoints has " + std::to_string(values.size()) +
                              " values and keypoint_scores " + std::to_string(scores.size()) +
                              ", expected 133 x (x, y) and 133.");
    std::vector<double> merged;
    for (std::size_t k = 0; k < 133; ++k) merged.insert(merged.end(), {values[2 * k], values[2 * k + 1], scores[k]});
    values = merged;
  }
  if (values.size() != 399)
    throw InvalidInputError(where + ".keypoints has " + std::to_string(values.size()) +
                            " values, expected 399 (133 COCO-WholeBody points x, y, confidence).");
  return hand_from_values(values, side == hand::Side::Right ? 112 : 91, where + ".keypoints");
}

HandKeypoints read_coco(const json& j, const std::string& path, hand::Side side, int person) {
  for (const char* key : {"annotations", "instance_info"}) {
    if (!j.contains(key)) continue;
    const json& list = list_field(j, key, path);
    FirstHand first{person, {}};
    for (std::size_t i = 0; i < list.size(); ++i)
      first.offer(i, coco_instance(list[i], path + ": " + key + "[" + std::to_string(i) + "]", side));
    return first.found;
  }
  if (!j.is_object()) throw InvalidInputError(path + ": expected a JSON object (COCO-WholeBody).");
  return coco_instance(j, path + ":", side);
}

HandKeypoints read_plain(const json& j, const std::string& path, hand::Side side, int person) {
  if (!j.is_object()) throw InvalidInputError(path + ": expected a JSON object.");
  const std::string name = side_name(side);
  if (j.contains("annots")) {  // EasyMocap's annots/<cam>/<frame>.json
    const json& annots = list_field(j, "annots", path);
    const std::string key = side == hand::Side::Right ? "handr2d" : "handl2d";
    FirstHand first{person, {}};
    for (std::size_t i = 0; i < annots.size(); ++i)
      if (annots[i].is_object() && annots[i].contains(key))
        first.offer(i, hand_field(annots[i].at(key), path + ": annots[" + std::to_string(i) + "]." + key));
    return first.found;
  }
  if (j.contains("side")) {
    if (!j.at("side").is_string() ||
        (lower(j.at("side").get<std::string>()) != "right" && lower(j.at("side").get<std::string>()) != "left"))
      throw InvalidInputError(path + ": side must be \"right\" or \"left\".");
    if (!j.contains("keypoints")) throw InvalidInputError(path + ": has \"side\" but no \"keypoints\".");
    if (lower(j.at("side").get<std::string>()) != name) return {};
    return hand_field(j.at("keypoints"), path + ": keypoints");
  }
  if (!j.contains("right") && !j.contains("left"))
    throw InvalidInputError(path + ": no \"right\" or \"left\" hand (plain keypoint JSON).");
  return j.contains(name) ? hand_field(j.at(name), path + ": " + name) : HandKeypoints{};
}

// File-name order with digit runs compared as numbers ("9" before "10"), ties by the bytes.
bool natural_less(const std::string& a, const std::string& b) {
  auto digit = [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; };
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      std::size_t is = i, js = j;  // without leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if ((i < a.size()) != (j < b.size())) return j < b.size();
  return a < b;
}

}  // namespace

// ---- Cameras ----

std::vector<CaptureCamera> read_easymocap_cameras(const std::string& intri_path, const std::string& extri_path,
                                                  Eigen::Vector2i default_size) {
  const YAML::Node intri = load_opencv_yaml(intri_path), extri = load_opencv_yaml(extri_path);
  const std::string intri_name = file_name(intri_path);
  std::vector<CaptureCamera> cameras;
  for (const std::string& n : yaml_names(intri, intri_path)) {
    CaptureCamera c;
    c.name = n;
    const std::string who = "camera '" + n + "'";
    const auto K = opencv_matrix(intri, "K_" + n, intri_path);
    if (!K) throw InvalidInputError(intri_path + ": " + who + " listed in names has no K_" + n + ".");
    if (K->rows() != 3 || K->cols() != 3)
      throw InvalidInputError(intri_path + ": K_" + n + " is " + shape(*K) + ", expected 3x3.");
    c.K = *K;
    const std::string dist_key = (intri["dist_" + n] ? "dist_" : "D_") + n;
    const auto dist = opencv_matrix(intri, dist_key, intri_path);
    if (!dist)
      throw InvalidInputError(intri_path + ": " + who + " has no dist_" + n + " (or D_" + n +
                              "); an undistorted camera has dist 1x5 zeros.");
    c.dist = distortion(*dist, dist_key, intri_path);
    if (intri["H_" + n] && intri["W_" + n]) {
      c.height = yaml_count(intri["H_" + n], "H_" + n, intri_path);
      c.width = yaml_count(intri["W_" + n], "W_" + n, intri_path);
    } else if (default_size.x() > 0 && default_size.y() > 0) {
      c.width = default_size.x();
      c.height = default_size.y();
    } else {
      throw InvalidInputError(intri_path + ": " + who + " has no H_" + n + " / W_" + n +
                              " (image size) and no default image size was given.");
    }
    const auto R = opencv_matrix(extri, "R_" + n, extri_path);
    if (!R)
      throw InvalidInputError(extri_path + ": " + who + " listed in " + intri_name + " has no R_" + n +
                              " (Rodrigues 3x1; Rot_ is not read).");
    const auto T = opencv_matrix(extri, "T_" + n, extri_path);
    if (!T) throw InvalidInputError(extri_path + ": " + who + " listed in " + intri_name + " has no T_" + n + ".");
    c.R = rodrigues_to_matrix(vector3(*R, "R_" + n, extri_path, "a Rodrigues vector; Rot_ holds the matrix"));
    c.T = vector3(*T, "T_" + n, extri_path, "metres");
    validate(c, intri_path + " / " + extri_path);
    cameras.push_back(c);
  }
  return cameras;
}

void write_easymocap_cameras(const std::string& dir, const std::vector<CaptureCamera>& cameras) {
  std::string intri = "%YAML:1.0\r\n---\r\nnames:\r\n";
  std::set<std::string> seen;
  for (const CaptureCamera& c : cameras) {
    check_name(c.name, dir);
    if (!seen.insert(c.name).second) throw InvalidInputError(dir + ": camera name '" + c.name + "' given twice.");
    validate(c, dir);
    intri += "  - \"" + c.name + "\"\r\n";
  }
  std::string extri = intri;
  for (const CaptureCamera& c : cameras) {
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = c.K, R = c.R;
    append_matrix(intri, "K_" + c.name, K.data(), 3, 3);
    append_matrix(intri, "dist_" + c.name, c.dist.data(), 1, 5);
    intri += "H_" + c.name + ": " + std::to_string(c.height) + "\r\n";
    intri += "W_" + c.name + ": " + std::to_string(c.width) + "\r\n";
    const Vec3 r = matrix_to_rodrigues(c.R);
    append_matrix(extri, "R_" + c.name, r.data(), 3, 1);
    append_matrix(extri, "Rot_" + c.name, R.data(), 3, 3);
    append_matrix(extri, "T_" + c.name, c.T.data(), 3, 1);
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IOError(dir + ": cannot create the folder: " + ec.message() + ".");
  write_file_atomic((fs::path(dir) / "intri.yml").string(), intri);
  write_file_atomic((fs::path(dir) / "extri.yml").string(), extri);
}

std::vector<CaptureCamera> read_cameras_json(const std::string& path) {
  const json j = parse_json(path);
  const json& list = list_field(j, "cameras", path);
  if (list.empty()) throw InvalidInputError(path + ": the \"cameras\" list is empty.");
  std::vector<CaptureCamera> cameras;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = path + ": cameras[" + std::to_string(i) + "]";
    const json& e = list[i];
    if (!e.is_object()) throw InvalidInputError(where + " is not an object.");
    CaptureCamera c;
    if (!e.contains("name") || !e.at("name").is_string() || e.at("name").get<std::string>().empty())
      throw InvalidInputError(where + ".name must be a non-empty string.");
    c.name = e.at("name").get<std::string>();
    for (const CaptureCamera& other : cameras)
      if (other.name == c.name) throw InvalidInputError(where + ".name '" + c.name + "' is given twice.");
    c.K = json_matrix<3, 3>(e, "K", where);
    if (e.contains("dist")) {  // absent = no distortion
      const std::vector<double> d = json_numbers(e.at("dist"), where + ".dist");
      if (d.size() != 4 && d.size() != 5)
        throw InvalidInputError(where + ".dist has " + std::to_string(d.size()) +
                                " values, expected 5 (k1 k2 p1 p2 k3).");
      std::copy(d.begin(), d.end(), c.dist.begin());
    }
    const Eigen::Matrix4d T = json_matrix<4, 4>(e, "T_cam_world", where);
    if (T.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
      throw InvalidInputError(where + ".T_cam_world's last row must be 0 0 0 1.");
    c.R = T.topLeftCorner<3, 3>();
    c.T = T.topRightCorner<3, 1>();
    c.width = json_size(e, "width", where);
    c.height = json_size(e, "height", where);
    validate(c, path);
    cameras.push_back(c);
  }
  return cameras;
}

void write_cameras_json(const std::string& path, const std::vector<CaptureCamera>& cameras) {
  ordered_json list = ordered_json::array();
  std::set<std::string> seen;
  for (const CaptureCamera& c : cameras) {
    if (c.name.empty() || !seen.insert(c.name).second)
      throw InvalidInputError(path + ": camera name '" + c.name + "' is empty or given twice.");
    validate(c, path);
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = c.R;
    T.topRightCorner<3, 1>() = c.T;
    ordered_json e;
    e["name"] = c.name;
    e["K"] = rows_json(c.K);
    e["dist"] = c.dist;
    e["T_cam_world"] = rows_json(T);
    e["width"] = c.width;
    e["height"] = c.height;
    list.push_back(e);
  }
  ordered_json j;
  j["cameras"] = list;
  write_file_atomic(path, j.dump(2) + "\n");
}

std::vector<CaptureCamera> read_cameras(const std::string& path, Eigen::Vector2i default_size) {
  const fs::path p(path);
  if (fs::is_directory(p)) {
    if (fs::exists(p / "intri.yml") && fs::exists(p / "extri.yml"))
      return read_easymocap_cameras((p / "intri.yml").string(), (p / "extri.yml").string(), default_size);
    if (fs::exists(p / "cameras.json")) return read_cameras_json((p / "cameras.json").string());
    throw IOError(path + ": the folder has neither intri.yml + extri.yml nor cameras.json.");
  }
  if (!fs::exists(p)) throw IOError(path + " does not exist.");
  const std::string ext = lower(p.extension().string());
  if (ext == ".json") return read_cameras_json(path);
  if (ext == ".yml" || ext == ".yaml") {
    // The partner file: the same name with intri <-> extri.
    std::string name = p.filename().string();
    const std::size_t at_intri = name.rfind("intri"), at_extri = name.rfind("extri");
    if (at_intri == std::string::npos && at_extri == std::string::npos)
      throw IOError(path +
                    ": cannot tell the intrinsics from the extrinsics file (name them intri.yml and extri.yml).");
    const bool is_intri = at_intri != std::string::npos;
    std::string partner = name;
    partner.replace(is_intri ? at_intri : at_extri, 5, is_intri ? "extri" : "intri");
    const fs::path other = p.parent_path() / partner;
    if (!fs::exists(other)) throw IOError(path + ": its partner file " + other.string() + " does not exist.");
    return is_intri ? read_easymocap_cameras(path, other.string(), default_size)
                    : read_easymocap_cameras(other.string(), path, default_size);
  }
  throw IOError(path + ": not a camera file (intri.yml / extri.yml or cameras.json).");
}

// ---- 2D hand keypoints ----

HandKeypoints read_keypoints_file(const std::string& path, hand::Side side, KeypointFormat format, int person) {
  const json j = parse_json(path);
  if (format == KeypointFormat::Auto) {
    if (!j.is_object())
      throw InvalidInputError(path + ": expected a JSON object of keypoints (OpenPose, COCO-WholeBody or plain).");
    if (j.contains("people"))
      format = KeypointFormat::OpenPose;
    else if (j.contains("annotations") || j.contains("instance_info") ||
             (j.contains("keypoints") && !j.contains("side")))
      format = KeypointFormat::CocoWholeBody;
    else if (j.contains("right") || j.contains("left") || j.contains("side") || j.contains("annots"))
      format = KeypointFormat::Plain;
    else
      throw InvalidInputError(path +
                              ": unknown keypoint layout (expected OpenPose \"people\", COCO-WholeBody "
                              "\"annotations\" / \"keypoints\", or plain \"right\" / \"left\").");
  }
  switch (format) {
    case KeypointFormat::OpenPose:
      return read_openpose(j, path, side, person);
    case KeypointFormat::CocoWholeBody:
      return read_coco(j, path, side, person);
    case KeypointFormat::Plain:
    case KeypointFormat::Auto:
      break;
  }
  return read_plain(j, path, side, person);
}

KeypointFrames read_keypoint_folders(const std::string& dir, const std::vector<std::string>& camera_names,
                                     hand::Side side, KeypointFormat format, int person) {
  if (camera_names.empty()) throw InvalidInputError(dir + ": no cameras given for the keypoint folders.");
  if (!fs::is_directory(dir)) throw IOError(dir + ": the keypoint folder does not exist.");
  KeypointFrames out;
  out.cameras = camera_names;
  std::vector<std::set<std::string>> stems(camera_names.size());
  for (std::size_t c = 0; c < camera_names.size(); ++c) {
    const fs::path cam_dir = fs::path(dir) / camera_names[c];
    if (!fs::is_directory(cam_dir))
      throw IOError(dir + ": no folder for camera '" + camera_names[c] + "' (" + cam_dir.string() + ").");
    for (const auto& entry : fs::directory_iterator(cam_dir))
      if (entry.is_regular_file() && entry.path().extension() == ".json") {
        stems[c].insert(entry.path().stem().string());
        out.frames.push_back(entry.path().stem().string());
      }
  }
  std::sort(out.frames.begin(), out.frames.end(), natural_less);
  out.frames.erase(std::unique(out.frames.begin(), out.frames.end()), out.frames.end());
  if (out.frames.empty()) throw InvalidInputError(dir + ": no <camera>/<frame>.json keypoint files.");
  out.views.assign(out.frames.size(), std::vector<HandKeypoints>(camera_names.size()));
  for (std::size_t f = 0; f < out.frames.size(); ++f)
    for (std::size_t c = 0; c < camera_names.size(); ++c)
      if (stems[c].count(out.frames[f]))
        out.views[f][c] =
            read_keypoints_file((fs::path(dir) / camera_names[c] / (out.frames[f] + ".json")).string(), side, format, person);
  return out;
}

void write_openpose_json(const std::string& path, const HandKeypoints* right, const HandKeypoints* left) {
  auto flat = [&](const HandKeypoints* h, const char* which) {
    std::vector<double> v(63, 0.0);
    if (!h) return v;
    if (!h->uvc.allFinite()) throw InvalidInputError(path + ": the " + std::string(which) + " hand holds NaN or inf.");
    for (int j = 0; j < 21; ++j)
      for (int k = 0; k < 3; ++k) v[std::size_t(3 * j + k)] = h->uvc(j, k);
    return v;
  };
  ordered_json person;
  person["person_id"] = ordered_json::array({-1});
  person["pose_keypoints_2d"] = ordered_json::array();
  person["face_keypoints_2d"] = ordered_json::array();
  person["hand_left_keypoints_2d"] = flat(left, "left");
  person["hand_right_keypoints_2d"] = flat(right, "right");
  ordered_json j;
  j["version"] = 1.3;
  j["people"] = ordered_json::array({person});
  write_file_atomic(path, j.dump() + "\n");
}

// ---- Masks ----

render::Image read_mask(const std::string& dir, const CaptureCamera& camera, const std::string& frame) {
  const std::string path = (fs::path(dir) / camera.name / (frame + ".png")).string();
  if (!fs::exists(path)) return {};
  render::Image mask = render::read_png(path, 1);
  if (mask.width != camera.width || mask.height != camera.height)
    throw InvalidInputError(path + ": the mask is " + std::to_string(mask.width) + "x" + std::to_string(mask.height) +
                            " px but camera '" + camera.name + "' is " + std::to_string(camera.width) + "x" +
                            std::to_string(camera.height) + ".");
  for (std::uint8_t& v : mask.data) v = v ? 255 : 0;
  return mask;
}

json read_json(const std::string& path) { return parse_json(path); }

}  // namespace oakink::annotate
