// The knowledge graph: queries, affordance similarity and clusters (against brute force),
// intents and their parts, and validated extension that changes nothing when refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/oak/knowledge.hpp"

namespace oak = oakink::oak;
namespace geom = oakink::geom;

namespace {

// A closed box with 8 vertices and 12 faces.
geom::Mesh box_mesh() {
  geom::Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << (i & 1), ((i >> 1) & 1), ((i >> 2) & 1);
  m.V *= 0.05;
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.F.resize(12, 3);
  for (int i = 0; i < 12; ++i) m.F.row(i) << f[i][0], f[i][1], f[i][2];
  return m;
}

// An object on the box mesh; parts given as (name, phrases, vertices).
oak::Object make(const std::string& id, const std::string& category,
                 std::vector<std::tuple<std::string, std::vector<std::string>, std::vector<int>>> parts) {
  oak::Object o;
  o.id = id;
  o.category = category;
  o.mesh = box_mesh();
  for (auto& [name, phrases, vertices] : parts) o.parts.push_back({name, vertices, phrases, 0});
  return o;
}

oak::KnowledgeBase sample_kb() {
  oak::KnowledgeBase kb;
  kb.add_object(make("mug1", "mug", {{"body", {"contain sth", "hold by sth"}, {0, 1, 2, 3, 4, 5}}, {"handle", {"handled by sth"}, {6, 7}}}));
  kb.add_object(make("mug2", "mug", {{"body", {"contain_sth", "held_by_hand"}, {0, 1, 2, 3, 4}}, {"handle", {"handled by sth"}, {5, 6, 7}}}));
  kb.add_object(make("spray1", "trigger_sprayer",
                     {{"body", {"contain sth", "hold by sth"}, {0, 1, 2}},
                      {"head", {"hold by sth"}, {3, 4}},
                      {"trigger", {"trigger sth", "pressed by sth"}, {5, 6}},
                      {"nozzle", {"spray sth"}, {7}}}));
  kb.add_object(make("knife1", "knife", {{"blade", {"cut sth", "stab sth"}, {0, 1, 2, 3}}, {"handle", {"handled by sth"}, {4, 5, 6, 7}}}));
  kb.add_object(make("apple1", "apple", {{"body", {"no function"}, {0, 1, 2, 3, 4, 5, 6}}, {"stem", {"no function"}, {7}}}));
  kb.add_object(make("bottle1", "cylinder bottle",
                     {{"body", {"contain sth", "hold by sth"}, {0, 1, 2, 3, 4, 5, 6}},
                      {"cap", {"cover sth", "screwed/unscrewed_by_hand"}, {7}}}));
  kb.add_object(make("cup1", "cup", {{"body", {"contain sth", "hold by sth"}, {}}}));
  return kb;
}

std::vector<std::string> ids(const std::vector<const oak::Object*>& v) {
  std::vector<std::string> out;
  for (const auto* o : v) out.push_back(o->id);
  return out;
}

const oak::IntentSupport& intent(const std::vector<oak::IntentSupport>& v, oak::Intent i) {
  for (const auto& s : v)
    if (s.intent == i) return s;
  throw std::runtime_error("missing intent");
}

}  // namespace

TEST(Knowledge, QueriesByCategoryTopClassAndPhrase) {
  oak::KnowledgeBase kb = sample_kb();
  EXPECT_EQ(kb.size(), 7u);
  EXPECT_EQ(ids(kb.objects_in_category("mug")), (std::vector<std::string>{"mug1", "mug2"}));
  EXPECT_EQ(ids(kb.objects_in_category("trigger_sprayer")), (std::vector<std::string>{"spray1"}));
  EXPECT_TRUE(kb.objects_in_category("hammer").empty());
  EXPECT_THROW(kb.objects_in_category("toaster"), oakink::ConsistencyError);
  EXPECT_EQ(ids(kb.objects_in_top_class(oak::TopClass::Functool)), (std::vector<std::string>{"apple1"}));
  EXPECT_EQ(kb.objects_in_top_class(oak::TopClass::Maniptool).size(), 6u);
  EXPECT_EQ(ids(kb.objects_with_phrase("cut_sth")), (std::vector<std::string>{"knife1"}));
  EXPECT_EQ(ids(kb.objects_with_phrase("held_by_hand")),
            (std::vector<std::string>{"mug1", "mug2", "spray1", "bottle1", "cup1"}));
  EXPECT_EQ(ids(kb.objects_with_phrase("unscrewed by sth")), (std::vector<std::string>{"bottle1"}));
  EXPECT_THROW(kb.objects_with_phrase("fly sth"), oakink::ConsistencyError);
  auto parts = kb.parts_with_phrase("spray1", "hold by sth");
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0]->name, "body");
  EXPECT_EQ(parts[1]->name, "head");
  // Stored phrases are canonical; a single part without vertices covers the whole mesh.
  EXPECT_EQ(kb.at("mug2").parts[0].phrases, (std::vector<std::string>{"contain sth", "hold by sth"}));
  EXPECT_EQ(kb.at("cup1").parts[0].vertex_count, 8);
  EXPECT_EQ(kb.at("mug1").mesh.labels, (std::vector<int>{0, 0, 0, 0, 0, 0, 1, 1}));
  EXPECT_EQ(oak::attribute_set(kb.at("bottle1")),
            (std::vector<std::string>{"contain sth", "cover sth", "hold by sth", "screwed by sth", "unscrewed by sth"}));
}

TEST(Knowledge, SimilarObjectsMatchBruteForceJaccard) {
  oak::KnowledgeBase kb = sample_kb();
  for (const auto* self : kb.objects()) {
    auto got = kb.similar(self->id, 100);
    ASSERT_EQ(got.size(), kb.size() - 1);
    auto mine = oak::attribute_set(*self);
    for (std::size_t i = 0; i < got.size(); ++i) {
      auto theirs = oak::attribute_set(kb.at(got[i].id));
      std::vector<std::string> inter, uni;
      std::set_intersection(mine.begin(), mine.end(), theirs.begin(), theirs.end(), std::back_inserter(inter));
      std::set_union(mine.begin(), mine.end(), theirs.begin(), theirs.end(), std::back_inserter(uni));
      EXPECT_DOUBLE_EQ(got[i].similarity, double(inter.size()) / double(uni.size()));
      if (i > 0) {
        EXPECT_GE(got[i - 1].similarity, got[i].similarity);
      }
    }
  }
  auto top = kb.similar("mug1", 2);
  ASSERT_EQ(top.size(), 2u);
  EXPECT_EQ(top[0].id, "mug2");  // identical attributes, same category
  EXPECT_DOUBLE_EQ(top[0].similarity, 1.0);
  auto knife = kb.similar("knife1", 1);  // shares only 'handled by sth' with a mug: 1 / 5
  EXPECT_EQ(knife[0].id, "mug1");
  EXPECT_DOUBLE_EQ(knife[0].similarity, 0.2);
  EXPECT_DOUBLE_EQ(oak::jaccard({"a", "b"}, {"b", "c"}), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(oak::jaccard({}, {}), 1.0);
}

TEST(Knowledge, ClustersMatchObjectLevelAverageLinkage) {
  oak::KnowledgeBase kb = sample_kb();
  auto objs = kb.objects();
  for (double threshold : {1.0, 0.6, 0.4, 0.2, 0.0}) {
    // Brute force: object-level average linkage.
    std::vector<std::vector<int>> cl;
    for (int i = 0; i < int(objs.size()); ++i) cl.push_back({i});
    auto sim = [&](int a, int b) { return oak::jaccard(oak::attribute_set(*objs[a]), oak::attribute_set(*objs[b])); };
    while (cl.size() > 1) {
      double best = -1;
      std::size_t ba = 0, bb = 0;
      for (std::size_t a = 0; a < cl.size(); ++a)
        for (std::size_t b = a + 1; b < cl.size(); ++b) {
          double s = 0;
          for (int x : cl[a])
            for (int y : cl[b]) s += sim(x, y);
          s /= double(cl[a].size() * cl[b].size());
          if (s > best + 1e-12) best = s, ba = a, bb = b;
        }
      if (best < threshold) break;
      cl[ba].insert(cl[ba].end(), cl[bb].begin(), cl[bb].end());
      cl.erase(cl.begin() + long(bb));
    }
    std::set<std::set<std::string>> expected, got;
    for (auto& c : cl) {
      std::set<std::string> s;
      for (int i : c) s.insert(objs[std::size_t(i)]->id);
      expected.insert(s);
    }
    auto clusters = kb.clusters(threshold);
    for (const auto& c : clusters) got.insert(std::set<std::string>(c.ids.begin(), c.ids.end()));
    EXPECT_EQ(got, expected) << "threshold " << threshold;
    for (std::size_t i = 1; i < clusters.size(); ++i) EXPECT_GE(clusters[i - 1].ids.size(), clusters[i].ids.size());
  }
  // At threshold 1 the mugs and the cup share a cluster of identical sets; its shared
  // attributes are theirs.
  auto c1 = kb.clusters(1.0);
  EXPECT_EQ(c1[0].ids, (std::vector<std::string>{"mug1", "mug2"}));
  EXPECT_EQ(c1[0].categories.at("mug"), 2);
  EXPECT_EQ(c1[0].shared_attributes, (std::vector<std::string>{"contain sth", "handled by sth", "hold by sth"}));
  EXPECT_EQ(kb.clusters(0.0).size(), 1u);
}

TEST(Knowledge, IntentsActOnTheRightParts) {
  oak::KnowledgeBase kb = sample_kb();
  using I = oak::Intent;
  auto mug = kb.intents("mug1");
  ASSERT_EQ(mug.size(), 5u);
  EXPECT_TRUE(intent(mug, I::Use).supported);
  EXPECT_EQ(intent(mug, I::Use).part, "handle");  // the body contains; the handle is its partner
  EXPECT_EQ(intent(mug, I::Hold).part, "body");
  EXPECT_EQ(intent(mug, I::LiftUp).part, "body");
  EXPECT_EQ(intent(mug, I::Receive).part, "handle");
  EXPECT_EQ(intent(mug, I::HandOut).part, "body");  // leaves the handle free for the receiver

  auto spray = kb.intents("spray1");
  EXPECT_EQ(intent(spray, I::Use).part, "trigger");
  EXPECT_EQ(intent(spray, I::Hold).part, "body");
  EXPECT_EQ(intent(spray, I::Receive).part, "trigger");
  EXPECT_NE(intent(spray, I::HandOut).part, "trigger");

  auto knife = kb.intents("knife1");
  EXPECT_EQ(intent(knife, I::Use).part, "handle");
  EXPECT_EQ(intent(knife, I::HandOut).part, "blade");
  EXPECT_EQ(intent(knife, I::Receive).part, "handle");

  auto apple = kb.intents("apple1");
  EXPECT_FALSE(intent(apple, I::Use).supported);
  EXPECT_TRUE(intent(apple, I::Use).part.empty());
  EXPECT_FALSE(intent(apple, I::Use).reason.empty());
  for (I i : {I::Hold, I::LiftUp, I::HandOut, I::Receive}) {
    EXPECT_TRUE(intent(apple, i).supported) << oak::to_string(i);
    EXPECT_EQ(intent(apple, i).part, "body") << oak::to_string(i);  // the stem is too small to grasp
  }

  auto bottle = kb.intents("bottle1");
  EXPECT_EQ(intent(bottle, I::Use).part, "body");  // pouring holds the body
  auto cup = kb.intents("cup1");
  EXPECT_EQ(intent(cup, I::Use).part, "body");
  EXPECT_EQ(intent(cup, I::HandOut).part, "body");  // one part: shared

  EXPECT_EQ(oak::released_action_id(I::LiftUp), "0003");
  EXPECT_EQ(oak::released_action_id(I::Receive), "0004");
  EXPECT_EQ(oak::parse_intent("liftup"), I::LiftUp);
  EXPECT_EQ(oak::parse_intent("Hand-Out"), I::HandOut);
  EXPECT_THROW(oak::parse_intent("throw"), oakink::InvalidInputError);
}

TEST(Knowledge, RefusedAdditionsChangeNothing) {
  oak::KnowledgeBase kb = sample_kb();
  const oak::Object before = kb.at("knife1");
  auto refused = [&](oak::Object o, const char* what) {
    std::size_t n = kb.size();
    EXPECT_THROW(kb.add_object(std::move(o)), oakink::Error) << what;
    EXPECT_EQ(kb.size(), n) << what;
  };
  refused(make("x1", "knife", {{"blade", {"slice sth"}, {0, 1}}, {"handle", {"handled by sth"}, {2, 3}}}), "unknown phrase");
  refused(make("x2", "knife", {{"blade", {"cut sth"}, {0, 8}}}), "vertex out of range");
  refused(make("x3", "knife", {{"blade", {"cut sth"}, {-1}}}), "negative vertex");
  refused(make("knife1", "knife", {{"blade", {"cut sth"}, {}}}), "duplicate id");
  refused(make("x4", "", {{"blade", {"cut sth"}, {}}}), "no category");
  refused(make("x5", "toaster", {{"slot", {"contain sth"}, {}}}), "unknown category");
  refused(make("x6", "knife", {{"blade", {"cut sth"}, {0, 1, 2}}, {"handle", {"handled by sth"}, {2, 3}}}), "overlap");
  refused(make("x7", "knife", {{"blade", {}, {0, 1}}}), "no phrase");
  refused(make("x8", "knife", {}), "no parts");
  refused(make("x9", "knife", {{"blade", {"cut sth"}, {0}}, {"blade", {"cut sth"}, {1}}}), "duplicate part");
  refused(make("x10", "knife", {{"blade", {"cut sth"}, {}}, {"handle", {"handled by sth"}, {}}}), "no vertex sets");
  refused(make("../etc", "knife", {{"blade", {"cut sth"}, {}}}), "bad id");
  oak::Object bad_mesh = make("x11", "knife", {{"blade", {"cut sth"}, {}}});
  bad_mesh.mesh.F(0, 0) = 99;
  refused(bad_mesh, "face index");
  oak::Object bad_labels = make("x12", "knife", {{"blade", {"cut sth"}, {}}, {"handle", {"handled by sth"}, {}}});
  bad_labels.mesh.labels = {0, 0, 0, 0, 1, 1, 1, 5};
  refused(bad_labels, "label out of range");

  // add_part: refused when out of range or overlapping; the object is unchanged.
  EXPECT_THROW(kb.add_part("knife1", {"guard", {9}, {"no function"}, 0}), oakink::ConsistencyError);
  EXPECT_THROW(kb.add_part("knife1", {"guard", {3}, {"no function"}, 0}), oakink::ConsistencyError);
  EXPECT_THROW(kb.add_part("knife1", {"guard", {}, {"no function"}, 0}), oakink::ConsistencyError);
  EXPECT_THROW(kb.add_part("nobody", {"guard", {1}, {"no function"}, 0}), oakink::ConsistencyError);
  EXPECT_EQ(kb.at("knife1").parts.size(), before.parts.size());
  EXPECT_EQ(kb.at("knife1").mesh.labels, before.mesh.labels);

  // Labels instead of vertex sets are accepted (vertex 7 in no part).
  oak::Object labelled = make("x13", "knife", {{"blade", {"cut sth"}, {}}, {"handle", {"handled by sth"}, {}}});
  labelled.mesh.labels = {0, 0, 0, 0, 1, 1, 1, -1};
  EXPECT_EQ(kb.add_object(labelled).parts[1].vertex_count, 3);
  kb.add_part("x13", {"guard", {7}, {"no function"}, 0});
  EXPECT_EQ(kb.at("x13").mesh.labels[7], 2);
}

TEST(Knowledge, ExtendsTheTaxonomyAndVocabulary) {
  oak::KnowledgeBase kb;
  EXPECT_THROW(kb.add_object(make("s1", "spatula", {{"blade", {"flip sth"}, {}}})), oakink::ConsistencyError);
  kb.add_category({"spatula", oak::TopClass::Maniptool, "spatula.n.02", "a turner with a broad blade", {}, oak::Origin::User});
  EXPECT_THROW(kb.add_object(make("s1", "spatula", {{"blade", {"flip sth"}, {}}})), oakink::ConsistencyError);
  kb.add_phrase({"flip sth", oak::PhraseKind::Function, oak::Origin::User, "", {}});
  kb.add_object(make("s1", "spatula", {{"blade", {"flip sth"}, {}}}));
  EXPECT_EQ(ids(kb.objects_with_phrase("flip sth")), (std::vector<std::string>{"s1"}));
  EXPECT_THROW(kb.add_category({"spatula", oak::TopClass::Maniptool, "spatula.n.02", "again", {}, oak::Origin::User}),
               oakink::ConsistencyError);
}

TEST(Knowledge, RecordsWithoutMeshesKeepCountsAndAreChecked) {
  oak::KnowledgeBase kb;
  oak::Object r;
  r.id = "rec";
  r.category = "mug";
  r.num_vertices = 100;
  r.parts = {{"body", {}, {"contain sth"}, 80}, {"handle", {}, {"handled by sth"}, 20}};
  EXPECT_EQ(kb.add_object(r).parts[1].vertex_count, 20);
  oak::Object bad = r;
  bad.id = "rec2";
  bad.parts[0].vertex_count = 101;
  EXPECT_THROW(kb.add_object(bad), oakink::ConsistencyError);
  EXPECT_EQ(oak::intents_of(kb.at("rec"), kb.vocabulary())[0].part, "handle");
}
