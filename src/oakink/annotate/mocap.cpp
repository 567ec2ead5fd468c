// Object poses from MoCap markers: the marker set on the object (markers.json), recordings
// (the long CSV and Motive's wide export, read in metres), the weighted rigid fit with
// outlier rejection, and the MoCap-to-world transform.
#include "oakink/annotate/mocap.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"

namespace oakink::annotate {

using nlohmann::json;
using nlohmann::ordered_json;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Metres per unit of a length-unit name ("m", "mm", "Millimeters", ...); 0 when unknown.
double metres_per(const std::string& unit) {
  const std::string u = lower(trim(unit));
  if (u == "m" || u == "meter" || u == "meters" || u == "metre" || u == "metres") return 1.0;
  if (u == "cm" || u == "centimeter" || u == "centimeters" || u == "centimetre" || u == "centimetres") return 1e-2;
  if (u == "mm" || u == "millimeter" || u == "millimeters" || u == "millimetre" || u == "millimetres") return 1e-3;
  return 0;
}

// A whole cell as a number (std::strtod); false when empty or anything is left over.
bool parse_number(const std::string& cell, double& out) {
  const std::string s = trim(cell);
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

// One CSV line split at commas; double quotes group a cell ("a,b") and "" is a quote.
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        cells.back() += line[++i];
      else if (c == '"')
        quoted = false;
      else
        cells.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  return cells;
}

// The file's lines without \r (and without a UTF-8 byte-order mark).
std::vector<std::string> read_lines(const std::string& path) {
  std::istringstream in(read_file(path));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  if (!lines.empty() && lines[0].rfind("\xEF\xBB\xBF", 0) == 0) lines[0].erase(0, 3);
  return lines;
}

template <class Json = json>
Json parse_json(const std::string& path) {
  const std::string text = read_file(path);
  try {
    return Json::parse(text);
  } catch (const typename Json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw IOError(path + ": not valid JSON (" + e.what() + ").");
  }
}

template <class Json>
std::vector<double> json_numbers(const Json& v, const std::string& what) {
  if (!v.is_array()) throw InvalidInputError(what + " is not a list of numbers.");
  std::vector<double> out;
  auto take = [&](const Json& x) {
    if (!x.is_number())
      throw InvalidInputError(what + " holds a non-number at value " + std::to_string(out.size()) + ".");
    out.push_back(x.template get<double>());
  };
  for (const auto& e : v) {
    if (e.is_array())
      for (const auto& x : e) take(x);
    else
      take(e);
  }
  return out;
}

template <class Json>
Eigen::Vector3d json_point(const Json& v, const std::string& what) {
  const std::vector<double> p = json_numbers(v, what);
  if (p.size() != 3) throw InvalidInputError(what + " has " + std::to_string(p.size()) + " values, expected x, y, z.");
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

// A rigid 4x4 (rotation block orthonormal with det +1, last row 0 0 0 1).
Eigen::Matrix4d rigid_matrix(const json& v, const std::string& what) {
  const std::vector<double> m = json_numbers(v, what);
  if (m.size() != 16) throw InvalidInputError(what + " has " + std::to_string(m.size()) + " values, expected 4x4.");
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = m[std::size_t(i)];
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if (T.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) throw InvalidInputError(what + ": the last row must be 0 0 0 1.");
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-5 || R.determinant() <= 0)
    throw InvalidInputError(what + ": the 3x3 block is not a rotation.");
  return T;
}

ordered_json rows_json(const Eigen::Matrix4d& T) {
  ordered_json rows = ordered_json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return rows;
}

// Metres per unit of the file's optional "unit" (default m).
double file_unit(const json& j, const std::string& path) {
  if (!j.is_object() || !j.contains("unit")) return 1.0;
  const double scale = j.at("unit").is_string() ? metres_per(j.at("unit").get<std::string>()) : 0.0;
  if (scale == 0) throw InvalidInputError(path + ": unit must be \"m\", \"cm\" or \"mm\".");
  return scale;
}

Eigen::Matrix4d transform_from_json(const json& j, const std::string& path) {
  if (j.is_array()) return rigid_matrix(j, path);
  if (j.is_object() && j.contains("T")) {
    Eigen::Matrix4d T = rigid_matrix(j.at("T"), path + ": T");
    T.topRightCorner<3, 1>() *= file_unit(j, path);
    return T;
  }
  if (j.is_object() && j.contains("R") && j.contains("t")) {
    const std::vector<double> R = json_numbers(j.at("R"), path + ": R");
    if (R.size() != 9) throw InvalidInputError(path + ": R has " + std::to_string(R.size()) + " values, expected 3x3.");
    json T = json::array();
    const Eigen::Vector3d t = json_point(j.at("t"), path + ": t") * file_unit(j, path);
    for (int r = 0; r < 3; ++r)
      T.push_back({R[std::size_t(3 * r)], R[std::size_t(3 * r + 1)], R[std::size_t(3 * r + 2)], t[r]});
    T.push_back({0, 0, 0, 1});
    return rigid_matrix(T, path + ": R");
  }
  throw InvalidInputError(path + ": expected {\"T\": 4x4} or {\"R\": 3x3, \"t\": [3]} (metres).");
}

// ---- CSV readers ----

// frame,marker,x,y,z rows; `# unit: mm` (any line starting with '#') sets the unit.
MocapRecording read_long_csv(const std::string& path, const std::vector<std::string>& lines) {
  double scale = 1.0;
  bool header = false;
  MocapRecording rec;
  std::unordered_map<std::string, std::size_t> marker_index;
  std::map<int, std::size_t> frame_row;  // frame -> its row in cells_of, in frame order
  std::vector<std::vector<Eigen::Vector3d>> cells_of;
  std::vector<std::vector<bool>> seen;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string line = trim(lines[i]);
    auto at = [&] { return path + " line " + std::to_string(i + 1); };
    if (line.empty()) continue;
    if (line[0] == '#') {
      const std::string body = lower(trim(line.substr(1)));
      for (const char* key : {"unit:", "units:"})
        if (body.rfind(key, 0) == 0) {
          scale = metres_per(body.substr(std::char_traits<char>::length(key)));
          if (scale == 0)
            throw InvalidInputError(at() + ": unknown unit '" + trim(line.substr(1)) + "' (m, cm or mm).");
        }
      continue;
    }
    std::vector<std::string> cells = split_csv(line);
    for (std::string& c : cells) c = trim(c);
    if (!header) {
      if (cells.size() < 5 || lower(cells[0]) != "frame" || lower(cells[1]) != "marker" || lower(cells[2]) != "x" ||
          lower(cells[3]) != "y" || lower(cells[4]) != "z")
        throw IOError(at() + ": expected the header frame,marker,x,y,z (or a Motive export).");
      header = true;
      continue;
    }
    if (cells.size() < 5)
      throw IOError(at() + ": expected 5 cells frame,marker,x,y,z, got " + std::to_string(cells.size()) + ".");
    double f = 0;
    if (!parse_number(cells[0], f) || f != std::floor(f) || std::abs(f) > 2e9)
      throw IOError(at() + ": frame is not an integer ('" + cells[0] + "').");
    if (cells[1].empty()) throw IOError(at() + ": the marker name is empty.");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      const std::string& c = cells[std::size_t(2 + k)];
      if (c.empty() || lower(c) == "nan") {
        p[k] = kNaN;
      } else if (!parse_number(c, p[k])) {
        throw IOError(at() + ": " + "xyz"[k] + std::string(" is not a number ('") + c + "').");
      } else if (!std::isfinite(p[k])) {
        throw InvalidInputError(at() + ": " + "xyz"[k] + std::string(" is not finite ('") + c + "').");
      }
    }
    const auto [m, new_marker] = marker_index.emplace(cells[1], rec.marker_names.size());
    if (new_marker) rec.marker_names.push_back(cells[1]);
    const auto [r, new_frame] = frame_row.emplace(int(f), cells_of.size());
    if (new_frame) {
      cells_of.emplace_back();
      seen.emplace_back();
    }
    std::vector<Eigen::Vector3d>& row = cells_of[r->second];
    if (row.size() <= m->second) {
      row.resize(m->second + 1, Eigen::Vector3d::Constant(kNaN));
      seen[r->second].resize(m->second + 1, false);
    }
    if (seen[r->second][m->second])
      throw InvalidInputError(at() + ": marker '" + cells[1] + "' appears twice in frame " + cells[0] + ".");
    seen[r->second][m->second] = true;
    row[m->second] = p * scale;
  }
  if (!header) throw IOError(path + ": no frame,marker,x,y,z header.");
  for (const auto& [frame, r] : frame_row) {
    rec.frames.push_back(frame);
    cells_of[r].resize(rec.marker_names.size(), Eigen::Vector3d::Constant(kNaN));
    rec.positions.push_back(std::move(cells_of[r]));
  }
  return rec;
}

// Motive's "Export Tracking Data" CSV: key,value pairs on line 1 (Length Units), then the
// Type / Name / ID / Position rows above "Frame,Time (Seconds),X,Y,Z,...", then one row per
// frame with empty cells where a marker was not seen.
MocapRecording read_motive_csv(const std::string& path, const std::vector<std::string>& lines) {
  const std::vector<std::string> info = split_csv(lines[0]);
  double scale = 1.0;  // Motive's default export unit when the line has no Length Units
  for (std::size_t i = 0; i + 1 < info.size(); ++i)
    if (lower(trim(info[i])) == "length units") {
      scale = metres_per(info[i + 1]);
      if (scale == 0)
        throw InvalidInputError(path + ": Length Units '" + trim(info[i + 1]) +
                                "' is not Meters, Centimeters or Millimeters.");
    }
  auto split = [](const std::string& line) {
    std::vector<std::string> cells = split_csv(line);
    for (std::string& c : cells) c = trim(c);
    return cells;
  };
  std::vector<std::vector<std::string>> rows;  // the lines down to the Frame row, split
  auto first = [&](std::size_t r) { return lower(rows[r][0]); };
  std::size_t header = 0;
  for (; header < lines.size(); ++header) {
    rows.push_back(split(lines[header]));
    if (header > 0 && first(header) == "frame") break;
  }
  if (header == lines.size()) throw IOError(path + ": no header row starting with 'Frame' (Motive export).");
  // A descriptive row: the one whose first cell is `label`, else `above` rows over the header.
  auto blank = [&](std::size_t r) { return rows[r].size() == 1 && rows[r][0].empty(); };
  auto find_row = [&](const char* label, std::size_t above) -> const std::vector<std::string>* {
    for (std::size_t r = 1; r < header; ++r)
      if (first(r) == label) return &rows[r];
    return header > above && !blank(header - above) ? &rows[header - above] : nullptr;
  };
  const std::vector<std::string>* names = find_row("name", 3);
  const std::vector<std::string>* types = find_row("type", 4);
  const std::vector<std::string>* kinds = nullptr;  // Position / Rotation: the row right above, when it is one
  if (header >= 2 && std::any_of(rows[header - 1].begin(), rows[header - 1].end(),
                                 [](const std::string& c) { return lower(c) == "position"; }))
    kinds = &rows[header - 1];
  if (!names) throw IOError(path + ": no Name row above the Frame row (Motive export).");
  auto cell = [](const std::vector<std::string>* row, std::size_t c) {
    return row && c < row->size() ? (*row)[c] : "";
  };
  const std::vector<std::string>& head = rows[header];
  MocapRecording rec;
  std::vector<std::size_t> columns;  // first (X) column of each marker
  for (std::size_t c = 2; c + 2 < head.size();) {
    const bool xyz = lower(head[c]) == "x" && lower(head[c + 1]) == "y" && lower(head[c + 2]) == "z";
    const bool marker = !types || lower(cell(types, c)) == "marker";
    const bool position = !kinds || cell(kinds, c).empty() || lower(cell(kinds, c)) == "position";
    if (!xyz || !marker || !position) {
      ++c;
      continue;
    }
    const std::string name = cell(names, c);
    if (name.empty())
      throw IOError(path + ": marker column " + std::to_string(c + 1) + " has no name in the Name row.");
    if (std::find(rec.marker_names.begin(), rec.marker_names.end(), name) != rec.marker_names.end())
      throw InvalidInputError(path + ": marker '" + name + "' has two column groups.");
    rec.marker_names.push_back(name);
    columns.push_back(c);
    c += 3;
  }
  if (columns.empty())
    throw InvalidInputError(path + ": no marker position columns (Type 'Marker', X, Y, Z) in the Motive export.");
  std::vector<std::pair<int, std::vector<Eigen::Vector3d>>> frames;
  for (std::size_t r = header + 1; r < lines.size(); ++r) {
    const std::vector<std::string> row = split(lines[r]);
    if (row.size() == 1 && row[0].empty()) continue;
    auto at = [&] { return path + " line " + std::to_string(r + 1); };
    double f = 0;
    if (!parse_number(row[0], f) || f != std::floor(f) || std::abs(f) > 2e9)
      throw IOError(at() + ": Frame is not an integer ('" + row[0] + "').");
    std::vector<Eigen::Vector3d> p(columns.size(), Eigen::Vector3d::Constant(kNaN));
    for (std::size_t m = 0; m < columns.size(); ++m) {
      Eigen::Vector3d q;
      int present = 0;
      for (int k = 0; k < 3; ++k) {
        const std::string c = cell(&row, columns[m] + std::size_t(k));
        if (c.empty()) continue;
        if (!parse_number(c, q[k]) || !std::isfinite(q[k]))
          throw IOError(at() + ": " + rec.marker_names[m] + " " + "XYZ"[k] + std::string(" is not a number ('") + c +
                        "').");
        ++present;
      }
      if (present == 3) p[m] = q * scale;
    }
    frames.emplace_back(int(f), std::move(p));
  }
  std::stable_sort(frames.begin(), frames.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i && frames[i].first == frames[i - 1].first)
      throw InvalidInputError(path + ": Frame " + std::to_string(frames[i].first) + " appears twice.");
    rec.frames.push_back(frames[i].first);
    rec.positions.push_back(std::move(frames[i].second));
  }
  return rec;
}

// One least-squares solve (weighted Umeyama without scale) over the active pairs.
struct Solve {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  std::string degenerate;  // why the rotation is not determined, else empty
};

Solve solve_rigid(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& observed,
                  const std::vector<double>& w, const std::vector<bool>& active) {
  double wsum = 0;
  Eigen::Vector3d mc = Eigen::Vector3d::Zero(), oc = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < model.size(); ++i)
    if (active[i]) {
      wsum += w[i];
      mc += w[i] * model[i];
      oc += w[i] * observed[i];
    }
  mc /= wsum;
  oc /= wsum;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  // sum w (m - mc)(o - oc)^T
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();  // spread of the model points
  for (std::size_t i = 0; i < model.size(); ++i)
    if (active[i]) {
      H += w[i] * (model[i] - mc) * (observed[i] - oc).transpose();
      S += w[i] * (model[i] - mc) * (model[i] - mc).transpose();
    }
  Solve s;
  const Eigen::Vector3d spread = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S).eigenvalues();  // increasing
  if (!(spread[2] > 0))
    s.degenerate = "the markers coincide";
  else if (spread[1] <= 1e-10 * spread[2])
    s.degenerate = "the markers are collinear (rotation about their line undetermined)";
  if (!s.degenerate.empty()) return s;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // R = V diag(1, 1, d) U^T with d = sign det(V U^T): the best rotation, never a reflection
  // (mirrored or coplanar points would otherwise give det -1).
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  s.R = svd.matrixV() * D * svd.matrixU().transpose();
  s.t = oc - s.R * mc;
  return s;
}

}  // namespace

// ---- Marker sets ----

MarkerSet read_markers_json(const std::string& path) {
  const ordered_json j = parse_json<ordered_json>(path);  // keeps the file's marker order
  if (!j.is_object() || !j.contains("unit") || !j.at("unit").is_string())
    throw InvalidInputError(path + ": no \"unit\" (\"m\" or \"mm\").");
  const double scale = metres_per(j.at("unit").get<std::string>());
  if (scale == 0)
    throw InvalidInputError(path + ": unit '" + j.at("unit").get<std::string>() + "' is not m, cm or mm.");
  if (!j.contains("markers") || !j.at("markers").is_object() || j.at("markers").empty())
    throw InvalidInputError(path + ": no \"markers\" object {\"<name>\": [x, y, z], ...}.");
  MarkerSet set;
  for (const auto& [name, value] : j.at("markers").items()) {
    set.names.push_back(name);
    set.object_m.push_back(json_point(value, path + ": markers." + name) * scale);
  }
  return set;
}

void write_markers_json(const std::string& path, const MarkerSet& markers) {
  require(markers.names.size() == markers.object_m.size(), path + ": the marker set has " +
                                                               std::to_string(markers.names.size()) + " names and " +
                                                               std::to_string(markers.object_m.size()) + " positions.");
  ordered_json m = ordered_json::object();
  for (std::size_t i = 0; i < markers.names.size(); ++i) {
    const Eigen::Vector3d& p = markers.object_m[i];
    require(p.allFinite(), path + ": marker '" + markers.names[i] + "' has a non-finite position.");
    require(!m.contains(markers.names[i]), path + ": marker '" + markers.names[i] + "' is named twice.");
    m[markers.names[i]] = {p.x(), p.y(), p.z()};
  }
  ordered_json j;
  j["unit"] = "m";
  j["markers"] = m;
  write_file_atomic(path, j.dump(2) + "\n");
}

// ---- Recordings ----

MocapRecording read_mocap_csv(const std::string& path) {
  const std::vector<std::string> lines = read_lines(path);
  std::size_t first = 0;
  while (first < lines.size() && trim(lines[first]).empty()) ++first;
  if (first == lines.size()) throw IOError(path + ": the file is empty.");
  if (lower(trim(lines[first])).rfind("format version", 0) == 0)
    return read_motive_csv(path, std::vector<std::string>(lines.begin() + std::ptrdiff_t(first), lines.end()));
  return read_long_csv(path, lines);
}

void write_mocap_csv(const std::string& path, const MocapRecording& recording) {
  require(recording.positions.size() == recording.frames.size(),
          path + ": the recording has " + std::to_string(recording.frames.size()) + " frames and " +
              std::to_string(recording.positions.size()) + " rows of positions.");
  for (const std::string& name : recording.marker_names)
    require(!name.empty() && name.find_first_of(",\"\r\n") == std::string::npos,
            path + ": marker name '" + name + "' is empty or holds a comma, quote or line break.");
  std::string out = "# unit: m\nframe,marker,x,y,z\n";
  char buf[128];
  for (std::size_t f = 0; f < recording.frames.size(); ++f) {
    if (recording.positions[f].size() != recording.marker_names.size())
      throw InvalidInputError(path + ": frame " + std::to_string(recording.frames[f]) + " has " +
                              std::to_string(recording.positions[f].size()) + " positions for " +
                              std::to_string(recording.marker_names.size()) + " markers.");
    for (std::size_t m = 0; m < recording.marker_names.size(); ++m) {
      const Eigen::Vector3d& p = recording.positions[f][m];
      // Every cell, a missing one with empty x, y, z: frames and markers survive a round trip.
      if (p.allFinite())
        std::snprintf(buf, sizeof buf, ",%.17g,%.17g,%.17g\n", p.x(), p.y(), p.z());
      else
        std::snprintf(buf, sizeof buf, ",,,\n");
      out += std::to_string(recording.frames[f]) + "," + recording.marker_names[m] + buf;
    }
  }
  write_file_atomic(path, out);
}

// ---- Rigid fit ----

RigidFit fit_rigid(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& observed,
                   const std::vector<double>& weights, const RigidFitOptions& options) {
  require(model.size() == observed.size(), "fit_rigid: " + std::to_string(model.size()) + " model points but " +
                                               std::to_string(observed.size()) + " observed ones.");
  require(weights.empty() || weights.size() == model.size(), "fit_rigid: weights must be empty or one per pair.");
  require(options.outlier_m > 0, "fit_rigid: outlier_m must be positive (m; infinity keeps every pair).");
  require(options.min_markers >= 3, "fit_rigid: min_markers must be at least 3.");
  const std::size_t n = model.size();
  std::vector<double> w(n, 1.0);
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!(weights[i] >= 0 && std::isfinite(weights[i])))
      throw InvalidInputError("fit_rigid: weight " + std::to_string(i) + " is negative or not finite.");
    w[i] = weights[i];
  }
  RigidFit fit;
  fit.inlier.assign(n, false);
  for (std::size_t i = 0; i < n; ++i) fit.inlier[i] = model[i].allFinite() && observed[i].allFinite() && w[i] > 0;
  while (true) {
    fit.inliers = int(std::count(fit.inlier.begin(), fit.inlier.end(), true));
    if (fit.inliers < options.min_markers) {
      char within[64];
      std::snprintf(within, sizeof within, "%g mm", options.outlier_m * 1000);
      fit.why = std::to_string(fit.inliers) + " usable marker" + (fit.inliers == 1 ? "" : "s") + ", fewer than " +
                std::to_string(options.min_markers) + " (seen, finite, weight > 0, within " + within + " of the fit)";
      break;
    }
    const Solve s = solve_rigid(model, observed, w, fit.inlier);
    if (!s.degenerate.empty()) {
      fit.why = s.degenerate;
      break;
    }
    double worst = -1, sum2 = 0;
    std::size_t worst_i = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (fit.inlier[i]) {
        const double r = (s.R * model[i] + s.t - observed[i]).norm();
        sum2 += r * r;
        if (r > worst) worst = r, worst_i = i;
      }
    if (worst > options.outlier_m) {
      fit.inlier[worst_i] = false;  // the worst pair only: one outlier drags every residual
      continue;
    }
    fit.T.topLeftCorner<3, 3>() = s.R;
    fit.T.topRightCorner<3, 1>() = s.t;
    fit.rms_m = std::sqrt(sum2 / fit.inliers);
    fit.ok = true;
    break;
  }
  return fit;
}

// ---- Transforms ----

Eigen::Matrix4d read_transform_json(const std::string& path) { return transform_from_json(parse_json(path), path); }

void write_transform_json(const std::string& path, const Eigen::Matrix4d& T, const std::string& comment) {
  require(T.allFinite(), path + ": the transform holds NaN or inf.");
  ordered_json j;
  if (!comment.empty()) j["comment"] = comment;
  j["T"] = rows_json(T);
  write_file_atomic(path, j.dump(2) + "\n");
}

Eigen::Matrix4d read_mocap_to_world(const std::string& path) {
  const json j = parse_json(path);
  if (!j.is_object() || !j.contains("pairs")) return transform_from_json(j, path);
  const json& pairs = j.at("pairs");
  if (!pairs.is_array()) throw InvalidInputError(path + ": pairs is not a list.");
  const double scale = file_unit(j, path);
  std::vector<Eigen::Vector3d> mocap, world;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::string where = path + ": pairs[" + std::to_string(i) + "]";
    if (!pairs[i].is_object() || !pairs[i].contains("mocap") || !pairs[i].contains("world"))
      throw InvalidInputError(where + " must be {\"mocap\": [x, y, z], \"world\": [x, y, z]}.");
    mocap.push_back(json_point(pairs[i].at("mocap"), where + ".mocap") * scale);
    world.push_back(json_point(pairs[i].at("world"), where + ".world") * scale);
  }
  RigidFitOptions options;
  if (j.contains("outlier_m")) {
    if (!j.at("outlier_m").is_number() || !(j.at("outlier_m").get<double>() > 0))
      throw InvalidInputError(path + ": outlier_m must be a positive number (m).");
    options.outlier_m = j.at("outlier_m").get<double>();
  }
  const RigidFit fit = fit_rigid(mocap, world, {}, options);
  if (!fit.ok)
    throw InvalidInputError(path + ": pairs do not determine the MoCap-to-world transform: " + fit.why + ".");
  return fit.T;
}

// ---- Object poses ----

std::vector<ObjectPoseFrame> object_poses_from_mocap(const MarkerSet& markers, const MocapRecording& recording,
                                                     const Eigen::Matrix4d& T_world_mocap,
                                                     const RigidFitOptions& options) {
  require(markers.names.size() == markers.object_m.size(), "marker set: names and positions differ in number.");
  require(recording.positions.size() == recording.frames.size(),
          "MoCap recording: frames and positions differ in number.");
  // The recording column of each set marker: its verbatim name, else the one column whose
  // name after the last ':' is the marker's (Motive writes "<rigid body>:<marker>").
  std::vector<int> column(markers.names.size(), -1);
  for (std::size_t m = 0; m < markers.names.size(); ++m) {
    const std::string& name = markers.names[m];
    for (std::size_t o = 0; o < m; ++o)
      require(markers.names[o] != name, "marker set: marker '" + name + "' is named twice.");
    for (std::size_t c = 0; c < recording.marker_names.size() && column[m] < 0; ++c)
      if (recording.marker_names[c] == name) column[m] = int(c);
    if (column[m] >= 0) continue;
    for (std::size_t c = 0; c < recording.marker_names.size(); ++c) {
      const std::string& rec_name = recording.marker_names[c];
      const std::size_t colon = rec_name.rfind(':');
      if (colon == std::string::npos || rec_name.substr(colon + 1) != name) continue;
      if (column[m] >= 0)
        throw InvalidInputError("MoCap recording: marker '" + name + "' matches both '" +
                                recording.marker_names[std::size_t(column[m])] + "' and '" + rec_name +
                                "'; name the set's markers as the recording does.");
      column[m] = int(c);
    }
  }
  if (std::all_of(column.begin(), column.end(), [](int c) { return c < 0; })) {
    std::string set_names, rec_names;
    for (const auto& s : markers.names) set_names += (set_names.empty() ? "" : ", ") + s;
    for (const auto& s : recording.marker_names) rec_names += (rec_names.empty() ? "" : ", ") + s;
    throw InvalidInputError("MoCap recording: none of the marker set's markers (" + set_names +
                            ") is a column of the recording (" + rec_names + ").");
  }
  std::vector<Eigen::Vector3d> model;
  for (std::size_t m = 0; m < markers.names.size(); ++m)
    if (column[m] >= 0) model.push_back(markers.object_m[m]);
  std::vector<ObjectPoseFrame> poses;
  Eigen::Matrix4d last = Eigen::Matrix4d::Identity();
  for (std::size_t f = 0; f < recording.frames.size(); ++f) {
    if (recording.positions[f].size() != recording.marker_names.size())
      throw InvalidInputError("MoCap recording: frame " + std::to_string(recording.frames[f]) + " has " +
                              std::to_string(recording.positions[f].size()) + " positions for " +
                              std::to_string(recording.marker_names.size()) + " markers.");
    std::vector<Eigen::Vector3d> observed;
    for (std::size_t m = 0; m < markers.names.size(); ++m)
      if (column[m] >= 0) observed.push_back(recording.positions[f][std::size_t(column[m])]);
    const RigidFit fit = fit_rigid(model, observed, {}, options);
    ObjectPoseFrame p;
    p.frame = recording.frames[f];
    p.markers_used = fit.inliers;
    p.ok = fit.ok;
    if (fit.ok) {
      last = T_world_mocap * fit.T;
      p.rms_m = fit.rms_m;
    }
    p.T_world_object = last;
    poses.push_back(p);
  }
  return poses;
}

std::vector<ObjectPoseFrame> read_object_poses_json(const std::string& path) {
  const json j = parse_json(path);
  const bool bare = j.is_array();  // a bare list of 4x4 matrices, frame i = index i
  if (!bare && (!j.is_object() || !j.contains("frames") || !j.at("frames").is_array()))
    throw InvalidInputError(
        path + ": expected {\"frames\": [{\"frame\": n, \"T_world_object\": 4x4}, ...]} or a list of 4x4.");
  const json& frames = bare ? j : j.at("frames");
  std::vector<ObjectPoseFrame> poses;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::string where = path + (bare ? ": [" : ": frames[") + std::to_string(i) + "]";
    ObjectPoseFrame p;
    p.ok = true;
    if (bare) {
      p.frame = int(i);
      p.T_world_object = rigid_matrix(frames[i], where);
      poses.push_back(p);
      continue;
    }
    const json& e = frames[i];
    if (!e.is_object() || !e.contains("frame") || !e.at("frame").is_number_integer() || !e.contains("T_world_object"))
      throw InvalidInputError(where + " must have an integer \"frame\" and \"T_world_object\" (4x4).");
    p.frame = e.at("frame").get<int>();
    if (!poses.empty() && p.frame <= poses.back().frame)
      throw InvalidInputError(where + ".frame " + std::to_string(p.frame) + " does not increase.");
    p.T_world_object = rigid_matrix(e.at("T_world_object"), where + ".T_world_object");
    p.ok = !e.contains("ok") || (e.at("ok").is_boolean() && e.at("ok").get<bool>());
    if (e.contains("rms_m") && e.at("rms_m").is_number()) p.rms_m = e.at("rms_m").get<double>();
    if (e.contains("markers_used") && e.at("markers_used").is_number_integer())
      p.markers_used = e.at("markers_used").get<int>();
    poses.push_back(p);
  }
  return poses;
}

void write_object_poses_json(const std::string& path, const std::vector<ObjectPoseFrame>& poses) {
  ordered_json frames = ordered_json::array();
  for (const ObjectPoseFrame& p : poses) {
    require(p.T_world_object.allFinite(), path + ": frame " + std::to_string(p.frame) + " holds NaN or inf.");
    frames.push_back({{"frame", p.frame},
                      {"T_world_object", rows_json(p.T_world_object)},
                      {"ok", p.ok},
                      {"rms_m", p.rms_m},
                      {"markers_used", p.markers_used}});
  }
  ordered_json j;
  j["frames"] = frames;
  write_file_atomic(path, j.dump(2) + "\n");
}

}  // namespace oakink::annotate
