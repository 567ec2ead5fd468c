#include "oakink/repo/importers.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/ink/oakink_shape.hpp"
#include "oakink/oak/library.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::repo {

std::string ImportReport::summary() const {
  std::ostringstream s;
  s << "imported " << added << (added == 1 ? " object" : " objects");
  if (!per_category.empty()) {
    s << " (";
    bool first = true;
    for (const auto& [c, n] : per_category) {
      s << (first ? "" : ", ") << c << " " << n;
      first = false;
    }
    s << ")";
  }
  if (already_present) s << "; " << already_present << " already in the repository, kept";
  char buf[64];
  std::snprintf(buf, sizeof buf, " in %.2f s", seconds);
  s << buf;
  if (!warnings.empty()) s << "; " << warnings.size() << (warnings.size() == 1 ? " warning" : " warnings");
  return s.str();
}

namespace {

std::string read_text(const fs::path& p) { return read_file(p.string()); }

json read_json(const fs::path& p) {
  std::string text = read_text(p);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw IOError("'" + p.string() + "' is not valid JSON (" + e.what() + ")");
  }
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

bool is_mesh_file(const fs::path& p) {
  std::string e = lower(p.extension().string());
  return e == ".ply" || e == ".obj";
}

double elapsed(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string id_from_stem(const std::string& stem) {
  std::string s;
  for (unsigned char c : stem) s.push_back(std::isalnum(c) || c == '.' || c == '_' || c == '-' ? char(c) : '_');
  while (!s.empty() && s[0] == '.') s.erase(0, 1);
  return s.empty() ? std::string("object") : s;
}

// ---------------------------------------------------------------- PLY points

// The vertices of a PLY file that may hold no faces (OakBase part files are point clouds,
// which geom::read_ply does not accept). ascii, binary_little_endian, binary_big_endian.
struct PlyPoints {
  geom::MatX3d P;
  long faces = 0;
};

struct PlyProperty {
  std::string name, type, count_type;  // count_type non-empty for lists
};
struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> props;
};

int type_size(const std::string& t, const std::string& where) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  throw IOError(where + ": unknown PLY property type '" + t + "'");
}

double decode(const char* p, const std::string& t, bool swap) {
  char b[8];
  int n = (t == "double" || t == "float64") ? 8 : (t == "float" || t == "float32" || t == "int" || t == "uint" || t == "int32" || t == "uint32") ? 4
          : (t == "short" || t == "ushort" || t == "int16" || t == "uint16")                                                                  ? 2
                                                                                                                                              : 1;
  for (int i = 0; i < n; ++i) b[i] = swap ? p[n - 1 - i] : p[i];
  if (t == "float" || t == "float32") {
    float v;
    std::memcpy(&v, b, 4);
    return v;
  }
  if (t == "double" || t == "float64") {
    double v;
    std::memcpy(&v, b, 8);
    return v;
  }
  if (t == "char" || t == "int8") return double(static_cast<signed char>(b[0]));
  if (t == "uchar" || t == "uint8") return double(static_cast<unsigned char>(b[0]));
  if (t == "short" || t == "int16") {
    std::int16_t v;
    std::memcpy(&v, b, 2);
    return v;
  }
  if (t == "ushort" || t == "uint16") {
    std::uint16_t v;
    std::memcpy(&v, b, 2);
    return v;
  }
  if (t == "int" || t == "int32") {
    std::int32_t v;
    std::memcpy(&v, b, 4);
    return v;
  }
  std::uint32_t v;
  std::memcpy(&v, b, 4);
  return v;
}

PlyPoints read_ply_points(const fs::path& path) {
  const std::string where = "'" + path.string() + "'";
  std::string bytes = read_text(path);
  std::size_t pos = 0;
  auto next_line = [&]() {
    std::size_t e = bytes.find('\n', pos);
    if (e == std::string::npos) throw IOError(where + ": PLY header is not terminated by end_header");
    std::string line = bytes.substr(pos, e - pos);
    pos = e + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  };
  if (next_line() != "ply") throw IOError(where + ": not a PLY file (first line is not 'ply')");
  std::string format;
  std::vector<PlyElement> elements;
  for (;;) {
    std::istringstream ls(next_line());
    std::string kw;
    ls >> kw;
    if (kw == "end_header") break;
    if (kw == "format") {
      ls >> format;
    } else if (kw == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw IOError(where + ": malformed element line in the PLY header");
      elements.push_back(e);
    } else if (kw == "property") {
      if (elements.empty()) throw IOError(where + ": PLY property before any element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list") {
        ls >> p.count_type >> p.type >> p.name;
      } else {
        p.type = t;
        ls >> p.name;
      }
      elements.back().props.push_back(p);
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    throw IOError(where + ": unsupported PLY format '" + format + "'");
  const bool ascii = format == "ascii";
  const bool swap = format == "binary_big_endian";
  PlyPoints out;
  std::istringstream text(ascii ? bytes.substr(pos) : std::string());
  for (const auto& e : elements) {
    if (e.name == "face") out.faces = e.count;
    int ix = -1, iy = -1, iz = -1;
    for (int i = 0; i < int(e.props.size()); ++i) {
      if (e.props[std::size_t(i)].name == "x") ix = i;
      if (e.props[std::size_t(i)].name == "y") iy = i;
      if (e.props[std::size_t(i)].name == "z") iz = i;
    }
    const bool is_vertex = e.name == "vertex";
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0)) throw IOError(where + ": PLY vertices lack x, y or z");
    if (is_vertex) out.P.resize(e.count, 3);
    std::vector<double> row(e.props.size());
    for (long r = 0; r < e.count; ++r) {
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        const auto& p = e.props[k];
        if (ascii) {
          double v;
          if (!p.count_type.empty()) {
            long n;
            text >> n;
            for (long j = 0; j < n; ++j) text >> v;
            v = 0;
          } else {
            text >> v;
          }
          if (!text) throw IOError(where + ": PLY element '" + e.name + "' row " + std::to_string(r) + " is truncated");
          row[k] = v;
        } else {
          auto take = [&](const std::string& t) {
            int n = type_size(t, where);
            if (pos + std::size_t(n) > bytes.size())
              throw IOError(where + ": PLY element '" + e.name + "' row " + std::to_string(r) + " is truncated");
            double v = decode(bytes.data() + pos, t, swap);
            pos += std::size_t(n);
            return v;
          };
          if (!p.count_type.empty()) {
            long n = long(take(p.count_type));
            for (long j = 0; j < n; ++j) take(p.type);
            row[k] = 0;
          } else {
            row[k] = take(p.type);
          }
        }
      }
      if (is_vertex) out.P.row(r) << row[std::size_t(ix)], row[std::size_t(iy)], row[std::size_t(iz)];
    }
  }
  if (out.P.rows() == 0) throw IOError(where + ": the PLY file has no vertices");
  if (!out.P.allFinite()) throw IOError(where + ": a PLY vertex has a non-finite coordinate");
  return out;
}

// ---------------------------------------------------------------- nearest part point

// Uniform grid over labelled points answering "label of the nearest point".
class NearestLabel {
 public:
  NearestLabel(const std::vector<geom::MatX3d>& sets) {
    for (const auto& s : sets)
      for (int i = 0; i < s.rows(); ++i) box_.extend(s.row(i).transpose());
    std::size_t n = 0;
    for (const auto& s : sets) n += std::size_t(s.rows());
    double vol = std::max(box_.extent().prod(), 1e-12);
    cell_ = std::max(std::cbrt(vol / double(std::max<std::size_t>(n, 1)) * 2.0), 1e-5);
    for (int a = 0; a < 3; ++a) dims_[a] = std::max(1, int(std::ceil(box_.extent()[a] / cell_)) + 1);
    cells_.resize(std::size_t(dims_[0]) * dims_[1] * dims_[2]);
    for (std::size_t l = 0; l < sets.size(); ++l)
      for (int i = 0; i < sets[l].rows(); ++i) {
        geom::Vec3 p = sets[l].row(i).transpose();
        cells_[cell_index(p)].push_back({p, int(l)});
      }
  }
  // Label and distance (m) of the nearest point to q.
  std::pair<int, double> query(const geom::Vec3& q) const {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(int((q[a] - box_.min[a]) / cell_), 0, dims_[a] - 1);
    double best = std::numeric_limits<double>::infinity();
    int label = -1;
    for (int ring = 0;; ++ring) {
      for (int i = c[0] - ring; i <= c[0] + ring; ++i)
        for (int j = c[1] - ring; j <= c[1] + ring; ++j)
          for (int k = c[2] - ring; k <= c[2] + ring; ++k) {
            if (std::max({std::abs(i - c[0]), std::abs(j - c[1]), std::abs(k - c[2])}) != ring) continue;
            if (i < 0 || j < 0 || k < 0 || i >= dims_[0] || j >= dims_[1] || k >= dims_[2]) continue;
            for (const auto& e : cells_[std::size_t(i) + std::size_t(dims_[0]) * (std::size_t(j) + std::size_t(dims_[1]) * std::size_t(k))]) {
              double d = (e.p - q).norm();
              if (d < best) best = d, label = e.label;
            }
          }
      // Every point not yet seen is at least ring * cell away from the query.
      if (label >= 0 && best <= ring * cell_) break;
      if (ring > std::max({dims_[0], dims_[1], dims_[2]})) break;
    }
    return {label, best};
  }

 private:
  struct Entry {
    geom::Vec3 p;
    int label;
  };
  std::size_t cell_index(const geom::Vec3& p) const {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(int((p[a] - box_.min[a]) / cell_), 0, dims_[a] - 1);
    return std::size_t(c[0]) + std::size_t(dims_[0]) * (std::size_t(c[1]) + std::size_t(dims_[1]) * std::size_t(c[2]));
  }
  geom::AABB box_;
  double cell_ = 1;
  int dims_[3] = {1, 1, 1};
  std::vector<std::vector<Entry>> cells_;
};

}  // namespace

// ---------------------------------------------------------------- procedural

ImportReport import_procedural(Repository& repo, const ProceduralImport& options) {
  auto t0 = std::chrono::steady_clock::now();
  require(options.per_category >= 0, "--per-category must be >= 0");
  std::vector<std::string> categories;
  if (options.categories.empty()) {
    categories = oak::procedural_categories();
  } else {
    for (const auto& c : options.categories) {
      if (!oak::has_generator(c)) {
        std::string known;
        for (const auto& k : oak::procedural_categories()) known += (known.empty() ? "" : ", ") + k;
        throw InvalidInputError("no procedural generator for category '" + c + "'; generators exist for: " + known);
      }
      categories.push_back(repo.taxonomy().at(c).name);
    }
  }
  ImportReport report;
  Transaction txn(repo, options.user);
  txn.after_mesh_written = options.after_mesh_written;
  Progress progress("oak build", categories.size() * std::size_t(options.per_category), options.progress);
  for (const auto& c : categories) {
    for (int i = 0; i < options.per_category; ++i) {
      char id[160];
      std::snprintf(id, sizeof id, "proc-%s-s%llu-%04d", oak::slug(c).c_str(), static_cast<unsigned long long>(options.seed), i);
      // Extending: instance i of c under this seed is the same object every time, so one the
      // repository holds already is kept, not generated again.
      if (repo.contains(id)) {
        ++report.already_present;
        progress.advance(1, c);
        continue;
      }
      oak::GenerateOptions g;
      g.id = id;
      oak::Object o = oak::generate_object(c, oak::instance_seed(options.seed, c, i), g);
      o.provenance.params["library_seed"] = double(options.seed);
      o.provenance.params["library_index"] = double(i);
      report.ids.push_back(txn.add_object(o));
      report.per_category[c]++;
      progress.advance(1, c);
    }
  }
  txn.commit();
  progress.finish();
  report.added = report.ids.size();
  report.seconds = elapsed(t0);
  return report;
}

// ---------------------------------------------------------------- user meshes

oak::Object read_user_object(const std::string& mesh_path, const std::string& sidecar_path, const oak::Vocabulary& vocabulary) {
  const fs::path mp(mesh_path), sp(sidecar_path);
  if (!fs::exists(mp)) throw IOError("mesh file '" + mesh_path + "' does not exist");
  if (!fs::exists(sp))
    throw IOError("mesh '" + mesh_path + "' has no sidecar '" + sidecar_path +
                  "' (JSON with category and parts; see docs/oak.md)");
  const json j = read_json(sp);
  oak::Object o = make_user_object(geom::read_mesh(mesh_path), j, "sidecar '" + sidecar_path + "'", "'" + mesh_path + "'",
                                   mp.stem().string(), vocabulary);
  o.provenance.imported_from = fs::absolute(mp).lexically_normal().string();
  return o;
}

oak::Object make_user_object(geom::Mesh mesh, const json& j, const std::string& where, const std::string& mesh_name,
                             const std::string& stem, const oak::Vocabulary& vocabulary) {
  if (!j.is_object()) throw InvalidInputError(where + " is not a JSON object");
  auto str = [&](const char* key, const std::string& fallback) {
    if (!j.contains(key)) return fallback;
    if (!j[key].is_string()) throw InvalidInputError(where + ": \"" + key + "\" must be a string");
    return j[key].get<std::string>();
  };
  oak::Object o;
  o.category = str("category", "");
  if (o.category.empty()) throw ConsistencyError(where + " names no \"category\"");
  o.id = str("id", "user-" + id_from_stem(stem));
  o.name = str("name", stem);
  o.source = oak::parse_source(str("source", "user"));
  if (j.contains("scale")) {
    if (!j["scale"].is_number() || !(j["scale"].get<double>() > 0))
      throw InvalidInputError(where + ": \"scale\" must be a positive number");
    o.scale = j["scale"].get<double>();
  }
  bool recenter = true;
  if (j.contains("recenter")) {
    if (!j["recenter"].is_boolean()) throw InvalidInputError(where + ": \"recenter\" must be true or false");
    recenter = j["recenter"].get<bool>();
  }
  if (!j.contains("parts") || !j["parts"].is_array() || j["parts"].empty())
    throw ConsistencyError(where + " has no \"parts\": give each part a name and phrases");
  o.mesh = std::move(mesh);
  o.mesh.N.resize(0, 3);
  const bool has_labels = !o.mesh.labels.empty();
  std::vector<int> file_labels = o.mesh.labels;
  o.mesh.labels.clear();
  const auto& parts = j["parts"];
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto& pj = parts[i];
    const std::string pw = where + ", part " + std::to_string(i);
    if (!pj.is_object() || !pj.contains("name") || !pj["name"].is_string())
      throw InvalidInputError(pw + " needs a \"name\" string");
    oak::Part p;
    p.name = pj["name"].get<std::string>();
    if (!pj.contains("phrases") || !pj["phrases"].is_array())
      throw ConsistencyError(pw + " ('" + p.name + "') needs a \"phrases\" list (use [\"no function\"] for none)");
    for (const auto& ph : pj["phrases"]) {
      if (!ph.is_string()) throw InvalidInputError(pw + ": phrases must be strings");
      p.phrases.push_back(ph.get<std::string>());
    }
    if (pj.contains("vertices")) {
      if (!pj["vertices"].is_array()) throw InvalidInputError(pw + ": \"vertices\" must be a list of integers");
      for (const auto& v : pj["vertices"]) {
        if (!v.is_number_integer()) throw InvalidInputError(pw + ": \"vertices\" must be a list of integers");
        p.vertices.push_back(v.get<int>());
      }
      if (p.vertices.empty()) throw ConsistencyError(pw + " ('" + p.name + "') lists no vertices");
    } else if (has_labels) {
      int label = int(i);
      if (pj.contains("label")) {
        if (!pj["label"].is_number_integer()) throw InvalidInputError(pw + ": \"label\" must be an integer");
        label = pj["label"].get<int>();
      }
      for (std::size_t v = 0; v < file_labels.size(); ++v)
        if (file_labels[v] == label) p.vertices.push_back(int(v));
      if (p.vertices.empty())
        throw ConsistencyError(pw + " ('" + p.name + "'): no vertex of " + mesh_name + " has label " + std::to_string(label));
    } else if (parts.size() > 1 || pj.contains("label")) {
      throw ConsistencyError(pw + " ('" + p.name + "') gives no \"vertices\" and " + mesh_name +
                             " has no per-vertex label property to take them from");
    }
    o.parts.push_back(std::move(p));
  }
  // Phrases are checked here too so the message names the sidecar.
  for (auto& p : o.parts) {
    try {
      p.phrases = vocabulary.canonicalize(p.phrases);
    } catch (const ConsistencyError& e) {
      throw ConsistencyError(where + ", part '" + p.name + "': " + e.what());
    }
  }
  if (o.scale != 1.0) o.mesh.V *= o.scale;
  if (recenter) {
    geom::Vec3 t = oak::center_on_bounding_box(o.mesh);
    o.provenance.params["offset_x_m"] = t.x();
    o.provenance.params["offset_y_m"] = t.y();
    o.provenance.params["offset_z_m"] = t.z();
  }
  o.provenance.params["scale"] = o.scale;
  return o;
}

ImportReport import_meshes(Repository& repo, const std::string& path, const MeshImport& options) {
  auto t0 = std::chrono::steady_clock::now();
  fs::path p(path);
  if (!fs::exists(p)) throw IOError("'" + path + "' does not exist");
  std::vector<std::pair<fs::path, fs::path>> files;  // mesh, sidecar
  if (fs::is_directory(p)) {
    require(options.sidecar.empty(), "--sidecar names one sidecar; a folder import takes <stem>.json next to each mesh");
    for (const auto& e : fs::directory_iterator(p))
      if (e.is_regular_file() && is_mesh_file(e.path())) files.push_back({e.path(), fs::path(e.path()).replace_extension(".json")});
    std::sort(files.begin(), files.end());
    if (files.empty()) throw InvalidInputError("folder '" + path + "' holds no .ply or .obj file");
  } else {
    if (!is_mesh_file(p)) throw InvalidInputError("'" + path + "' is not a .ply or .obj mesh");
    files.push_back({p, options.sidecar.empty() ? fs::path(p).replace_extension(".json") : fs::path(options.sidecar)});
  }
  ImportReport report;
  Transaction txn(repo, options.user);
  txn.after_mesh_written = options.after_mesh_written;
  Progress progress("oak add", files.size(), options.progress);
  for (std::size_t k = 0; k < files.size(); ++k) {
    const auto& [mesh, sidecar] = files[k];
    try {
      oak::Object o = read_user_object(mesh.string(), sidecar.string(), repo.vocabulary());
      std::string cat = o.category;
      report.ids.push_back(txn.add_object(o));
      report.per_category[repo.taxonomy().find(cat) ? repo.taxonomy().find(cat)->name : cat]++;
    } catch (const Error&) {
      rethrow_in("file " + std::to_string(k + 1) + " of " + std::to_string(files.size()) + " ('" + mesh.string() +
                 "'); nothing was imported");
    }
    progress.advance(1);
  }
  txn.commit();
  progress.finish();
  report.added = report.ids.size();
  report.seconds = elapsed(t0);
  return report;
}

// ---------------------------------------------------------------- OakBase

namespace {

struct Metadata {
  std::map<std::string, json> real, virt;
};

Metadata read_metadata(const std::string& dir) {
  Metadata m;
  if (dir.empty()) return m;
  bool any = false;
  for (auto [file, target] : {std::pair<const char*, std::map<std::string, json>*>{"object_id.json", &m.real},
                              {"virtual_object_id.json", &m.virt}}) {
    fs::path p = fs::path(dir) / file;
    if (!fs::exists(p)) continue;
    any = true;
    json j = read_json(p);
    if (!j.is_object()) throw InvalidInputError("'" + p.string() + "' must map object ids to {\"name\": ...}");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!it->is_object() || !it->contains("name") || !(*it)["name"].is_string())
        throw InvalidInputError("'" + p.string() + "': entry '" + it.key() + "' needs a \"name\" string");
      (*target)[it.key()] = *it;
    }
  }
  if (!any) throw IOError("metadata folder '" + dir + "' holds neither object_id.json nor virtual_object_id.json");
  return m;
}

std::optional<fs::path> find_align_mesh(const std::vector<std::string>& roots, const std::vector<std::string>& folders) {
  for (const auto& r : roots)
    for (const auto& f : folders) {
      fs::path dir = fs::path(r) / f / "align";
      if (!fs::is_directory(dir)) continue;
      std::vector<fs::path> meshes;
      for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file() && is_mesh_file(e.path())) meshes.push_back(e.path());
      std::sort(meshes.begin(), meshes.end());
      if (meshes.size() > 1) {
        std::vector<fs::path> keyed;
        for (const auto& m : meshes)
          if (m.filename().string().find("align") != std::string::npos) keyed.push_back(m);
        if (!keyed.empty()) meshes = keyed;
      }
      if (!meshes.empty()) return meshes.front();
    }
  return std::nullopt;
}

}  // namespace

geom::Mesh read_released_object_mesh(const std::string& object_id, const std::vector<std::string>& mesh_roots,
                                     const std::string& metadata_dir) {
  const Metadata meta = read_metadata(metadata_dir);
  std::vector<std::string> folders;
  for (const auto* table : {&meta.real, &meta.virt})
    if (auto it = table->find(object_id); it != table->end()) folders.push_back(it->second["name"].get<std::string>());
  folders.push_back(object_id);
  const auto file = find_align_mesh(mesh_roots, folders);
  if (!file) {
    std::string roots;
    for (const auto& r : mesh_roots) roots += (roots.empty() ? "'" : ", '") + r + "'";
    throw IOError("no mesh of object '" + object_id + "': none of the mesh roots (" + (roots.empty() ? "none given" : roots) +
                  ") has " + folders.front() + "/align/*.obj|ply" +
                  (metadata_dir.empty() ? " (give the metadata folder when the folders are named by object name)" : ""));
  }
  geom::ReadOptions ro;
  ro.weld = true;  // scans split vertices at texture seams
  geom::Mesh mesh = geom::read_mesh(file->string(), ro);
  mesh.N.resize(0, 3);
  mesh.colors.resize(0, 3);
  oak::center_on_bounding_box(mesh);
  return mesh;
}

ImportReport import_oakbase(Repository& repo, const std::string& oakbase_dir, const OakBaseImport& options) {
  auto t0 = std::chrono::steady_clock::now();
  fs::path base(oakbase_dir);
  if (!fs::is_directory(base)) throw IOError("OakBase folder '" + oakbase_dir + "' does not exist");
  Metadata meta = read_metadata(options.metadata_dir);
  // Collect instances first (sorted), so errors name a position and the progress bar knows n.
  struct Instance {
    std::string category, id;
    fs::path dir;
  };
  std::vector<Instance> instances;
  std::vector<fs::path> cats;
  for (const auto& e : fs::directory_iterator(base))
    if (e.is_directory()) cats.push_back(e.path());
  std::sort(cats.begin(), cats.end());
  for (const auto& c : cats) {
    const oak::Category* cat = repo.taxonomy().find(c.filename().string());
    if (!cat)
      throw ConsistencyError("OakBase category folder '" + c.filename().string() +
                             "' is not a known category or alias; add the category first (nothing was imported)");
    std::vector<fs::path> objs;
    for (const auto& e : fs::directory_iterator(c))
      if (e.is_directory()) objs.push_back(e.path());
    std::sort(objs.begin(), objs.end());
    for (const auto& o : objs) instances.push_back({cat->name, o.filename().string(), o});
  }
  if (instances.empty()) throw InvalidInputError("OakBase folder '" + oakbase_dir + "' holds no <category>/<instance>/ folders");
  ImportReport report;
  Transaction txn(repo, options.user);
  txn.after_mesh_written = options.after_mesh_written;
  Progress progress("oak import", instances.size(), options.progress);
  for (std::size_t k = 0; k < instances.size(); ++k) {
    const Instance& in = instances[k];
    try {
      std::vector<fs::path> part_files;
      for (const auto& e : fs::directory_iterator(in.dir)) {
        std::string n = e.path().filename().string();
        if (e.is_regular_file() && n.rfind("part_", 0) == 0 && lower(e.path().extension().string()) == ".ply")
          part_files.push_back(e.path());
      }
      std::sort(part_files.begin(), part_files.end());
      if (part_files.empty()) throw ConsistencyError("no part_XX.ply files");
      oak::Object o;
      o.id = in.id;
      o.category = in.category;
      o.source = oak::Source::SelfCollected;
      std::vector<geom::MatX3d> points;
      bool all_faces = true;
      for (const auto& pf : part_files) {
        fs::path pj = fs::path(pf).replace_extension(".json");
        if (!fs::exists(pj)) throw IOError("part file '" + pf.string() + "' has no '" + pj.filename().string() + "'");
        json j = read_json(pj);
        if (!j.is_object() || !j.contains("name") || !j["name"].is_string() || !j.contains("attr") || !j["attr"].is_array())
          throw InvalidInputError("'" + pj.string() + "' must be {\"name\": str, \"attr\": [str, ...]}");
        oak::Part part;
        part.name = j["name"].get<std::string>();
        for (const auto& a : j["attr"]) {
          if (!a.is_string()) throw InvalidInputError("'" + pj.string() + "': \"attr\" must hold strings");
          part.phrases.push_back(a.get<std::string>());
        }
        try {
          part.phrases = repo.vocabulary().canonicalize(part.phrases);
        } catch (const ConsistencyError& e) {
          throw ConsistencyError("'" + pj.string() + "': " + e.what());
        }
        PlyPoints pts = read_ply_points(pf);
        all_faces = all_faces && pts.faces > 0;
        points.push_back(std::move(pts.P));
        o.parts.push_back(std::move(part));
      }
      // Object mesh: metadata name -> <root>/<name>/align/, else <root>/<id>/align/.
      std::vector<std::string> folders;
      const json* entry = nullptr;
      if (auto it = meta.real.find(in.id); it != meta.real.end()) entry = &it->second;
      if (auto it = meta.virt.find(in.id); !entry && it != meta.virt.end()) entry = &it->second;
      if (entry) {
        folders.push_back((*entry)["name"].get<std::string>());
        o.name = (*entry)["name"].get<std::string>();
        if (entry->contains("source") && (*entry)["source"].is_string()) o.source = oak::parse_source((*entry)["source"].get<std::string>());
      }
      folders.push_back(in.id);
      if (o.name.empty()) o.name = in.id;
      auto mesh_file = find_align_mesh(options.mesh_roots, folders);
      if (mesh_file) {
        geom::ReadOptions ro;
        ro.weld = true;  // scans split vertices at texture seams
        o.mesh = geom::read_mesh(mesh_file->string(), ro);
        o.provenance.imported_from = fs::absolute(*mesh_file).lexically_normal().string();
      } else if (all_faces) {
        std::vector<geom::Mesh> ms;
        for (const auto& pf : part_files) ms.push_back(geom::read_ply(pf.string()));
        std::vector<const geom::Mesh*> ptrs;
        for (auto& m : ms) ptrs.push_back(&m);
        for (std::size_t i = 0; i < ms.size(); ++i) ms[i].labels.assign(std::size_t(ms[i].num_vertices()), int(i));
        o.mesh = geom::concatenate(ptrs);
        o.provenance.imported_from = fs::absolute(in.dir).lexically_normal().string();
      } else {
        throw ConsistencyError("no object mesh: none of " + std::to_string(options.mesh_roots.size()) +
                               " mesh roots has <name>/align/*.obj|ply for it and its part files hold points only "
                               "(pass --objects with the OakInkObjectsV2 / OakInkVirtualObjectsV2 folders and --meta)");
      }
      o.mesh.N.resize(0, 3);
      o.mesh.colors.resize(0, 3);
      // Each mesh vertex takes the part of its nearest part point (both in the file frame).
      NearestLabel nearest(points);
      std::vector<double> dist(std::size_t(o.mesh.num_vertices()));
      std::vector<int> labels(std::size_t(o.mesh.num_vertices()));
      for (int v = 0; v < o.mesh.num_vertices(); ++v) {
        auto [l, d] = nearest.query(o.mesh.vertex(v));
        labels[std::size_t(v)] = l;
        dist[std::size_t(v)] = d;
      }
      std::vector<double> sorted = dist;
      std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
      double median = sorted[sorted.size() / 2];
      if (median > options.max_part_distance_m) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "its parts do not lie on its mesh (median vertex-to-part distance %.1f mm > %.1f mm): different frames or units",
                      median * 1e3, options.max_part_distance_m * 1e3);
        throw ConsistencyError(buf);
      }
      // Parts no mesh vertex is nearest to cannot be represented by labels.
      std::vector<int> count(o.parts.size(), 0);
      for (int l : labels) count[std::size_t(l)]++;
      std::vector<int> remap(o.parts.size(), -1);
      std::vector<oak::Part> kept;
      for (std::size_t i = 0; i < o.parts.size(); ++i) {
        if (count[i] == 0) {
          report.warnings.push_back("object '" + o.id + "': part '" + o.parts[i].name + "' covers no mesh vertex and was dropped");
          continue;
        }
        remap[i] = int(kept.size());
        kept.push_back(o.parts[i]);
      }
      for (int& l : labels) l = remap[std::size_t(l)];
      o.parts = std::move(kept);
      o.mesh.labels = labels;
      geom::Vec3 t = oak::center_on_bounding_box(o.mesh);
      o.provenance.params["offset_x_m"] = t.x();
      o.provenance.params["offset_y_m"] = t.y();
      o.provenance.params["offset_z_m"] = t.z();
      o.provenance.params["median_part_distance_m"] = median;
      report.ids.push_back(txn.add_object(o));
      report.per_category[o.category]++;
    } catch (const Error&) {
      rethrow_in("OakBase instance " + std::to_string(k + 1) + " of " + std::to_string(instances.size()) + " ('" +
                 in.dir.string() + "'); nothing was imported");
    }
    progress.advance(1, in.category);
  }
  txn.commit();
  progress.finish();
  report.added = report.ids.size();
  report.seconds = elapsed(t0);
  return report;
}

// ---------------------------------------------------------------- OakInk-Shape interactions

std::string InkImportReport::summary() const {
  std::string s = "read " + std::to_string(read) + " grasps, added " + std::to_string(added) + " interactions and " +
                  std::to_string(handover_pairs) + " handover pairs";
  if (already_stored) s += "; " + std::to_string(already_stored) + " already stored";
  if (!skipped_objects.empty()) {
    std::size_t n = 0;
    std::string ids_text;
    for (const auto& [id, k] : skipped_objects) {
      n += k;
      ids_text += (ids_text.empty() ? "" : ", ") + id + " (" + std::to_string(k) + ")";
    }
    s += "; skipped " + std::to_string(n) + " grasps on objects not in the repository: " + ids_text;
  }
  if (!skipped_folders.empty()) s += "; " + std::to_string(skipped_folders.size()) + " folders without hand_param.pkl";
  return s;
}

InkImportReport import_oakink_shape(Repository& repo, const std::string& path, const InkShapeImport& options) {
  ink::ImportReport read_report;
  std::vector<ink::Interaction> all = ink::import_oakink_shape(path, &read_report);
  InkImportReport report;
  report.read = all.size();
  report.skipped_folders = read_report.skipped;
  Transaction t(repo, options.user);
  std::vector<ink::Interaction> added;
  for (const ink::Interaction& x : all) {
    if (!repo.contains(x.object_id)) {
      ++report.skipped_objects[x.object_id];
      continue;
    }
    if (repo.contains_interaction(x.id)) {
      ++report.already_stored;
      continue;
    }
    t.add_interaction(x);
    report.ids.push_back(x.id);
    added.push_back(x);
  }
  for (const ink::HandoverPair& p : ink::find_handover_pairs(added)) {
    t.add_handover_pair(p);
    ++report.handover_pairs;
  }
  t.commit();
  report.added = report.ids.size();
  return report;
}

}  // namespace oakink::repo
