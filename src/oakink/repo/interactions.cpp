// The Ink tables of the store: interactions, contacts, mapped contacts, reviews and their
// votes, handover pairs, and the repository_info keys (schema migrations 2 onwards).
#include "oakink/repo/store.hpp"

#include <sqlite3.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/repo/store_impl.hpp"

namespace oakink::repo {

using namespace detail;


// ---------------------------------------------------------------- interactions

namespace {

static_assert(std::endian::native == std::endian::little, "the stored blobs are little-endian");

constexpr std::size_t kHandParamCount = 48 + 10 + 3;

std::string doubles_blob(const double* v, std::size_t n) {
  std::string b(n * sizeof(double), '\0');
  std::memcpy(b.data(), v, b.size());
  return b;
}

std::string hand_blob(const ink::HandParams& h) {
  double v[kHandParamCount];
  for (int i = 0; i < 48; ++i) v[i] = h.pose[i];
  for (int i = 0; i < 10; ++i) v[48 + i] = h.shape[i];
  for (int i = 0; i < 3; ++i) v[58 + i] = h.tsl[i];
  return doubles_blob(v, kHandParamCount);
}

std::string pose_blob(const Eigen::Matrix4d& m) {
  double v[16];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[4 * r + c] = m(r, c);
  return doubles_blob(v, 16);
}

std::vector<double> blob_doubles(const std::string& b, std::size_t expected, const std::string& what) {
  if (b.size() != expected * sizeof(double))
    throw ConsistencyError(what + " holds " + std::to_string(b.size()) + " bytes, expected " +
                           std::to_string(expected * sizeof(double)));
  std::vector<double> v(expected);
  std::memcpy(v.data(), b.data(), b.size());
  return v;
}

constexpr const char* kInteractionColumns =
    "i.id, i.object_id, o.category, i.hand_side, i.hand_params, i.object_pose, i.intent, i.subject_id, i.grasp_id, "
    "i.provenance, i.source_interaction, i.provenance_path, i.source_sequence, i.settings, i.metrics, "
    "i.review_status, i.reviewer, i.reviewed_at, i.review_comment";

ink::Interaction read_interaction(const Stmt& s, bool with_settings = true) {
  ink::Interaction x;
  x.id = s.text(0);
  x.object_id = s.text(1);
  x.category = s.text(2);
  const std::string where = "interaction '" + x.id + "'";
  x.hand.side = s.text(3) == "left" ? ink::Side::Left : ink::Side::Right;
  const auto h = blob_doubles(s.blob(4), kHandParamCount, where + " hand_params");
  for (int i = 0; i < 48; ++i) x.hand.pose[i] = h[std::size_t(i)];
  for (int i = 0; i < 10; ++i) x.hand.shape[i] = h[std::size_t(48 + i)];
  for (int i = 0; i < 3; ++i) x.hand.tsl[i] = h[std::size_t(58 + i)];
  const auto p = blob_doubles(s.blob(5), 16, where + " object_pose");
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) x.object_pose(r, c) = p[std::size_t(4 * r + c)];
  x.intent = ink::parse_intent(s.text(6));
  x.subject_id = s.text(7);
  x.grasp_id = s.text(8);
  x.provenance.kind = ink::parse_provenance(s.text(9));
  x.provenance.source_interaction = s.text(10);
  x.provenance.path = s.text(11);
  x.provenance.source_sequence = s.text(12);
  x.provenance.settings = with_settings ? nlohmann::json::parse(s.text(13)) : nlohmann::json::object();
  if (!s.is_null(14)) x.quality = nlohmann::json::parse(s.text(14)).get<ink::QualityMetrics>();
  x.review.status = ink::parse_review_status(s.text(15));
  x.review.reviewer = s.text(16);
  x.review.time = s.text(17);
  x.review.comment = s.text(18);
  return x;
}

std::string side_name(ink::Side side) { return side == ink::Side::Left ? "left" : "right"; }

}  // namespace

std::size_t Repository::count_interactions() const { return impl_->count_rows("interactions"); }

bool Repository::contains_interaction(const std::string& id) const { return impl_->has_row("interactions", id); }

std::vector<ink::Interaction> Repository::find_interactions(const InteractionQuery& q) const {
  std::string sql = std::string("SELECT ") + kInteractionColumns + " FROM interactions i JOIN objects o ON o.id = i.object_id WHERE 1";
  std::vector<std::string> args;
  if (!q.object_id.empty()) {
    sql += " AND i.object_id = ?";
    args.push_back(q.object_id);
  }
  if (!q.category.empty()) {
    sql += " AND o.category = ?";
    args.push_back(impl_->taxonomy.at(q.category).name);
  }
  if (!q.intent.empty()) {
    sql += " AND i.intent = ?";
    args.push_back(ink::intent_name(ink::parse_intent(q.intent)));
  }
  if (!q.provenance.empty()) {
    sql += " AND i.provenance = ?";
    args.push_back(ink::provenance_name(ink::parse_provenance(q.provenance)));
  }
  sql += " ORDER BY i.rowid";
  if (q.limit > 0) sql += " LIMIT " + std::to_string(q.limit);
  Stmt s(impl_->db, sql, impl_->where);
  for (std::size_t i = 0; i < args.size(); ++i) s.bind(int(i + 1), args[i]);
  std::vector<ink::Interaction> out;
  while (s.step()) out.push_back(read_interaction(s, q.with_settings));
  return out;
}

std::optional<ink::Interaction> Repository::find_interaction(const std::string& id) const {
  Stmt s(impl_->db,
         std::string("SELECT ") + kInteractionColumns + " FROM interactions i JOIN objects o ON o.id = i.object_id WHERE i.id = ?",
         impl_->where);
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_interaction(s);
}

ink::Interaction Repository::load_interaction(const std::string& id) const {
  auto x = find_interaction(id);
  if (!x) throw ConsistencyError("unknown interaction id '" + id + "' in " + impl_->where);
  return std::move(*x);
}

std::optional<StoredContact> Repository::find_contact(const std::string& interaction_id) const {
  Stmt s(impl_->db, "SELECT method, num_points, region, contactness, computed_at FROM contacts WHERE interaction_id = ?",
         impl_->where);
  s.bind(1, interaction_id);
  if (!s.step()) return std::nullopt;
  StoredContact c;
  c.interaction_id = interaction_id;
  c.method = s.text(0);
  c.computed_at = s.text(4);
  const std::size_t n = std::size_t(s.int64(1));
  const std::string region = s.blob(2);
  if (region.size() != n)
    throw ConsistencyError("contact of '" + interaction_id + "' has " + std::to_string(region.size()) + " regions for " +
                           std::to_string(n) + " points");
  c.map.region.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.map.region[i] = int(static_cast<signed char>(region[i]));
  c.map.contactness = blob_doubles(s.blob(3), n, "contact of '" + interaction_id + "' contactness");
  return c;
}

std::vector<ink::HandoverPair> Repository::handover_pairs(const std::string& object_id) const {
  std::string sql = "SELECT give_id, receive_id FROM handover_pairs";
  if (!object_id.empty()) sql += " WHERE object_id = ?";
  sql += " ORDER BY rowid";
  Stmt s(impl_->db, sql, impl_->where);
  if (!object_id.empty()) s.bind(1, object_id);
  std::vector<ink::HandoverPair> out;
  while (s.step()) out.push_back({s.text(0), s.text(1)});
  return out;
}

std::string Repository::add_interaction(const ink::Interaction& interaction) {
  Transaction t(*this);
  std::string id = t.add_interaction(interaction);
  t.commit();
  return id;
}

void Repository::store_contact(const std::string& interaction_id, const ink::ContactMap& map, const std::string& method) {
  Transaction t(*this);
  t.store_contact(interaction_id, map, method);
  t.commit();
}

void Repository::add_handover_pair(const ink::HandoverPair& pair) {
  Transaction t(*this);
  t.add_handover_pair(pair);
  t.commit();
}

void Repository::set_quality(const std::string& interaction_id, const ink::QualityMetrics& quality) {
  Transaction t(*this);
  t.set_quality(interaction_id, quality);
  t.commit();
}

void Repository::set_review(const std::string& interaction_id, const ink::Review& review) {
  Transaction t(*this);
  t.set_review(interaction_id, review);
  t.commit();
}

void Repository::store_mapped_contact(const std::string& interaction_id, const MappedContact& contact) {
  Transaction t(*this);
  t.store_mapped_contact(interaction_id, contact);
  t.commit();
}

void Repository::add_review_vote(const ReviewVote& vote) {
  Transaction t(*this);
  t.add_review_vote(vote);
  t.commit();
}

void Repository::set_info(const std::string& key, const std::string& value) {
  Transaction t(*this);
  t.set_info(key, value);
  t.commit();
}

std::optional<MappedContact> Repository::find_mapped_contact(const std::string& interaction_id) const {
  Stmt s(impl_->db, "SELECT method, num_points, points, region, contactness FROM mapped_contacts WHERE interaction_id = ?",
         impl_->where);
  s.bind(1, interaction_id);
  if (!s.step()) return std::nullopt;
  MappedContact c;
  c.interaction_id = interaction_id;
  c.method = s.text(0);
  const std::size_t n = std::size_t(s.int64(1));
  const std::string what = "mapped contact of '" + interaction_id + "'";
  const auto pts = blob_doubles(s.blob(2), 3 * n, what + " points");
  c.points.resize(Eigen::Index(n), 3);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c.points(Eigen::Index(i), k) = pts[3 * i + std::size_t(k)];
  const std::string region = s.blob(3);
  if (region.size() != n) throw ConsistencyError(what + " has " + std::to_string(region.size()) + " regions for " +
                                                 std::to_string(n) + " points");
  c.region.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.region[i] = int(static_cast<signed char>(region[i]));
  c.contactness = blob_doubles(s.blob(4), n, what + " contactness");
  return c;
}

std::vector<ReviewVote> Repository::review_votes(const std::string& interaction_id) const {
  Stmt s(impl_->db,
         "SELECT reviewer, accept, comment, voted_at FROM review_votes WHERE interaction_id = ? ORDER BY voted_at, rowid",
         impl_->where);
  s.bind(1, interaction_id);
  std::vector<ReviewVote> out;
  while (s.step()) out.push_back({interaction_id, s.text(0), s.int64(1) != 0, s.text(2), s.text(3)});
  return out;
}

std::vector<ReviewVote> Repository::all_review_votes() const {
  Stmt s(impl_->db, "SELECT interaction_id, reviewer, accept, comment, voted_at FROM review_votes ORDER BY voted_at, rowid",
         impl_->where);
  std::vector<ReviewVote> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.int64(2) != 0, s.text(3), s.text(4)});
  return out;
}

std::optional<std::string> Repository::info(const std::string& key) const {
  Stmt s(impl_->db, "SELECT value FROM repository_info WHERE key = ?", impl_->where);
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

std::vector<std::pair<std::string, std::string>> Repository::info_with_prefix(const std::string& prefix) const {
  Stmt s(impl_->db, "SELECT key, value FROM repository_info WHERE substr(key, 1, ?) = ? ORDER BY key", impl_->where);
  s.bind(1, std::int64_t(prefix.size())).bind(2, prefix);
  std::vector<std::pair<std::string, std::string>> out;
  while (s.step()) out.emplace_back(s.text(0), s.text(1));
  return out;
}

std::string Transaction::add_interaction(const ink::Interaction& x) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  ink::validate(x);
  const std::string what = "interaction '" + x.id + "'";
  {
    const int k = int(x.intent);
    if (k < int(ink::Intent::Use) || k > int(ink::Intent::Receive))
      throw InvalidInputError(what + " has an invalid intent (" + std::to_string(k) + ")");
  }
  if (x.hand.side != ink::Side::Left && x.hand.side != ink::Side::Right)
    throw InvalidInputError(what + " has an invalid hand side");
  std::string category;
  {
    Stmt s(impl.db, "SELECT category FROM objects WHERE id = ?", impl.where);
    s.bind(1, x.object_id);
    if (!s.step())
      throw ConsistencyError(what + " is on object '" + x.object_id + "', which is not in " + impl.where +
                             "; add the object first");
    category = s.text(0);
  }
  if (!x.category.empty()) {
    const oak::Category* c = kb_->taxonomy().find(x.category);
    if (!c || c->name != category)
      throw ConsistencyError(what + " names category '" + x.category + "' but object '" + x.object_id + "' is a '" +
                             category + "'");
  }
  if (impl.has_row("interactions", x.id)) throw ConsistencyError(what + " already exists in " + impl.where);
  if (x.provenance.kind == ink::ProvenanceKind::Transferred && x.provenance.source_interaction == x.id)
    throw InvalidInputError(what + " names itself as its transfer source");
  Stmt s(impl.db,
         "INSERT INTO interactions (id, object_id, hand_side, hand_params, object_pose, intent, subject_id, grasp_id, "
         "provenance, source_interaction, provenance_path, source_sequence, settings, metrics, review_status, reviewer, "
         "reviewed_at, review_comment, user, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
         impl.where);
  const std::string hb = hand_blob(x.hand), pb = pose_blob(x.object_pose);
  s.bind(1, x.id).bind(2, x.object_id).bind(3, side_name(x.hand.side)).bind_blob(4, hb.data(), hb.size());
  s.bind_blob(5, pb.data(), pb.size()).bind(6, ink::intent_name(x.intent)).bind(7, x.subject_id).bind(8, x.grasp_id);
  s.bind(9, ink::provenance_name(x.provenance.kind)).bind(10, x.provenance.source_interaction).bind(11, x.provenance.path);
  s.bind(12, x.provenance.source_sequence);
  s.bind(13, (x.provenance.settings.is_null() ? nlohmann::json::object() : x.provenance.settings).dump());
  if (x.quality)
    s.bind(14, nlohmann::json(*x.quality).dump());
  else
    s.bind_null(14);
  s.bind(15, ink::review_status_name(x.review.status)).bind(16, x.review.reviewer).bind(17, x.review.time);
  s.bind(18, x.review.comment).bind(19, user_).bind(20, utc_now());
  s.run();
  ++interactions_added_;
  return x.id;
}

void Transaction::store_contact(const std::string& interaction_id, const ink::ContactMap& map, const std::string& method) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "contact of interaction '" + interaction_id + "'";
  if (method != "paper" && method != "tink")
    throw InvalidInputError(what + ": unknown method '" + method + "' (paper or tink)");
  std::int64_t num_vertices = 0;
  {
    Stmt s(impl.db, "SELECT o.num_vertices FROM interactions i JOIN objects o ON o.id = i.object_id WHERE i.id = ?", impl.where);
    s.bind(1, interaction_id);
    if (!s.step()) throw ConsistencyError(what + ": no such interaction in " + impl.where);
    num_vertices = s.int64(0);
  }
  const std::size_t n = map.region.size();
  if (map.contactness.size() != n)
    throw InvalidInputError(what + ": " + std::to_string(n) + " regions but " + std::to_string(map.contactness.size()) +
                            " contactness values");
  if (std::int64_t(n) != num_vertices)
    throw InvalidInputError(what + ": " + std::to_string(n) + " points, but the object has " + std::to_string(num_vertices) +
                            " vertices");
  std::string region(n, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    const int r = map.region[i];
    const double c = map.contactness[i];
    if (r < -1 || r >= hand::kNumRegions)
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has region " + std::to_string(r) + " (valid: -1..16)");
    if (!(c >= 0 && c <= 1) || (r == -1 && c != 0))
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has contactness " + std::to_string(c) +
                              " (valid: [0, 1], 0 where no region)");
    region[i] = char(static_cast<signed char>(r));
  }
  const std::string cb = doubles_blob(map.contactness.data(), n);
  Stmt s(impl.db,
         "INSERT OR REPLACE INTO contacts (interaction_id, method, num_points, region, contactness, computed_at) "
         "VALUES (?, ?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, interaction_id).bind(2, method).bind(3, std::int64_t(n)).bind_blob(4, region.data(), region.size());
  s.bind_blob(5, cb.data(), cb.size()).bind(6, utc_now()).run();
}

void Transaction::set_quality(const std::string& interaction_id, const ink::QualityMetrics& quality) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "metrics of interaction '" + interaction_id + "'";
  for (const ink::Metric& m : quality.values) {
    if (m.name.empty()) throw InvalidInputError(what + ": a metric without a name");
    if (!std::isfinite(m.value))
      throw InvalidInputError(what + ": '" + m.name + "' is not a finite number (leave it out instead)");
  }
  impl.require_interaction(interaction_id, what);
  Stmt s(impl.db, "UPDATE interactions SET metrics = ? WHERE id = ?", impl.where);
  s.bind(1, nlohmann::json(quality).dump()).bind(2, interaction_id).run();
}

void Transaction::set_review(const std::string& interaction_id, const ink::Review& review) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "review of interaction '" + interaction_id + "'";
  impl.require_interaction(interaction_id, what);
  Stmt s(impl.db,
         "UPDATE interactions SET review_status = ?, reviewer = ?, reviewed_at = ?, review_comment = ? WHERE id = ?",
         impl.where);
  const std::string time = review.time.empty() && review.status != ink::ReviewStatus::Pending ? utc_now() : review.time;
  s.bind(1, ink::review_status_name(review.status)).bind(2, review.reviewer).bind(3, time).bind(4, review.comment);
  s.bind(5, interaction_id).run();
}

void Transaction::store_mapped_contact(const std::string& interaction_id, const MappedContact& contact) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "mapped contact of interaction '" + interaction_id + "'";
  const std::size_t n = contact.region.size();
  if (contact.contactness.size() != n || std::size_t(contact.points.rows()) != n)
    throw InvalidInputError(what + ": " + std::to_string(contact.points.rows()) + " points, " + std::to_string(n) +
                            " regions and " + std::to_string(contact.contactness.size()) + " contactness values");
  if (contact.method.empty()) throw InvalidInputError(what + ": no mapping method named");
  std::string region(n, '\0');
  std::vector<double> pts(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const int r = contact.region[i];
    const double c = contact.contactness[i];
    if (r < 0 || r >= hand::kNumRegions)
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has region " + std::to_string(r) + " (valid: 0..16)");
    if (!(c >= 0 && c <= 1))
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has contactness " + std::to_string(c) +
                              " (valid: [0, 1])");
    for (int k = 0; k < 3; ++k) {
      pts[3 * i + std::size_t(k)] = contact.points(Eigen::Index(i), k);
      if (!std::isfinite(pts[3 * i + std::size_t(k)]))
        throw InvalidInputError(what + ": point " + std::to_string(i) + " is not finite");
    }
    region[i] = char(static_cast<signed char>(r));
  }
  impl.require_interaction(interaction_id, what);
  const std::string pb = doubles_blob(pts.data(), pts.size());
  const std::string cb = doubles_blob(contact.contactness.data(), n);
  Stmt s(impl.db,
         "INSERT OR REPLACE INTO mapped_contacts (interaction_id, method, num_points, points, region, contactness, "
         "computed_at) VALUES (?, ?, ?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, interaction_id).bind(2, contact.method).bind(3, std::int64_t(n)).bind_blob(4, pb.data(), pb.size());
  s.bind_blob(5, region.data(), region.size()).bind_blob(6, cb.data(), cb.size()).bind(7, utc_now()).run();
}

void Transaction::add_review_vote(const ReviewVote& vote) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "review vote on interaction '" + vote.interaction_id + "'";
  if (vote.reviewer.empty()) throw InvalidInputError(what + ": no reviewer name (--reviewer or $OAKINK_USER)");
  impl.require_interaction(vote.interaction_id, what);
  Stmt s(impl.db,
         "INSERT OR REPLACE INTO review_votes (interaction_id, reviewer, accept, comment, voted_at) VALUES (?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, vote.interaction_id).bind(2, vote.reviewer).bind(3, vote.accept ? 1 : 0).bind(4, vote.comment);
  s.bind(5, vote.time.empty() ? utc_now() : vote.time).run();
}

void Transaction::set_info(const std::string& key, const std::string& value) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  if (key.empty() || key.rfind("migration.", 0) == 0 || key == "application" || key == "format" ||
      key == "created_at" || key == "created_by")
    throw InvalidInputError("repository info key '" + key + "' is reserved for the store");
  Stmt s(impl.db, "INSERT OR REPLACE INTO repository_info (key, value) VALUES (?, ?)", impl.where);
  s.bind(1, key).bind(2, value).run();
}

void Transaction::add_handover_pair(const ink::HandoverPair& pair) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "handover pair ('" + pair.giver + "', '" + pair.receiver + "')";
  auto lookup = [&](const std::string& id, const char* role) {
    Stmt s(impl.db, "SELECT intent, object_id FROM interactions WHERE id = ?", impl.where);
    s.bind(1, id);
    if (!s.step()) throw ConsistencyError(what + ": the " + role + " '" + id + "' is not in " + impl.where);
    return std::pair<std::string, std::string>(s.text(0), s.text(1));
  };
  const auto [give_intent, give_object] = lookup(pair.giver, "giver");
  const auto [recv_intent, recv_object] = lookup(pair.receiver, "receiver");
  if (give_intent != ink::intent_name(ink::Intent::HandOut))
    throw InvalidInputError(what + ": the giver's intent is '" + give_intent + "', not 'hand-out'");
  if (recv_intent != ink::intent_name(ink::Intent::Receive))
    throw InvalidInputError(what + ": the receiver's intent is '" + recv_intent + "', not 'receive'");
  if (give_object != recv_object)
    throw InvalidInputError(what + ": the giver is on object '" + give_object + "' but the receiver on '" + recv_object + "'");
  {
    Stmt s(impl.db, "SELECT give_id, receive_id FROM handover_pairs WHERE give_id IN (?, ?) OR receive_id IN (?, ?)", impl.where);
    s.bind(1, pair.giver).bind(2, pair.receiver).bind(3, pair.giver).bind(4, pair.receiver);
    if (s.step())
      throw ConsistencyError(what + ": already paired (stored pair '" + s.text(0) + "' -> '" + s.text(1) + "')");
  }
  Stmt s(impl.db, "INSERT INTO handover_pairs (give_id, receive_id, object_id, created_at) VALUES (?, ?, ?, ?)", impl.where);
  s.bind(1, pair.giver).bind(2, pair.receiver).bind(3, give_object).bind(4, utc_now()).run();
}

}  // namespace oakink::repo
