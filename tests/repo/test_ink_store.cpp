// The Ink tables of the repository store: migration of an Oak-only store, interaction round
// trips, refusals that leave the store byte-for-byte unchanged, queries, contacts, handover
// pairs, and the import of the released OakInk-Shape layout onto stored objects.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "oakink/core/errors.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"
#include "repo_testing.hpp"
#include "testing/testing.hpp"

namespace oak = oakink::oak;
namespace repo = oakink::repo;
namespace ink = oakink::ink;
using repo_testing::snapshot;

namespace {

oak::Object box(const std::string& id, const std::string& category = "box") {
  return repo_testing::box_object(id, category);
}

ink::Interaction grasp(const std::string& id, const std::string& object_id, ink::Intent intent = ink::Intent::Hold) {
  ink::Interaction x;
  x.id = id;
  x.object_id = object_id;
  x.intent = intent;
  x.subject_id = "0003";
  for (int i = 0; i < 48; ++i) x.hand.pose[i] = 0.01 * (i - 24);
  for (int i = 0; i < 10; ++i) x.hand.shape[i] = 0.1 * i - 0.3;
  x.hand.tsl = Eigen::Vector3d(0.01, -0.02, 0.3);
  return x;
}

// A repository with boxes "b0" (box) and "m0" (mug).
repo::Repository make_repo(const std::string& dir) {
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  r.add_object(box("b0"));
  r.add_object(box("m0", "mug"));
  return r;
}

}  // namespace

TEST(InkStore, MigratesAnOakOnlyStoreKeepingItsObjects) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  const std::vector<repo::Migration> oak_only = {repo::schema_migrations().at(0)};
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::Create, oak_only);
    r.add_object(box("b0"));
    EXPECT_EQ(r.schema_version(), 1);
  }
  // A read-only open of the old store does not migrate, and has no Ink tables to read.
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
    EXPECT_EQ(r.schema_version(), 1);
    EXPECT_THROW(r.count_interactions(), oakink::IOError);
  }
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  EXPECT_EQ(r.schema_version(), repo::latest_schema_version());
  EXPECT_EQ(repo::latest_schema_version(), int(repo::schema_migrations().size()));
  EXPECT_GE(repo::latest_schema_version(), 3);
  EXPECT_EQ(r.count_objects(), 1u);
  const oak::Object o = r.load_object("b0");
  EXPECT_EQ(o.num_vertices, 8);
  ASSERT_EQ(o.parts.size(), 2u);
  EXPECT_EQ(o.parts[1].phrases, std::vector<std::string>{"cover sth"});
  EXPECT_EQ(r.count_interactions(), 0u);
  r.add_interaction(grasp("g0", "b0"));
  EXPECT_EQ(r.count_interactions(), 1u);
}

// Migration 4 rebuilds the interactions table (the provenance 'generated'): every row and
// everything that references one (contacts, handover pairs, mapped contacts, votes) survives,
// foreign keys are enforced again afterwards, and a generated interaction stores.
TEST(InkStore, MigrationFourRebuildsInteractionsKeepingWhatReferencesThem) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  const std::vector<repo::Migration> three(repo::schema_migrations().begin(), repo::schema_migrations().begin() + 3);
  ink::Interaction generated = grasp("gen/m0/0", "m0");
  generated.provenance.kind = ink::ProvenanceKind::Generated;
  generated.provenance.settings = {{"model", "/models/all-graspgen"}, {"task", "graspgen"}, {"seed", 3}, {"sample", 0}};
  ink::ContactMap map;
  map.region = {-1, 0, 3, 16, -1, -1, 5, 5};
  map.contactness = {0, 0.5, 1.0 / 3.0, 1, 0, 0, 0.25, 0.125};
  repo::MappedContact mc;
  mc.method = "icp+nn";
  mc.points = oakink::geom::MatX3d::Constant(1, 3, 0.01);
  mc.region = {3};
  mc.contactness = {0.5};
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::Create, three);
    r.add_object(box("b0"));
    r.add_object(box("m0", "mug"));
    ASSERT_EQ(r.schema_version(), 3);
    r.add_interaction(grasp("give", "m0", ink::Intent::HandOut));
    r.add_interaction(grasp("recv", "m0", ink::Intent::Receive));
    r.add_interaction(grasp("g0", "b0"));
    r.add_handover_pair({"give", "recv"});
    r.store_contact("g0", map, "tink");
    r.store_mapped_contact("g0", mc);
    r.add_review_vote({"g0", "ann", true, "", "2026-12-15T10:00:00Z"});
    EXPECT_THROW(r.add_interaction(generated), oakink::ConsistencyError);  // version 3's CHECK
  }
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  EXPECT_EQ(r.schema_version(), repo::latest_schema_version());
  EXPECT_EQ(r.count_interactions(), 3u);
  EXPECT_EQ(r.load_interaction("g0"), [&] {
    ink::Interaction g = grasp("g0", "b0");
    g.category = "box";
    return g;
  }());
  EXPECT_EQ(r.handover_pairs(), (std::vector<ink::HandoverPair>{{"give", "recv"}}));
  ASSERT_TRUE(r.find_contact("g0").has_value());
  EXPECT_EQ(r.find_contact("g0")->map.region, map.region);
  ASSERT_TRUE(r.find_mapped_contact("g0").has_value());
  EXPECT_EQ(r.review_votes("g0").size(), 1u);
  // Foreign keys hold again: a contact or a pair of an unknown interaction is refused.
  EXPECT_THROW(r.store_contact("nope", map), oakink::ConsistencyError);
  EXPECT_THROW(r.add_handover_pair({"give", "absent"}), oakink::ConsistencyError);
  r.add_interaction(generated);
  generated.category = "mug";
  EXPECT_EQ(r.load_interaction("gen/m0/0"), generated);
  repo::InteractionQuery q;
  q.provenance = "generated";
  EXPECT_EQ(r.find_interactions(q).size(), 1u);
  // A generated interaction names its model and seed.
  ink::Interaction bare = grasp("gen/m0/1", "m0");
  bare.provenance.kind = ink::ProvenanceKind::Generated;
  EXPECT_THROW(r.add_interaction(bare), oakink::InvalidInputError);
}

TEST(InkStore, RoundTripsEveryField) {
  auto r = make_repo(oakink::testing::temp_dir() + "/repo");
  ink::Interaction x = grasp("mug/m0/g1", "m0", ink::Intent::Use);
  x.category = "mug";
  x.grasp_id = "g1";
  x.hand.side = ink::Side::Left;
  x.hand.pose[7] = 1.0 / 3.0;  // not representable in float32: the blob keeps doubles
  const double c = std::cos(0.3), s = std::sin(0.3);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  x.set_object_pose(R, Eigen::Vector3d(0.1, 0.2, -0.3));
  x.provenance.kind = ink::ProvenanceKind::Transferred;
  x.provenance.source_interaction = "mug/A16013/0ab3c5f6d1";
  x.provenance.settings = {{"iterations", 200}, {"lr", 0.01}};
  x.provenance.source_sequence = "pass1/A16013_0001_0002/2021-10-09-15-20-32";
  x.quality = ink::QualityMetrics{};
  x.quality->set("penetration_depth", 0.11, "cm");
  x.quality->computed_at = "2026-12-15T11:20:00Z";
  x.review = {ink::ReviewStatus::Accepted, "ana", "2026-12-15T12:00:00Z", "good"};
  r.add_interaction(x);
  EXPECT_EQ(r.load_interaction(x.id), x);
  // An empty category comes back as the object's.
  ink::Interaction y = grasp("b0/g2", "b0");
  r.add_interaction(y);
  y.category = "box";
  EXPECT_EQ(r.load_interaction("b0/g2"), y);
  EXPECT_FALSE(r.load_interaction("b0/g2").quality.has_value());
  EXPECT_FALSE(r.find_interaction("nope").has_value());
  EXPECT_THROW(r.load_interaction("nope"), oakink::ConsistencyError);
}

TEST(InkStore, RefusedInteractionsLeaveTheStoreUnchanged) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  { make_repo(dir).add_interaction(grasp("g0", "b0")); }
  const auto before = snapshot(dir);
  auto expect_refused = [&](const ink::Interaction& x, const std::string& words, bool consistency) {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    try {
      r.add_interaction(x);
      ADD_FAILURE() << "accepted: " << words;
    } catch (const oakink::ConsistencyError& e) {
      EXPECT_TRUE(consistency) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    } catch (const oakink::InvalidInputError& e) {
      EXPECT_FALSE(consistency) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_refused(grasp("g1", "absent"), "object 'absent', which is not in", true);
  expect_refused(grasp("g0", "b0"), "'g0' already exists", true);
  ink::Interaction wrong_category = grasp("g2", "b0");
  wrong_category.category = "mug";
  expect_refused(wrong_category, "object 'b0' is a 'box'", true);
  ink::Interaction nan = grasp("g3", "b0");
  nan.hand.shape[4] = std::numeric_limits<double>::quiet_NaN();
  expect_refused(nan, "g3", false);
  ink::Interaction bad_intent = grasp("g4", "b0");
  bad_intent.intent = static_cast<ink::Intent>(9);
  expect_refused(bad_intent, "invalid intent", false);
  ink::Interaction transferred = grasp("g5", "b0");
  transferred.provenance.kind = ink::ProvenanceKind::Transferred;  // no source named
  expect_refused(transferred, "g5", false);
  // A transaction whose second addition fails keeps nothing of the first.
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    repo::Transaction t(r);
    t.add_interaction(grasp("g6", "b0"));
    EXPECT_EQ(t.interactions_added(), 1u);
    EXPECT_THROW(t.add_interaction(grasp("g7", "absent")), oakink::ConsistencyError);
  }
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
    EXPECT_EQ(r.count_interactions(), 1u);
    EXPECT_FALSE(r.contains_interaction("g6"));
  }
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
}

TEST(InkStore, AnswersQueriesByObjectCategoryIntentAndProvenance) {
  auto r = make_repo(oakink::testing::temp_dir() + "/repo");
  r.add_object(box("m1", "mug"));
  repo::Transaction t(r);
  t.add_interaction(grasp("a", "b0", ink::Intent::Use));
  t.add_interaction(grasp("b", "m0", ink::Intent::Hold));
  t.add_interaction(grasp("c", "m1", ink::Intent::Use));
  ink::Interaction d = grasp("d", "m1", ink::Intent::Receive);
  d.provenance.kind = ink::ProvenanceKind::Transferred;
  d.provenance.source_interaction = "c";
  t.add_interaction(d);
  t.commit();
  auto ids = [&](const repo::InteractionQuery& q) {
    std::vector<std::string> out;
    for (const auto& x : r.find_interactions(q)) out.push_back(x.id);
    return out;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(ids({}), (V{"a", "b", "c", "d"}));
  EXPECT_EQ(ids(repo::InteractionQuery{"m1", "", "", "", 0}), (V{"c", "d"}));
  EXPECT_EQ(ids(repo::InteractionQuery{"", "mug", "", "", 0}), (V{"b", "c", "d"}));
  EXPECT_EQ(ids(repo::InteractionQuery{"", "", "use", "", 0}), (V{"a", "c"}));
  EXPECT_EQ(ids(repo::InteractionQuery{"", "mug", "use", "", 0}), (V{"c"}));
  EXPECT_EQ(ids(repo::InteractionQuery{"", "", "", "transferred", 0}), (V{"d"}));
  EXPECT_EQ(ids(repo::InteractionQuery{"", "", "handout", "", 0}), V{});
  EXPECT_EQ(ids(repo::InteractionQuery{"", "", "", "", 2}), (V{"a", "b"}));
  EXPECT_THROW(r.find_interactions(repo::InteractionQuery{"", "", "grab", "", 0}), oakink::InvalidInputError);
  EXPECT_THROW(r.find_interactions(repo::InteractionQuery{"", "", "", "invented", 0}), oakink::InvalidInputError);
  EXPECT_THROW(r.find_interactions(repo::InteractionQuery{"", "spaceship", "", "", 0}), oakink::ConsistencyError);
}

TEST(InkStore, StoresValidatedContacts) {
  auto r = make_repo(oakink::testing::temp_dir() + "/repo");
  r.add_interaction(grasp("g", "b0"));
  ink::ContactMap map;
  map.region = {-1, 0, 3, 16, -1, -1, 5, 5};
  map.contactness = {0, 0.5, 1.0 / 3.0, 1, 0, 0, 0.25, 0.125};
  EXPECT_FALSE(r.find_contact("g").has_value());
  r.store_contact("g", map, "tink");
  auto got = r.find_contact("g");
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->method, "tink");
  EXPECT_EQ(got->map.region, map.region);
  EXPECT_EQ(got->map.contactness, map.contactness);
  EXPECT_EQ(got->map.num_in_contact(), 5);
  EXPECT_EQ(got->map.region_counts()[5], 2);
  // Replacing keeps one row.
  map.region[0] = 1;
  map.contactness[0] = 0.75;
  r.store_contact("g", map);
  EXPECT_EQ(r.find_contact("g")->map.region[0], 1);
  EXPECT_EQ(r.find_contact("g")->method, "paper");

  auto bad = map;
  bad.region.pop_back();
  EXPECT_THROW(r.store_contact("g", bad), oakink::InvalidInputError);  // 7 regions, 8 values
  bad = map;
  bad.region.push_back(-1);
  bad.contactness.push_back(0);
  EXPECT_THROW(r.store_contact("g", bad), oakink::InvalidInputError);  // 9 points, 8 vertices
  bad = map;
  bad.region[2] = 17;
  EXPECT_THROW(r.store_contact("g", bad), oakink::InvalidInputError);
  bad = map;
  bad.contactness[4] = 0.5;  // region -1 with contactness
  EXPECT_THROW(r.store_contact("g", bad), oakink::InvalidInputError);
  bad = map;
  bad.contactness[1] = 1.5;
  EXPECT_THROW(r.store_contact("g", bad), oakink::InvalidInputError);
  EXPECT_THROW(r.store_contact("g", map, "guess"), oakink::InvalidInputError);
  EXPECT_THROW(r.store_contact("nope", map), oakink::ConsistencyError);
  EXPECT_EQ(r.find_contact("g")->map.region, map.region);
}

TEST(InkStore, PairsHandoversOnTheSameObject) {
  auto r = make_repo(oakink::testing::temp_dir() + "/repo");
  repo::Transaction t(r);
  t.add_interaction(grasp("give", "m0", ink::Intent::HandOut));
  t.add_interaction(grasp("recv", "m0", ink::Intent::Receive));
  t.add_interaction(grasp("recv-b0", "b0", ink::Intent::Receive));
  t.add_interaction(grasp("hold", "m0", ink::Intent::Hold));
  t.add_interaction(grasp("give2", "m0", ink::Intent::HandOut));
  t.commit();
  EXPECT_THROW(r.add_handover_pair({"hold", "recv"}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_handover_pair({"give", "hold"}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_handover_pair({"recv", "give"}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_handover_pair({"give", "recv-b0"}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_handover_pair({"give", "absent"}), oakink::ConsistencyError);
  EXPECT_TRUE(r.handover_pairs().empty());
  r.add_handover_pair({"give", "recv"});
  EXPECT_THROW(r.add_handover_pair({"give2", "recv"}), oakink::ConsistencyError);  // receiver already paired
  EXPECT_EQ(r.handover_pairs(), (std::vector<ink::HandoverPair>{{"give", "recv"}}));
  EXPECT_EQ(r.handover_pairs("m0").size(), 1u);
  EXPECT_TRUE(r.handover_pairs("b0").empty());
}

TEST(InkStore, ImportsOakInkShapeOntoStoredObjects) {
  const std::string fixture = oakink::testing::source_dir() + "/tests/ink/fixtures/oakink_shape_v2";
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  r.add_object(box("A16013", "mug"));
  r.add_object(box("S10001", "mug"));
  // The fixture: 8 grasps; 4 on A16013 and 2 on S10001 (transferred), 1 each on C50001 and
  // S10002, which the store lacks; one handover (2b3c4d5e6f gives, 3c4d5e6f7a receives).
  const repo::InkImportReport rep = repo::import_oakink_shape(r, fixture);
  EXPECT_EQ(rep.read, 8u);
  EXPECT_EQ(rep.added, 6u);
  EXPECT_EQ(rep.handover_pairs, 1u);
  EXPECT_EQ(rep.skipped_objects, (std::map<std::string, std::size_t>{{"C50001", 1}, {"S10002", 1}}));
  EXPECT_NE(rep.summary().find("C50001 (1), S10002 (1)"), std::string::npos) << rep.summary();
  EXPECT_EQ(r.count_interactions(), 6u);
  EXPECT_EQ(r.find_interactions(repo::InteractionQuery{"S10001", "", "", "", 0}).size(), 2u);
  EXPECT_EQ(r.find_interactions(repo::InteractionQuery{"", "", "", "transferred", 0}).size(), 2u);
  EXPECT_EQ(r.handover_pairs(), (std::vector<ink::HandoverPair>{{"mug/A16013/2b3c4d5e6f", "mug/A16013/3c4d5e6f7a"}}));
  const ink::Interaction t = r.load_interaction("mug/A16013/0ab3c5f6d1/S10001");
  EXPECT_EQ(t.provenance.source_interaction, "mug/A16013/0ab3c5f6d1");
  EXPECT_EQ(t.intent, ink::Intent::Use);
  // Again: nothing new.
  const repo::InkImportReport again = repo::import_oakink_shape(r, fixture);
  EXPECT_EQ(again.added, 0u);
  EXPECT_EQ(again.already_stored, 6u);
  EXPECT_EQ(r.count_interactions(), 6u);
}

TEST(InkStore, ImportRefusingOneGraspWritesNothing) {
  const std::string fixture = oakink::testing::source_dir() + "/tests/ink/fixtures/oakink_shape_v2";
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::Create);
    r.add_object(box("A16013", "mug"));
    r.add_object(box("C50001", "box"));  // the fixture's folder says pen
  }
  const auto before = snapshot(dir);
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    try {
      repo::import_oakink_shape(r, fixture);
      ADD_FAILURE() << "a category mismatch was accepted";
    } catch (const oakink::ConsistencyError& e) {
      EXPECT_NE(std::string(e.what()).find("'pen/C50001/4d5e6f7a8b' names category 'pen'"), std::string::npos) << e.what();
    }
    EXPECT_EQ(r.count_interactions(), 0u);
    EXPECT_THROW(repo::import_oakink_shape(r, dir + "/no-such-folder"), oakink::IOError);
  }
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
}

TEST(InkStore, UpdatesQualityAndReviewOfStoredInteractions) {
  auto r = make_repo(oakink::testing::temp_dir() + "/repo");
  r.add_interaction(grasp("g0", "b0"));
  ink::QualityMetrics q;
  q.set("penetration_depth", 0.25, "cm");
  q.set("sim_displacement", 1.5, "cm");
  q.computed_at = "2026-12-15T12:00:00Z";
  q.method = "test";
  r.set_quality("g0", q);
  EXPECT_EQ(r.load_interaction("g0").quality, q);
  q.set("penetration_depth", 0.5, "cm");
  r.set_quality("g0", q);  // replaces
  EXPECT_DOUBLE_EQ(r.load_interaction("g0").quality->find("penetration_depth")->value, 0.5);
  ink::QualityMetrics bad;
  bad.set("sim_displacement", std::nan(""), "cm");
  EXPECT_THROW(r.set_quality("g0", bad), oakink::InvalidInputError);
  EXPECT_THROW(r.set_quality("nope", q), oakink::ConsistencyError);

  ink::Review review{ink::ReviewStatus::Rejected, "oakink-filter", "", "penetrates 7 mm"};
  r.set_review("g0", review);
  const ink::Interaction x = r.load_interaction("g0");
  EXPECT_EQ(x.review.status, ink::ReviewStatus::Rejected);
  EXPECT_EQ(x.review.reviewer, "oakink-filter");
  EXPECT_EQ(x.review.comment, "penetrates 7 mm");
  EXPECT_FALSE(x.review.time.empty());  // stamped by the store
  EXPECT_THROW(r.set_review("nope", review), oakink::ConsistencyError);
}

TEST(InkStore, StoresMappedContactsVotesAndInfo) {
  auto r = make_repo(oakink::testing::temp_dir() + "/repo");
  r.add_interaction(grasp("g0", "b0"));
  repo::MappedContact c;
  c.method = "icp+nn";
  c.points.resize(2, 3);
  c.points << 0.01, 0.02, 0.03, -0.01, 1.0 / 3.0, 0.0;
  c.region = {3, 16};
  c.contactness = {0.5, 1.0};
  r.store_mapped_contact("g0", c);
  const auto back = r.find_mapped_contact("g0");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->method, "icp+nn");
  EXPECT_EQ(back->points, c.points);
  EXPECT_EQ(back->region, c.region);
  EXPECT_EQ(back->contactness, c.contactness);
  EXPECT_FALSE(r.find_mapped_contact("missing").has_value());
  repo::MappedContact bad = c;
  bad.region[1] = 17;
  EXPECT_THROW(r.store_mapped_contact("g0", bad), oakink::InvalidInputError);
  bad = c;
  bad.contactness.pop_back();
  EXPECT_THROW(r.store_mapped_contact("g0", bad), oakink::InvalidInputError);

  r.add_review_vote({"g0", "ann", true, "", "2026-12-15T10:00:00Z"});
  r.add_review_vote({"g0", "bob", false, "thumb inside", "2026-12-15T10:01:00Z"});
  r.add_review_vote({"g0", "ann", false, "changed my mind", "2026-12-15T10:02:00Z"});  // replaces ann's
  const auto votes = r.review_votes("g0");
  ASSERT_EQ(votes.size(), 2u);
  EXPECT_EQ(votes[0].reviewer, "bob");
  EXPECT_EQ(votes[1].reviewer, "ann");
  EXPECT_FALSE(votes[1].accept);
  EXPECT_EQ(votes[1].comment, "changed my mind");
  EXPECT_THROW(r.add_review_vote({"g0", "", true, "", ""}), oakink::InvalidInputError);
  EXPECT_THROW(r.add_review_vote({"nope", "ann", true, "", ""}), oakink::ConsistencyError);

  r.set_info("build.stage.oak", "{\"objects\": 4}");
  r.set_info("build.stage.ink", "{}");
  r.set_info("tink.model.mug", "{}");
  EXPECT_EQ(r.info("build.stage.oak").value(), "{\"objects\": 4}");
  EXPECT_FALSE(r.info("build.stage.none").has_value());
  const auto stages = r.info_with_prefix("build.stage.");
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[0].first, "build.stage.ink");
  EXPECT_THROW(r.set_info("migration.9", "x"), oakink::InvalidInputError);
  EXPECT_TRUE(r.info("migration.3").has_value());
}
