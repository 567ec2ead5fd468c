#include "oakink/ink/oakink_shape.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/hand/pickle.hpp"

namespace oakink::ink {

namespace fs = std::filesystem;

namespace {


std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t b = 0;
  while (b < s.size() && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  return s.substr(b);
}

std::string read_text(const fs::path& p) { return read_file(p.string()); }

void write_file(const fs::path& p, std::string_view data) {
  std::ofstream out(p, std::ios::binary);
  if (!out) throw IOError("cannot write " + p.string());
  out.write(data.data(), std::streamsize(data.size()));
  if (!out) throw IOError("failed writing " + p.string());
}

std::vector<fs::path> sorted_dirs(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// One array of `n` values from the hand_param dict.
template <int N>
Eigen::Matrix<double, N, 1> param_array(const hand::pickle::Value& root, const char* key, const std::string& file) {
  const hand::pickle::Value* v = root.get(key);
  if (!v) throw IOError(file + ": no '" + key + "' in hand_param.pkl (expected pose, shape, tsl)");
  if (v->kind != hand::pickle::Kind::Array)
    throw IOError(file + ": '" + key + "' is " + v->describe() + ", expected a numpy array");
  if (v->array.size() != N)
    throw IOError(file + ": '" + key + "' has shape " + v->array.shape_str() + ", expected " + std::to_string(N) +
                  " values");
  const std::vector<double> x = v->array.to_double();
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out[i] = x[size_t(i)];
  if (!out.allFinite()) throw IOError(file + ": '" + key + "' holds non-finite values");
  return out;
}

HandParams read_hand_param(const fs::path& p) {
  const std::string file = p.string();
  const hand::pickle::Document doc = hand::pickle::parse_file(file);
  const hand::pickle::Value& root = doc.root();
  if (root.kind != hand::pickle::Kind::Dict) throw IOError(file + ": expected a dict, found " + root.describe());
  HandParams h;
  h.side = Side::Right;
  h.pose = param_array<48>(root, "pose", file);
  h.shape = param_array<10>(root, "shape", file);
  h.tsl = param_array<3>(root, "tsl", file);
  return h;
}

void append_le(std::string& raw, uint64_t bits, int bytes) {
  for (int i = 0; i < bytes; ++i) raw.push_back(char((bits >> (8 * i)) & 0xff));
}

template <typename V>
void write_array(hand::pickle::Writer& w, const char* key, const V& v, bool f64) {
  w.unicode(key);
  w.put();
  std::string raw;
  for (int i = 0; i < v.size(); ++i) {
    if (f64) {
      uint64_t b;
      const double x = v[i];
      std::memcpy(&b, &x, 8);
      append_le(raw, b, 8);
    } else {
      uint32_t b;
      const float x = float(v[i]);
      std::memcpy(&b, &x, 4);
      append_le(raw, b, 4);
    }
  }
  w.ndarray({int64_t(v.size())}, f64 ? "<f8" : "<f4", raw);
  w.put();
}

std::string hand_param_pickle(const HandParams& h, bool f64) {
  hand::pickle::Writer w(3);
  w.empty_dict();
  w.put();
  w.mark();
  write_array(w, "pose", h.pose, f64);
  write_array(w, "shape", h.shape, f64);
  write_array(w, "tsl", h.tsl, f64);
  w.setitems();
  return w.finish();
}

}  // namespace

std::string shape_split(std::string_view object_id) {
  const int r = md5_mod(object_id, 10);
  return r < 8 ? "train" : r == 8 ? "val" : "test";
}

std::string SourceSequence::grasp_subject() const {
  if (intent_id != "0004") return subject;
  const size_t u = subject.find('_');
  if (u == std::string::npos) return subject;
  return alt ? subject.substr(u + 1) : subject.substr(0, u);
}

SourceSequence parse_source(std::string_view text) {
  // The OakInk toolkit's pattern: (stage)/(object:6)_(intent:4)_(subject:[_0-9]+)/(timestamp).
  static const std::regex re(R"((.+)/(.{6})_(.{4})_([_0-9]+)/([\-0-9]+))");
  const std::string s(text);
  std::smatch m;
  if (!std::regex_search(s, m, re))
    throw InvalidInputError("source sequence '" + s +
                            "' is not <stage>/<object>_<intent id>_<subject>/<timestamp> (OakInk-Shape source.txt)");
  SourceSequence q;
  q.stage = m[1];
  q.object_id = m[2];
  q.intent_id = m[3];
  q.subject = m[4];
  q.timestamp = m[5];
  q.alt = s.find("_alt") != std::string::npos;
  return q;
}

std::string ImportReport::summary() const {
  std::ostringstream s;
  s << recorded << " recorded and " << transferred << " transferred grasps, " << handover_pairs
    << " handover pairs";
  if (!skipped.empty()) s << ", " << skipped.size() << " folders skipped";
  s << ".";
  return s.str();
}

std::vector<Interaction> import_oakink_shape(const std::string& path, ImportReport* report) {
  fs::path root(path);
  if (fs::is_directory(root / "oakink_shape_v2")) root /= "oakink_shape_v2";
  if (!fs::is_directory(root)) throw IOError("OakInk-Shape folder not found: " + path);
  ImportReport rep;
  std::vector<Interaction> out;
  try {
    for (const fs::path& cat : sorted_dirs(root)) {
      for (const fs::path& obj : sorted_dirs(cat)) {
        for (const fs::path& grasp : sorted_dirs(obj)) {
          const std::string rel = cat.filename().string() + "/" + obj.filename().string() + "/" +
                                  grasp.filename().string();
          const bool has_own = fs::is_regular_file(grasp / "hand_param.pkl");
          std::vector<fs::path> targets;
          for (const fs::path& t : sorted_dirs(grasp))
            if (fs::is_regular_file(t / "hand_param.pkl")) targets.push_back(t);
          if (!has_own && targets.empty()) {
            rep.skipped.push_back(rel + ": no hand_param.pkl");
            continue;
          }
          const fs::path source_file = grasp / "source.txt";
          if (!fs::is_regular_file(source_file)) throw IOError("missing " + source_file.string());
          const std::string source_text = trim(read_text(source_file));
          SourceSequence src;
          try {
            src = parse_source(source_text);
          } catch (const InvalidInputError& e) {
            throw IOError(source_file.string() + ": " + e.what());
          }
          if (src.object_id != obj.filename().string())
            throw IOError(source_file.string() + ": names object " + src.object_id + " but the folder is " +
                          obj.filename().string());
          Intent intent;
          try {
            intent = intent_from_released_id(src.intent_id, src.alt);
          } catch (const InvalidInputError& e) {
            throw IOError(source_file.string() + ": " + e.what());
          }
          Interaction base;
          base.category = cat.filename().string();
          base.intent = intent;
          base.subject_id = src.grasp_subject();
          base.grasp_id = grasp.filename().string();
          base.provenance.source_sequence = source_text;
          if (has_own) {
            Interaction i = base;
            i.id = rel;
            i.object_id = obj.filename().string();
            i.hand = read_hand_param(grasp / "hand_param.pkl");
            i.provenance.kind = ProvenanceKind::Imported;
            i.provenance.path = (grasp / "hand_param.pkl").string();
            out.push_back(std::move(i));
            ++rep.recorded;
          }
          for (const fs::path& t : targets) {
            Interaction i = base;
            i.id = rel + "/" + t.filename().string();
            i.object_id = t.filename().string();
            i.hand = read_hand_param(t / "hand_param.pkl");
            i.provenance.kind = ProvenanceKind::Transferred;
            i.provenance.source_interaction = rel;
            i.provenance.path = (t / "hand_param.pkl").string();
            i.provenance.settings = {{"method", "released OakInk-Shape transfer (Tink)"}};
            out.push_back(std::move(i));
            ++rep.transferred;
          }
        }
      }
    }
  } catch (const fs::filesystem_error& e) {
    throw IOError("cannot list OakInk-Shape folder " + path + ": " + e.what());
  }
  std::sort(out.begin(), out.end(), [](const Interaction& a, const Interaction& b) { return a.id < b.id; });
  rep.handover_pairs = int(find_handover_pairs(out).size());
  if (report) *report = rep;
  return out;
}

void export_oakink_shape(const std::string& root_path, const std::vector<Interaction>& interactions,
                         const ExportOptions& options) {
  const fs::path root(root_path);
  std::map<std::string, const Interaction*> by_id;
  for (const Interaction& i : interactions) by_id[i.id] = &i;
  std::map<std::string, std::string> written;  // file -> interaction id
  std::map<std::string, std::string> sources;  // source.txt file -> its text
  // Plan every file first so that a conflict leaves nothing half written.
  struct Planned {
    fs::path dir;
    const Interaction* interaction;
    fs::path source_dir;
    std::string source_text;
  };
  std::vector<Planned> plan;
  for (const Interaction& i : interactions) {
    const std::string where = "export: interaction '" + i.id + "'";
    require(i.hand.side == Side::Right, where + ": OakInk-Shape holds right hands only");
    require(!i.category.empty(), where + ": no category (the layout's first folder)");
    require(!i.object_id.empty(), where + ": no object id");
    std::string grasp_id = i.grasp_id.empty() ? md5_hex(i.id).substr(0, 10) : i.grasp_id;
    std::string source_text = i.provenance.source_sequence;
    fs::path grasp_dir;
    if (i.provenance.kind == ProvenanceKind::Transferred) {
      std::string src_object;
      auto it = by_id.find(i.provenance.source_interaction);
      if (it != by_id.end()) {
        src_object = it->second->object_id;
        if (i.grasp_id.empty())
          grasp_id = it->second->grasp_id.empty() ? md5_hex(it->second->id).substr(0, 10) : it->second->grasp_id;
        if (source_text.empty()) source_text = it->second->provenance.source_sequence;
      }
      if (src_object.empty()) {
        require(!source_text.empty(), where + ": transferred, but neither its source interaction '" +
                                          i.provenance.source_interaction + "' nor a source sequence is given");
        src_object = parse_source(source_text).object_id;
      }
      grasp_dir = root / i.category / src_object / grasp_id;
      plan.push_back({grasp_dir / i.object_id, &i, grasp_dir, source_text});
    } else {
      grasp_dir = root / i.category / i.object_id / grasp_id;
      plan.push_back({grasp_dir, &i, grasp_dir, source_text});
    }
    Planned& p = plan.back();
    if (p.source_text.empty()) {
      const std::string subject = i.subject_id.empty() ? "0000" : i.subject_id;
      p.source_text = "oakink/" + (i.provenance.kind == ProvenanceKind::Transferred
                                       ? p.source_dir.parent_path().filename().string()
                                       : i.object_id) +
                      "_" + released_intent_id(i.intent) + "_" + subject + "/0000-00-00-00-00-00" +
                      (i.intent == Intent::Receive ? "_alt" : "");
    }
    const std::string file = (p.dir / "hand_param.pkl").string();
    auto [w, fresh] = written.emplace(file, i.id);
    if (!fresh)
      throw ConsistencyError("export: interactions '" + w->second + "' and '" + i.id + "' both map to " + file);
    const std::string sfile = (p.source_dir / "source.txt").string();
    auto [s, sfresh] = sources.emplace(sfile, p.source_text);
    if (!sfresh && s->second != p.source_text)
      throw ConsistencyError("export: two different source sequences for " + sfile + " (interaction '" + i.id + "')");
  }
  try {
    for (const Planned& p : plan) {
      fs::create_directories(p.dir);
      write_file(p.dir / "hand_param.pkl", hand_param_pickle(p.interaction->hand, options.float64));
    }
    for (const auto& [file, text] : sources) write_file(file, text + "\n");
  } catch (const fs::filesystem_error& e) {
    throw IOError("export: cannot create folders under " + root_path + ": " + e.what());
  }
}

}  // namespace oakink::ink
