#pragma once
// The interaction record of the Ink base (paper section 3.2): one hand on one object for one
// intent, with where it came from, how good it is and whether a person accepted it.
// Every type here has a JSON form (nlohmann) that round-trips exactly; see docs/ink.md.
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "oakink/hand/model.hpp"

namespace oakink::ink {

using hand::Side;

// The five intents of OakInk. Hand-out and receive are the two sides of a handover.
enum class Intent { Use, Hold, LiftUp, HandOut, Receive };

// "use", "hold", "lift-up", "hand-out", "receive".
std::string intent_name(Intent intent);
// Parses intent_name() spellings, the toolkit's "liftup" and "handout"/"hand_out"/"lift_up";
// throws InvalidInputError listing the valid names.
Intent parse_intent(std::string_view name);
// The released OakInk action id (FACTS.md section 6): use 0001, hold 0002, lift-up 0003,
// hand-out and receive 0004 (one handover id for both hands).
std::string released_intent_id(Intent intent);
// Inverse of released_intent_id; for 0004, `receiver` picks Receive over HandOut.
// Throws InvalidInputError for an unknown id.
Intent intent_from_released_id(std::string_view id, bool receiver = false);

// MANO-layout hand parameters in the object's canonical frame: pose = 16 x 3 axis-angle
// (root first, radians, flat_hand_mean), shape = 10 betas, tsl = translation (m).
struct HandParams {
  Side side = Side::Right;
  Eigen::Matrix<double, 48, 1> pose = Eigen::Matrix<double, 48, 1>::Zero();
  Eigen::Matrix<double, 10, 1> shape = Eigen::Matrix<double, 10, 1>::Zero();
  Eigen::Vector3d tsl = Eigen::Vector3d::Zero();
  bool operator==(const HandParams&) const = default;
};

// Where an interaction came from. Generated: sampled by a trained generation network (`oakink
// gen sample --store`); its settings name the model folder, task, seed and sample index.
enum class ProvenanceKind { Recorded, Synthesised, Transferred, Imported, Generated };
std::string provenance_name(ProvenanceKind kind);  // "recorded", "synthesised", ...
ProvenanceKind parse_provenance(std::string_view name);

struct Provenance {
  ProvenanceKind kind = ProvenanceKind::Recorded;
  std::string source_interaction;  // Transferred: the id of the source interaction
  std::string path;                // Imported: the file or folder it was read from
  // Synthesised / Transferred: the settings used (free-form object, e.g. Tink options).
  nlohmann::json settings = nlohmann::json::object();
  // The released layout's source.txt (recorded sequence), kept verbatim when known.
  std::string source_sequence;
  bool operator==(const Provenance&) const = default;
};

// One measured quantity with its unit, e.g. {"penetration_depth", 0.11, "cm"}.
struct Metric {
  std::string name;
  double value = 0;
  std::string unit;  // "cm", "cm3", "mm", "deg", "" for unitless
  bool operator==(const Metric&) const = default;
};

// Grasp quality once computed (the metrics module fills it).
struct QualityMetrics {
  std::vector<Metric> values;
  std::string computed_at;  // ISO 8601 UTC, e.g. "2026-12-15T11:20:00Z"
  std::string method;       // what computed them (tool, version, settings)
  // Sets (or replaces) a metric by name.
  void set(const std::string& name, double value, const std::string& unit);
  // The metric of that name, or nullptr.
  const Metric* find(std::string_view name) const;
  bool operator==(const QualityMetrics&) const = default;
};

enum class ReviewStatus { Pending, Accepted, Rejected };
std::string review_status_name(ReviewStatus status);  // "pending", "accepted", "rejected"
ReviewStatus parse_review_status(std::string_view name);

struct Review {
  ReviewStatus status = ReviewStatus::Pending;
  std::string reviewer;  // who decided (empty while pending)
  std::string time;      // when, ISO 8601 UTC (empty while pending)
  std::string comment;
  bool operator==(const Review&) const = default;
};

// One hand-object interaction.
struct Interaction {
  std::string id;           // unique key, e.g. "mug/A16013/0ab3c5f6d1" for imported grasps
  std::string category;     // object category (OakInk folder name), may be empty
  std::string object_id;    // the object the hand is on
  // Object pose: canonical object frame -> world (rigid 4 x 4). The hand lives in the
  // canonical frame, so this only places the pair in a scene.
  Eigen::Matrix4d object_pose = Eigen::Matrix4d::Identity();
  Intent intent = Intent::Hold;
  std::string subject_id;   // who performed it ("" for synthesised grasps)
  std::string grasp_id;     // the released layout's grasp folder name, when known
  HandParams hand;
  Provenance provenance;
  std::optional<QualityMetrics> quality;
  Review review;

  Eigen::Matrix3d object_rotation() const { return object_pose.topLeftCorner<3, 3>(); }
  Eigen::Vector3d object_translation() const { return object_pose.topRightCorner<3, 1>(); }
  void set_object_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
  bool operator==(const Interaction&) const = default;
};

// Checks an interaction: non-empty id and object id, finite parameters, object_pose rigid
// (orthonormal rotation with det +1 within 1e-6, last row 0 0 0 1), transferred ones name
// their source, imported ones their path. Throws InvalidInputError naming id and field.
void validate(const Interaction& interaction);

// A handover: the giver's hand-out and the receiver's receive on the same object at the
// same moment (ids of two interactions).
struct HandoverPair {
  std::string giver;     // Intent::HandOut
  std::string receiver;  // Intent::Receive
  bool operator==(const HandoverPair&) const = default;
};

// Pairs up handovers in `interactions`: a HandOut and a Receive with the same object id,
// the same recording (source sequence, ignoring the receiver's "_alt" mark) and different
// subjects (or no subject ids).
// Each interaction is used at most once; unmatched ones are left out.
std::vector<HandoverPair> find_handover_pairs(const std::vector<Interaction>& interactions);

// JSON. Matrices are lists of rows; every enum is its name string. from_json throws
// InvalidInputError naming the missing or malformed field.
void to_json(nlohmann::json& j, const HandParams& p);
void from_json(const nlohmann::json& j, HandParams& p);
void to_json(nlohmann::json& j, const Provenance& p);
void from_json(const nlohmann::json& j, Provenance& p);
void to_json(nlohmann::json& j, const Metric& m);
void from_json(const nlohmann::json& j, Metric& m);
void to_json(nlohmann::json& j, const QualityMetrics& q);
void from_json(const nlohmann::json& j, QualityMetrics& q);
void to_json(nlohmann::json& j, const Review& r);
void from_json(const nlohmann::json& j, Review& r);
void to_json(nlohmann::json& j, const Interaction& i);
void from_json(const nlohmann::json& j, Interaction& i);
void to_json(nlohmann::json& j, const HandoverPair& p);
void from_json(const nlohmann::json& j, HandoverPair& p);

// Reads / writes a JSON file holding a list of interactions. Throws IOError naming the file.
std::vector<Interaction> read_interactions_json(const std::string& path);
void write_interactions_json(const std::string& path, const std::vector<Interaction>& interactions);

}  // namespace oakink::ink
