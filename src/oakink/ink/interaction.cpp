#include "oakink/ink/interaction.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"

namespace oakink::ink {

using nlohmann::json;

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The value of a required key; InvalidInputError names the object and the key.
const json& field(const json& j, const char* key, const char* what) {
  if (!j.is_object()) throw InvalidInputError(std::string(what) + ": expected a JSON object");
  auto it = j.find(key);
  if (it == j.end()) throw InvalidInputError(std::string(what) + ": missing field '" + key + "'");
  return *it;
}

std::string get_string(const json& j, const char* key, const char* what, bool required = true) {
  if (!required && !j.contains(key)) return {};
  const json& v = field(j, key, what);
  if (!v.is_string()) throw InvalidInputError(std::string(what) + ": field '" + key + "' must be a string");
  return v.get<std::string>();
}

// A fixed-length numeric vector.
template <int N>
Eigen::Matrix<double, N, 1> get_vector(const json& j, const char* key, const char* what) {
  const json& v = field(j, key, what);
  if (!v.is_array() || v.size() != size_t(N))
    throw InvalidInputError(std::string(what) + ": field '" + key + "' must be a list of " + std::to_string(N) +
                            " numbers");
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) {
    if (!v[size_t(i)].is_number())
      throw InvalidInputError(std::string(what) + ": field '" + key + "' holds a non-number at " + std::to_string(i));
    out[i] = v[size_t(i)].get<double>();
  }
  return out;
}

template <typename M>
json rows_json(const M& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

template <int R, int C>
Eigen::Matrix<double, R, C> get_matrix(const json& v, const std::string& what) {
  Eigen::Matrix<double, R, C> m;
  if (!v.is_array() || v.size() != size_t(R))
    throw InvalidInputError(what + " must be " + std::to_string(R) + " rows of " + std::to_string(C) + " numbers");
  for (int r = 0; r < R; ++r) {
    const json& row = v[size_t(r)];
    if (!row.is_array() || row.size() != size_t(C))
      throw InvalidInputError(what + " must be " + std::to_string(R) + " rows of " + std::to_string(C) + " numbers");
    for (int c = 0; c < C; ++c) {
      if (!row[size_t(c)].is_number()) throw InvalidInputError(what + " holds a non-number");
      m(r, c) = row[size_t(c)].get<double>();
    }
  }
  return m;
}

template <typename V>
json list_json(const V& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

}  // namespace

std::string intent_name(Intent intent) {
  switch (intent) {
    case Intent::Use: return "use";
    case Intent::Hold: return "hold";
    case Intent::LiftUp: return "lift-up";
    case Intent::HandOut: return "hand-out";
    case Intent::Receive: return "receive";
  }
  return "hold";
}

Intent parse_intent(std::string_view name) {
  const std::string n = lower(name);
  if (n == "use") return Intent::Use;
  if (n == "hold") return Intent::Hold;
  if (n == "lift-up" || n == "liftup" || n == "lift_up") return Intent::LiftUp;
  if (n == "hand-out" || n == "handout" || n == "hand_out") return Intent::HandOut;
  if (n == "receive") return Intent::Receive;
  throw InvalidInputError("unknown intent '" + std::string(name) +
                          "' (expected use, hold, lift-up, hand-out or receive)");
}

std::string released_intent_id(Intent intent) {
  switch (intent) {
    case Intent::Use: return "0001";
    case Intent::Hold: return "0002";
    case Intent::LiftUp: return "0003";
    case Intent::HandOut:
    case Intent::Receive: return "0004";
  }
  return "0002";
}

Intent intent_from_released_id(std::string_view id, bool receiver) {
  if (id == "0001") return Intent::Use;
  if (id == "0002") return Intent::Hold;
  if (id == "0003") return Intent::LiftUp;
  if (id == "0004") return receiver ? Intent::Receive : Intent::HandOut;
  throw InvalidInputError("unknown OakInk intent id '" + std::string(id) + "' (expected 0001, 0002, 0003 or 0004)");
}

std::string provenance_name(ProvenanceKind kind) {
  switch (kind) {
    case ProvenanceKind::Recorded: return "recorded";
    case ProvenanceKind::Synthesised: return "synthesised";
    case ProvenanceKind::Transferred: return "transferred";
    case ProvenanceKind::Imported: return "imported";
    case ProvenanceKind::Generated: return "generated";
  }
  return "recorded";
}

ProvenanceKind parse_provenance(std::string_view name) {
  const std::string n = lower(name);
  if (n == "recorded") return ProvenanceKind::Recorded;
  if (n == "synthesised" || n == "synthesized") return ProvenanceKind::Synthesised;
  if (n == "transferred") return ProvenanceKind::Transferred;
  if (n == "imported") return ProvenanceKind::Imported;
  if (n == "generated") return ProvenanceKind::Generated;
  throw InvalidInputError("unknown provenance '" + std::string(name) +
                          "' (expected recorded, synthesised, transferred, imported or generated)");
}

std::string review_status_name(ReviewStatus status) {
  switch (status) {
    case ReviewStatus::Pending: return "pending";
    case ReviewStatus::Accepted: return "accepted";
    case ReviewStatus::Rejected: return "rejected";
  }
  return "pending";
}

ReviewStatus parse_review_status(std::string_view name) {
  const std::string n = lower(name);
  if (n == "pending") return ReviewStatus::Pending;
  if (n == "accepted") return ReviewStatus::Accepted;
  if (n == "rejected") return ReviewStatus::Rejected;
  throw InvalidInputError("unknown review status '" + std::string(name) + "' (expected pending, accepted or rejected)");
}

void QualityMetrics::set(const std::string& name, double value, const std::string& unit) {
  for (Metric& m : values) {
    if (m.name == name) {
      m.value = value;
      m.unit = unit;
      return;
    }
  }
  values.push_back({name, value, unit});
}

const Metric* QualityMetrics::find(std::string_view name) const {
  for (const Metric& m : values)
    if (m.name == name) return &m;
  return nullptr;
}

void Interaction::set_object_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  object_pose.setIdentity();
  object_pose.topLeftCorner<3, 3>() = R;
  object_pose.topRightCorner<3, 1>() = t;
}

void validate(const Interaction& i) {
  const std::string where = "interaction '" + i.id + "'";
  require(!i.id.empty(), "interaction: empty id");
  require(!i.object_id.empty(), where + ": empty object_id");
  require(i.hand.pose.allFinite(), where + ": non-finite hand pose");
  require(i.hand.shape.allFinite(), where + ": non-finite hand shape");
  require(i.hand.tsl.allFinite(), where + ": non-finite hand tsl");
  require(i.object_pose.allFinite(), where + ": non-finite object_pose");
  const Eigen::Matrix3d R = i.object_rotation();
  require((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
              std::abs(R.determinant() - 1.0) < 1e-6,
          where + ": object_pose rotation is not a rotation (orthonormal, det +1)");
  require(i.object_pose.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)),
          where + ": object_pose last row must be 0 0 0 1");
  if (i.provenance.kind == ProvenanceKind::Transferred)
    require(!i.provenance.source_interaction.empty(), where + ": transferred without a source interaction");
  if (i.provenance.kind == ProvenanceKind::Imported)
    require(!i.provenance.path.empty(), where + ": imported without a path");
  if (i.provenance.kind == ProvenanceKind::Generated)
    require(i.provenance.settings.is_object() && i.provenance.settings.contains("model") &&
                i.provenance.settings.contains("seed"),
            where + ": generated without the model and seed in its provenance settings");
}

std::vector<HandoverPair> find_handover_pairs(const std::vector<Interaction>& interactions) {
  std::vector<HandoverPair> pairs;
  std::vector<bool> used(interactions.size(), false);
  // Receivers grouped by (object, sequence) so that pairing is linear in practice.
  // The receiver's source sequence is the giver's with an "_alt" mark (OakInk-Shape).
  auto recording = [](const Interaction& i) {
    std::string s = i.provenance.source_sequence;
    for (size_t k; (k = s.find("_alt")) != std::string::npos;) s.erase(k, 4);
    return std::make_pair(i.object_id, s);
  };
  std::multimap<std::pair<std::string, std::string>, size_t> receivers;
  for (size_t k = 0; k < interactions.size(); ++k)
    if (interactions[k].intent == Intent::Receive) receivers.emplace(recording(interactions[k]), k);
  for (size_t g = 0; g < interactions.size(); ++g) {
    const Interaction& giver = interactions[g];
    if (giver.intent != Intent::HandOut) continue;
    auto [lo, hi] = receivers.equal_range(recording(giver));
    for (auto it = lo; it != hi; ++it) {
      const size_t r = it->second;
      const std::string& rs = interactions[r].subject_id;
      if (used[r] || (!rs.empty() && rs == giver.subject_id)) continue;
      used[r] = true;
      pairs.push_back({giver.id, interactions[r].id});
      break;
    }
  }
  return pairs;
}

// ---- JSON ----

void to_json(json& j, const HandParams& p) {
  j = json{{"side", p.side == Side::Right ? "right" : "left"},
           {"pose", list_json(p.pose)},
           {"shape", list_json(p.shape)},
           {"tsl_m", list_json(p.tsl)}};
}

void from_json(const json& j, HandParams& p) {
  const std::string side = lower(get_string(j, "side", "hand"));
  if (side == "right")
    p.side = Side::Right;
  else if (side == "left")
    p.side = Side::Left;
  else
    throw InvalidInputError("hand: side must be 'right' or 'left', got '" + side + "'");
  p.pose = get_vector<48>(j, "pose", "hand");
  p.shape = get_vector<10>(j, "shape", "hand");
  p.tsl = get_vector<3>(j, "tsl_m", "hand");
}

void to_json(json& j, const Provenance& p) {
  j = json{{"kind", provenance_name(p.kind)}};
  if (!p.source_interaction.empty()) j["source_interaction"] = p.source_interaction;
  if (!p.path.empty()) j["path"] = p.path;
  if (!p.settings.empty()) j["settings"] = p.settings;
  if (!p.source_sequence.empty()) j["source_sequence"] = p.source_sequence;
}

void from_json(const json& j, Provenance& p) {
  p = Provenance{};
  p.kind = parse_provenance(get_string(j, "kind", "provenance"));
  p.source_interaction = get_string(j, "source_interaction", "provenance", false);
  p.path = get_string(j, "path", "provenance", false);
  p.source_sequence = get_string(j, "source_sequence", "provenance", false);
  if (j.contains("settings")) {
    if (!j["settings"].is_object()) throw InvalidInputError("provenance: field 'settings' must be an object");
    p.settings = j["settings"];
  }
}

void to_json(json& j, const Metric& m) { j = json{{"name", m.name}, {"value", m.value}, {"unit", m.unit}}; }

void from_json(const json& j, Metric& m) {
  m.name = get_string(j, "name", "metric");
  const json& v = field(j, "value", "metric");
  if (!v.is_number()) throw InvalidInputError("metric '" + m.name + "': field 'value' must be a number");
  m.value = v.get<double>();
  m.unit = get_string(j, "unit", "metric");
}

void to_json(json& j, const QualityMetrics& q) {
  j = json{{"values", q.values}, {"computed_at", q.computed_at}, {"method", q.method}};
}

void from_json(const json& j, QualityMetrics& q) {
  const json& v = field(j, "values", "quality");
  if (!v.is_array()) throw InvalidInputError("quality: field 'values' must be a list");
  q.values.clear();
  for (const json& m : v) q.values.push_back(m.get<Metric>());
  q.computed_at = get_string(j, "computed_at", "quality", false);
  q.method = get_string(j, "method", "quality", false);
}

void to_json(json& j, const Review& r) {
  j = json{{"status", review_status_name(r.status)}, {"reviewer", r.reviewer}, {"time", r.time}};
  if (!r.comment.empty()) j["comment"] = r.comment;
}

void from_json(const json& j, Review& r) {
  r.status = parse_review_status(get_string(j, "status", "review"));
  r.reviewer = get_string(j, "reviewer", "review", false);
  r.time = get_string(j, "time", "review", false);
  r.comment = get_string(j, "comment", "review", false);
}

void to_json(json& j, const Interaction& i) {
  j = json{{"id", i.id},
           {"category", i.category},
           {"object_id", i.object_id},
           {"object_pose", rows_json(i.object_pose)},
           {"intent", intent_name(i.intent)},
           {"released_intent_id", released_intent_id(i.intent)},
           {"subject_id", i.subject_id},
           {"grasp_id", i.grasp_id},
           {"hand", i.hand},
           {"provenance", i.provenance},
           {"review", i.review}};
  if (i.quality) j["quality"] = *i.quality;
}

void from_json(const json& j, Interaction& i) {
  i = Interaction{};
  i.id = get_string(j, "id", "interaction");
  const std::string where = "interaction '" + i.id + "'";
  try {
    i.category = get_string(j, "category", "interaction", false);
    i.object_id = get_string(j, "object_id", "interaction");
    if (j.contains("object_pose")) {
      const json& p = j["object_pose"];
      if (p.is_object()) {  // {"R": 3 x 3, "t_m": 3}
        const Eigen::Matrix3d R = get_matrix<3, 3>(field(p, "R", "object_pose"), "object_pose.R");
        const Eigen::Vector3d t = get_vector<3>(p, "t_m", "object_pose");
        i.set_object_pose(R, t);
      } else {
        i.object_pose = get_matrix<4, 4>(p, "object_pose");
      }
    }
    i.intent = parse_intent(get_string(j, "intent", "interaction"));
    i.subject_id = get_string(j, "subject_id", "interaction", false);
    i.grasp_id = get_string(j, "grasp_id", "interaction", false);
    i.hand = field(j, "hand", "interaction").get<HandParams>();
    if (j.contains("provenance")) i.provenance = j["provenance"].get<Provenance>();
    if (j.contains("review")) i.review = j["review"].get<Review>();
    if (j.contains("quality") && !j["quality"].is_null()) i.quality = j["quality"].get<QualityMetrics>();
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(where + ": " + e.what());
  } catch (const json::exception& e) {
    throw InvalidInputError(where + ": " + e.what());
  }
}

void to_json(json& j, const HandoverPair& p) { j = json{{"giver", p.giver}, {"receiver", p.receiver}}; }

void from_json(const json& j, HandoverPair& p) {
  p.giver = get_string(j, "giver", "handover pair");
  p.receiver = get_string(j, "receiver", "handover pair");
}

std::vector<Interaction> read_interactions_json(const std::string& path) {
  const std::string text = read_file(path, "interactions file");
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw IOError(path + ": not valid JSON (" + e.what() + ")");
  }
  const json& list = j.is_object() && j.contains("interactions") ? j["interactions"] : j;
  if (!list.is_array()) throw IOError(path + ": expected a list of interactions");
  std::vector<Interaction> out;
  out.reserve(list.size());
  for (size_t k = 0; k < list.size(); ++k) {
    try {
      out.push_back(list[k].get<Interaction>());
    } catch (const InvalidInputError& e) {
      throw IOError(path + ": element " + std::to_string(k) + ": " + e.what());
    }
  }
  return out;
}

void write_interactions_json(const std::string& path, const std::vector<Interaction>& interactions) {
  std::ofstream out(path);
  if (!out) throw IOError("cannot write interactions file " + path);
  out << json(interactions).dump(1) << '\n';
  if (!out) throw IOError("failed writing interactions file " + path);
}

}  // namespace oakink::ink
