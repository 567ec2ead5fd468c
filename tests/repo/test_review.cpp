// The review tables: the perceptual survey's ratings (migration 5), their summary per
// provenance, the consensus rule of the votes, and the data version readers poll.
#include <gtest/gtest.h>

#include "oakink/core/errors.hpp"
#include "oakink/repo/review.hpp"
#include "oakink/repo/store.hpp"
#include "repo_testing.hpp"
#include "testing/testing.hpp"

namespace repo = oakink::repo;
namespace ink = oakink::ink;

namespace {

ink::Interaction grasp(const std::string& id, const std::string& object_id, ink::ProvenanceKind kind) {
  ink::Interaction x;
  x.id = id;
  x.object_id = object_id;
  x.provenance.kind = kind;
  if (kind == ink::ProvenanceKind::Transferred) x.provenance.source_interaction = "elsewhere";
  if (kind == ink::ProvenanceKind::Imported) x.provenance.path = "/data";
  x.hand.tsl = Eigen::Vector3d(0, 0, 0.1);
  return x;
}

}  // namespace

TEST(Review, SurveyRatingsAreOnePerReviewerAndSummarisedPerProvenance) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  r.add_object(repo_testing::box_object("b0", "box"));
  r.add_interaction(grasp("s0", "b0", ink::ProvenanceKind::Synthesised));
  r.add_interaction(grasp("s1", "b0", ink::ProvenanceKind::Synthesised));
  r.add_interaction(grasp("t0", "b0", ink::ProvenanceKind::Transferred));
  r.add_survey_rating({"s0", "ann", 4, "2026-12-24T10:00:00Z"});
  r.add_survey_rating({"s0", "bob", 2, "2026-12-24T10:01:00Z"});
  r.add_survey_rating({"s1", "ann", 5, "2026-12-24T10:02:00Z"});
  r.add_survey_rating({"t0", "ann", 1, "2026-12-24T10:03:00Z"});
  r.add_survey_rating({"t0", "ann", 3, "2026-12-24T10:04:00Z"});  // replaces ann's 1
  const auto s0 = r.survey_ratings("s0");
  ASSERT_EQ(s0.size(), 2u);
  EXPECT_EQ(s0[0].reviewer, "ann");
  EXPECT_EQ(s0[0].score, 4);
  EXPECT_EQ(s0[1].time, "2026-12-24T10:01:00Z");
  ASSERT_EQ(r.survey_ratings("t0").size(), 1u);
  EXPECT_EQ(r.survey_ratings("t0")[0].score, 3);
  EXPECT_EQ(r.all_survey_ratings().size(), 4u);

  const auto summary = r.rating_summary();
  ASSERT_EQ(summary.size(), 2u);  // only provenances with answers, in provenance order
  EXPECT_EQ(summary[0].provenance, "synthesised");
  EXPECT_EQ(summary[0].ratings, 3u);
  EXPECT_EQ(summary[0].interactions, 2u);
  EXPECT_EQ(summary[0].reviewers, 2u);
  EXPECT_DOUBLE_EQ(summary[0].mean_score, (4.0 + 2.0 + 5.0) / 3.0);
  EXPECT_EQ(summary[1].provenance, "transferred");
  EXPECT_DOUBLE_EQ(summary[1].mean_score, 3.0);

  EXPECT_THROW(r.add_survey_rating({"s0", "ann", 0, ""}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_survey_rating({"s0", "ann", 6, ""}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_survey_rating({"s0", "", 3, ""}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_survey_rating({"nope", "ann", 3, ""}), oakink::ConsistencyError);
  EXPECT_EQ(r.all_survey_ratings().size(), 4u);
}

TEST(Review, AnOlderStoreReadOnlyHasNoRatingsAndAWritableOpenAddsTheTable) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  const std::vector<repo::Migration> four(repo::schema_migrations().begin(), repo::schema_migrations().begin() + 4);
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::Create, four);
    r.add_object(repo_testing::box_object("b0", "box"));
    r.add_interaction(grasp("s0", "b0", ink::ProvenanceKind::Synthesised));
  }
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
    EXPECT_EQ(r.schema_version(), 4);
    EXPECT_TRUE(r.survey_ratings("s0").empty());
    EXPECT_TRUE(r.rating_summary().empty());
  }
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  EXPECT_EQ(r.schema_version(), 5);
  r.add_survey_rating({"s0", "ann", 5, ""});
  EXPECT_EQ(r.survey_ratings("s0").at(0).score, 5);
  EXPECT_FALSE(r.survey_ratings("s0").at(0).time.empty());
}

TEST(Review, DataVersionChangesWhenAnotherConnectionCommits) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto w = repo::Repository::open(dir, repo::OpenMode::Create);
  w.add_object(repo_testing::box_object("b0", "box"));
  w.add_interaction(grasp("s0", "b0", ink::ProvenanceKind::Synthesised));
  auto reader = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
  const auto v0 = reader.data_version();
  EXPECT_EQ(reader.data_version(), v0);  // nothing committed in between
  w.add_survey_rating({"s0", "ann", 4, ""});
  EXPECT_NE(reader.data_version(), v0);
  const auto v1 = reader.data_version();
  EXPECT_EQ(reader.data_version(), v1);
}

TEST(Review, VoteStateCountsWithoutVoting) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  r.add_object(repo_testing::box_object("b0", "box"));
  r.add_interaction(grasp("t0", "b0", ink::ProvenanceKind::Transferred));
  auto v = repo::vote_state(r, "t0", 2);
  EXPECT_EQ(v.accepts + v.rejects, 0);
  EXPECT_EQ(v.status, ink::ReviewStatus::Pending);
  repo::cast_vote(r, "t0", "ann", true, "", 2);
  v = repo::cast_vote(r, "t0", "bob", true, "", 2);
  EXPECT_EQ(v.status, ink::ReviewStatus::Accepted);
  EXPECT_EQ(repo::vote_state(r, "t0", 2).accepts, 2);
  EXPECT_EQ(repo::vote_state(r, "t0", 3).status, ink::ReviewStatus::Pending);
  EXPECT_EQ(r.load_interaction("t0").review.status, ink::ReviewStatus::Accepted);
}

TEST(Review, ListingsCanLeaveTheSettingsOut) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  r.add_object(repo_testing::box_object("b0", "box"));
  ink::Interaction t = grasp("t0", "b0", ink::ProvenanceKind::Transferred);
  t.provenance.settings = {{"refine", {{"iterations", 30}}}};
  r.add_interaction(t);
  t.category = "box";  // records come back with their object's category
  repo::InteractionQuery q;
  EXPECT_EQ(r.find_interactions(q).at(0), t);
  q.with_settings = false;
  ink::Interaction light = r.find_interactions(q).at(0);
  EXPECT_EQ(light.provenance.settings, nlohmann::json::object());
  light.provenance.settings = t.provenance.settings;
  EXPECT_EQ(light, t);  // everything else as stored
  EXPECT_EQ(r.all_review_votes().size(), 0u);
  r.add_review_vote({"t0", "ann", true, "", ""});
  EXPECT_EQ(r.all_review_votes().at(0).reviewer, "ann");
}
