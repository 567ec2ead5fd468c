#pragma once
// The OakInk repository store: one directory holding an SQLite database `oakink.sqlite`
// (WAL mode: many readers while one process writes; schema versioned by PRAGMA user_version
// and a list of migrations) and the object meshes `meshes/<object_id>.ply` (binary PLY with a
// per-vertex `label` = part index). Every write happens in a Transaction: it validates before
// touching anything, and a failure or an abandoned transaction leaves the store as it was.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "oakink/ink/contact.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/oak/knowledge.hpp"

namespace oakink::repo {

inline constexpr const char* kDatabaseFile = "oakink.sqlite";
inline constexpr const char* kMeshDir = "meshes";
// Where commands look for the repository when no --repo is given: $OAKINK_REPO when set and
// non-empty, else ./oakink-repo.
std::string default_repository_dir();
// PRAGMA application_id of an oakink database ("OAKN").
inline constexpr int kApplicationId = 0x4F414B4E;
// One step of the schema. Migrations are append-only: version k+1 follows version k, and a
// released migration never changes. Each runs in its own transaction together with the
// PRAGMA user_version bump, so a failing migration leaves the store at the version before.
// Version 2 adds the Ink tables (interactions, contacts, handover_pairs), referencing
// objects(id); version 3 Tink's (mapped_contacts, review_votes); version 4 the provenance
// 'generated' (the interactions table rebuilt: SQLite cannot alter a CHECK constraint);
// version 5 the perceptual survey's ratings (survey_ratings); docs/ink.md describes them.
struct Migration {
  int version = 0;
  std::string name;  // one line, recorded in repository_info as "migration.<version>"
  std::string sql;   // one or more statements
  // Run with foreign key enforcement off (SQLite's procedure for rebuilding a referenced
  // table: dropping it with enforcement on would cascade into the tables that reference it);
  // PRAGMA foreign_key_check must find nothing before the commit.
  bool foreign_keys_off = false;
};
// The migrations this build applies, versions 1, 2, ... in order.
const std::vector<Migration>& schema_migrations();
// The newest schema version this build knows (PRAGMA user_version after all migrations).
int latest_schema_version();

enum class OpenMode {
  ReadOnly,   // the database must exist; nothing is written
  ReadWrite,  // the database must exist; older schemas are migrated
  Create,     // as ReadWrite, but an absent or empty directory becomes a new repository
};

// Filters of find_objects(); empty fields do not filter.
struct ObjectQuery {
  std::string category;   // name or alias
  std::string top_class;  // "maniptool" / "functool"
  std::string phrase;     // any accepted spelling: objects with a part carrying it
  std::string source;     // "procedural", "user", ...
  std::size_t limit = 0;  // 0: all
};

// Filters of find_interactions(); empty fields do not filter.
struct InteractionQuery {
  std::string object_id;
  std::string category;    // name or alias: interactions on objects of that category
  std::string intent;      // any spelling ink::parse_intent accepts
  std::string provenance;  // "recorded", "synthesised", "transferred", "imported"
  std::size_t limit = 0;   // 0: all
  // false: provenance.settings come back as an empty object (a listing that does not show
  // them reads 10,000 interactions 2.5x as fast: bench_serve, 695 -> 273 ms).
  bool with_settings = true;
};

// A contact map as stored: per object vertex the hand region (-1 none) and contactness. The
// map's anchor / anchor_distance_m arrays are not stored (they come back empty).
struct StoredContact {
  std::string interaction_id;
  std::string method;       // "paper" / "tink"
  std::string computed_at;  // ISO 8601 UTC
  ink::ContactMap map;
};

// Tink's contact mapped from the source object to the target (stored with a transferred
// interaction): contact points on the target surface (m, canonical frame), the hand region
// (0..16) and contactness in (0, 1] of each.
struct MappedContact {
  std::string interaction_id;
  geom::MatX3d points;
  std::vector<int> region;
  std::vector<double> contactness;
  std::string method;  // e.g. "icp+nn", "nn"
};

// One reviewer's verdict on an interaction (oakink tink review).
struct ReviewVote {
  std::string interaction_id;
  std::string reviewer;
  bool accept = false;
  std::string comment;
  std::string time;  // ISO 8601 UTC; set by the store when empty
};

// One reviewer's answer in the perceptual survey (paper supplementary D): how much they agree
// that "the hand is interacting naturally with the object", 1 (strongly disagree) to 5
// (strongly agree). repo/review.hpp has the rules around it.
struct SurveyRating {
  std::string interaction_id;
  std::string reviewer;
  int score = 0;     // 1..5
  std::string time;  // ISO 8601 UTC; set by the store when empty
};
// The survey's answers on the interactions of one provenance (the paper's Table 6, last row).
struct RatingSummary {
  std::string provenance;        // "recorded", "synthesised", "transferred", "imported", "generated"
  std::size_t ratings = 0;       // answers
  std::size_t interactions = 0;  // interactions with at least one answer
  std::size_t reviewers = 0;     // distinct reviewers
  double mean_score = 0;         // mean of the answers (1..5)
};

class Transaction;

class Repository {
 public:
  // Opens (or creates) the repository in `dir`. Throws ConsistencyError when `dir` is not an
  // oakink repository (exists, non-empty, no oakink.sqlite; or a database with another
  // application_id or a newer schema) and IOError when it cannot be read; in every error case
  // nothing in `dir` is changed.
  static Repository open(const std::string& dir, OpenMode mode = OpenMode::ReadOnly);
  // As above with another migration list (versions 1..n in order, or InvalidInputError), for
  // trying a new migration on a copy of a store before it joins schema_migrations(). A
  // writable open applies the missing ones; a read-only open never migrates.
  static Repository open(const std::string& dir, OpenMode mode, const std::vector<Migration>& migrations);
  Repository(Repository&&) noexcept;
  Repository& operator=(Repository&&) noexcept;
  ~Repository();

  const std::string& root() const;
  // How long a write waits for another writer's lock before failing with IOError (default 10 s).
  void set_busy_timeout_ms(int ms);
  int schema_version() const;
  bool writable() const;

  // Built-in taxonomy / vocabulary plus this repository's additions.
  const oak::Taxonomy& taxonomy() const;
  const oak::Vocabulary& vocabulary() const;

  std::size_t count_objects() const;
  bool contains(const std::string& id) const;
  // Records (no mesh; parts with names, phrases and vertex counts), in insertion order.
  std::vector<oak::Object> find_objects(const ObjectQuery& query = {}) const;
  std::optional<oak::Object> find_object(const std::string& id) const;
  // The record plus its mesh and part vertex sets. Throws ConsistencyError for an unknown id,
  // IOError when the mesh file is missing or unreadable.
  oak::Object load_object(const std::string& id) const;
  // What is wrong with the store, at most `max_problems` lines, empty when nothing is:
  // SQLite's PRAGMA integrity_check and foreign_key_check, and objects without a mesh file.
  std::vector<std::string> check_integrity(std::size_t max_problems = 20) const;
  // Path of the object's mesh file (whether or not it exists).
  std::string mesh_path(const std::string& id) const;
  // Every object as a record, for graph queries (similarity, clusters, intents).
  oak::KnowledgeBase knowledge() const;
  // The k objects most similar by affordance (Jaccard over attribute sets), as
  // oak::KnowledgeBase::similar but reading only the phrase table.
  std::vector<oak::SimilarObject> similar(const std::string& id, std::size_t k) const;

  // Interactions (the Ink tables). Records come back with category = the object's category.
  std::size_t count_interactions() const;
  bool contains_interaction(const std::string& id) const;
  // In insertion order.
  std::vector<ink::Interaction> find_interactions(const InteractionQuery& query = {}) const;
  std::optional<ink::Interaction> find_interaction(const std::string& id) const;
  // As find_interaction; throws ConsistencyError for an unknown id.
  ink::Interaction load_interaction(const std::string& id) const;
  // The stored contact of an interaction, if any.
  std::optional<StoredContact> find_contact(const std::string& interaction_id) const;
  // Handover pairs (giver, receiver), all or those on one object, in insertion order.
  std::vector<ink::HandoverPair> handover_pairs(const std::string& object_id = {}) const;
  // Tink's mapped contact of a transferred interaction, if stored.
  std::optional<MappedContact> find_mapped_contact(const std::string& interaction_id) const;
  // Review votes of an interaction, in the order cast (one per reviewer; a later vote of the
  // same reviewer replaces the earlier one).
  std::vector<ReviewVote> review_votes(const std::string& interaction_id) const;
  // Every vote at once, in the order cast, for listings.
  std::vector<ReviewVote> all_review_votes() const;
  // Survey ratings of an interaction, in the order given (one per reviewer). Empty on a
  // repository opened read-only at a schema before version 5.
  std::vector<SurveyRating> survey_ratings(const std::string& interaction_id) const;
  // Every rating at once (interaction id, reviewer, score, time), for listings.
  std::vector<SurveyRating> all_survey_ratings() const;
  // The mean answer per provenance, for the provenances with answers, in provenance order.
  std::vector<RatingSummary> rating_summary() const;
  // SQLite's PRAGMA data_version of this connection: it changes when another connection
  // (another process, or another Repository object) commits, so a reader can tell that what
  // it cached is stale. The connection's own commits do not change it.
  std::int64_t data_version() const;
  // Free key / value facts about the repository (the repository_info table), e.g. pipeline
  // stage records. Keys "migration.*" and "application" are the store's own.
  std::optional<std::string> info(const std::string& key) const;
  std::vector<std::pair<std::string, std::string>> info_with_prefix(const std::string& prefix) const;

  // One-shot writes (each its own transaction).
  std::string add_interaction(const ink::Interaction& interaction);
  void store_contact(const std::string& interaction_id, const ink::ContactMap& map, const std::string& method = "paper");
  void add_handover_pair(const ink::HandoverPair& pair);
  void set_quality(const std::string& interaction_id, const ink::QualityMetrics& quality);
  void set_review(const std::string& interaction_id, const ink::Review& review);
  void store_mapped_contact(const std::string& interaction_id, const MappedContact& contact);
  void add_review_vote(const ReviewVote& vote);
  void add_survey_rating(const SurveyRating& rating);
  void set_info(const std::string& key, const std::string& value);
  void add_category(const oak::Category& category, const std::string& user = {});
  void add_phrase(const oak::Phrase& phrase, const std::string& user = {});
  std::string add_object(const oak::Object& object);

  struct Impl;

 private:
  friend class Transaction;
  explicit Repository(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// A write transaction (BEGIN IMMEDIATE: other writers wait, readers go on). Objects are
// validated against the repository and the transaction's own earlier additions, their mesh
// files written, their rows inserted; commit() makes everything visible at once. Destroying an
// uncommitted transaction (or commit() failing) rolls the database back and deletes the mesh
// files it wrote.
class Transaction {
 public:
  // \pre repo opened writable
  explicit Transaction(Repository& repo, std::string user = {});
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  void add_category(oak::Category category);
  void add_phrase(oak::Phrase phrase);
  // Validates (oak::KnowledgeBase::check_object + duplicate id in the store), writes
  // meshes/<id>.ply, inserts the rows. Returns the id. Throws ConsistencyError /
  // InvalidInputError before writing anything for this object.
  std::string add_object(const oak::Object& object);
  // Validates (ink::validate; valid intent and side; the object exists in the store; a given
  // category is the object's; a transferred one does not name itself as its source, which
  // need not be stored; the id is new), then
  // inserts. Throws InvalidInputError / ConsistencyError naming the id before writing anything.
  std::string add_interaction(const ink::Interaction& interaction);
  // Stores (or replaces) the contact of a stored interaction: one region in -1..16 and one
  // contactness in [0, 1] (0 where region -1) per object vertex.
  void store_contact(const std::string& interaction_id, const ink::ContactMap& map, const std::string& method = "paper");
  // Pairs a stored hand-out (giver) with a stored receive (receiver) on the same object; each
  // interaction is in at most one pair.
  void add_handover_pair(const ink::HandoverPair& pair);
  // Sets (replaces) the quality metrics of a stored interaction.
  void set_quality(const std::string& interaction_id, const ink::QualityMetrics& quality);
  // Sets the review status (with reviewer, time, comment) of a stored interaction.
  void set_review(const std::string& interaction_id, const ink::Review& review);
  // Stores (or replaces) the mapped contact of a stored interaction: equal sizes, regions
  // 0..16, contactness in [0, 1], finite points.
  void store_mapped_contact(const std::string& interaction_id, const MappedContact& contact);
  // Records (or replaces) a reviewer's vote; the reviewer name must be non-empty.
  void add_review_vote(const ReviewVote& vote);
  // Records (or replaces) a reviewer's survey rating: a non-empty reviewer, score 1..5, a
  // stored interaction (InvalidInputError / ConsistencyError naming the interaction).
  void add_survey_rating(const SurveyRating& rating);
  // Sets a repository_info entry (not the store's own keys: "migration.*", "application").
  void set_info(const std::string& key, const std::string& value);
  std::size_t interactions_added() const { return interactions_added_; }
  void commit();
  void rollback();
  std::size_t objects_added() const { return written_.size(); }
  bool committed() const { return committed_; }

  // Test seam: called after each object's mesh file is written with the object's position in
  // this transaction (0-based); throwing from it simulates an interrupted import.
  std::function<void(std::size_t)> after_mesh_written;

 private:
  Repository& repo_;
  std::string user_;
  std::vector<std::string> written_;  // mesh files this transaction created
  std::size_t interactions_added_ = 0;
  bool active_ = false, committed_ = false;
  std::unique_ptr<oak::KnowledgeBase> kb_;  // the repository's vocabulary + this transaction's
};

// Writes the object's mesh with part labels (binary PLY, `label` = part index) to out_ply
// and a JSON sidecar next to it (same stem, .json) in the format `oakink oak add` reads, so
// an export can be re-imported. Returns the sidecar path.
std::string export_object(const Repository& repo, const std::string& id, const std::string& out_ply);

// The user name recorded as provenance when none is given: $OAKINK_USER, else $USER, else "".
std::string default_user();
// UTC time as ISO 8601 ("2024-05-01T12:00:00Z").
std::string utc_now();

}  // namespace oakink::repo
