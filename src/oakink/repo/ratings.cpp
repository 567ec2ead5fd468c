// The perceptual survey's ratings (schema migration 5) and the connection's data version.
#include <map>

#include "oakink/core/errors.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/repo/store_impl.hpp"

namespace oakink::repo {

using namespace detail;

namespace {

constexpr int kRatingsVersion = 5;

std::vector<SurveyRating> read_ratings(const Repository::Impl& impl, const std::string* interaction_id) {
  std::vector<SurveyRating> out;
  if (impl.version < kRatingsVersion) return out;
  Stmt s(impl.db,
         std::string("SELECT interaction_id, reviewer, score, rated_at FROM survey_ratings") +
             (interaction_id ? " WHERE interaction_id = ?" : "") + " ORDER BY rated_at, rowid",
         impl.where);
  if (interaction_id) s.bind(1, *interaction_id);
  while (s.step()) out.push_back({s.text(0), s.text(1), int(s.int64(2)), s.text(3)});
  return out;
}

}  // namespace

std::vector<SurveyRating> Repository::survey_ratings(const std::string& interaction_id) const {
  return read_ratings(*impl_, &interaction_id);
}

std::vector<SurveyRating> Repository::all_survey_ratings() const { return read_ratings(*impl_, nullptr); }

std::vector<RatingSummary> Repository::rating_summary() const {
  std::vector<RatingSummary> out;
  if (impl_->version < kRatingsVersion) return out;
  Stmt s(impl_->db,
         "SELECT i.provenance, COUNT(*), COUNT(DISTINCT r.interaction_id), COUNT(DISTINCT r.reviewer), AVG(r.score) "
         "FROM survey_ratings r JOIN interactions i ON i.id = r.interaction_id GROUP BY i.provenance",
         impl_->where);
  std::map<int, RatingSummary> by_kind;
  while (s.step()) {
    RatingSummary r{s.text(0), std::size_t(s.int64(1)), std::size_t(s.int64(2)), std::size_t(s.int64(3)), s.real(4)};
    by_kind[int(ink::parse_provenance(r.provenance))] = r;
  }
  for (auto& [kind, r] : by_kind) out.push_back(r);
  return out;
}

std::int64_t Repository::data_version() const { return pragma_int(impl_->db, "data_version", impl_->where); }

void Repository::add_survey_rating(const SurveyRating& rating) {
  Transaction t(*this);
  t.add_survey_rating(rating);
  t.commit();
}

void Transaction::add_survey_rating(const SurveyRating& rating) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "survey rating of interaction '" + rating.interaction_id + "'";
  if (rating.reviewer.empty()) throw InvalidInputError(what + ": no reviewer name");
  if (rating.score < 1 || rating.score > 5)
    throw InvalidInputError(what + ": the score is " + std::to_string(rating.score) + ", not 1 to 5");
  impl.require_interaction(rating.interaction_id, what);
  Stmt s(impl.db, "INSERT OR REPLACE INTO survey_ratings (interaction_id, reviewer, score, rated_at) VALUES (?, ?, ?, ?)",
         impl.where);
  s.bind(1, rating.interaction_id).bind(2, rating.reviewer).bind(3, std::int64_t(rating.score));
  s.bind(4, rating.time.empty() ? utc_now() : rating.time).run();
}

}  // namespace oakink::repo
