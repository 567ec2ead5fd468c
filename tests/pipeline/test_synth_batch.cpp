// pipeline::synthesise_into: deterministic ids, every result stored (failed ones rejected with
// the reason), a rerun stores nothing new, handover pairs keep the hands apart, unsupported
// intents are reported, bad input is refused.
#include <gtest/gtest.h>

#include <map>

#include <algorithm>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/ink/handover.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/oak/knowledge.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

namespace ink = oakink::ink;
namespace oak = oakink::oak;
namespace repo = oakink::repo;
namespace hand = oakink::hand;
namespace pipeline = oakink::pipeline;

namespace {

oak::Object small_object(const std::string& category, const std::string& id, std::uint64_t seed = 3) {
  oak::GenerateOptions g;
  g.id = id;
  g.target_vertices = 800;
  return oak::generate_object(category, seed, g);
}

pipeline::SynthBatchOptions fast(const std::string& category) {
  pipeline::SynthBatchOptions o;
  o.category = category;
  o.per_object = 2;
  o.seed = 5;
  o.progress = false;
  o.compute_metrics = false;
  o.synthesis.sdf_pitch_m = 0.004;
  o.synthesis.iterations = 40;
  return o;
}

}  // namespace

TEST(SynthBatch, StoresEveryGraspUnderDeterministicIdsAndARerunAddsNothing) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  r.add_object(small_object("can", "can1"));
  pipeline::SynthBatchOptions o = fast("can");
  o.intents = {"hold", "lift-up"};
  o.compute_metrics = true;
  o.threads = 2;
  const pipeline::SynthBatchReport rep = pipeline::synthesise_into(r, o);
  EXPECT_EQ(rep.objects, 1);
  EXPECT_EQ(rep.requested, 4);
  EXPECT_EQ(rep.stored, 4);
  EXPECT_EQ(rep.succeeded + rep.failed, 4);
  EXPECT_EQ(int(rep.failures.size()), rep.failed);
  const std::vector<std::string> expected = {"synth/can1/hold/5-0", "synth/can1/hold/5-1", "synth/can1/lift-up/5-0",
                                             "synth/can1/lift-up/5-1"};
  EXPECT_EQ(rep.ids, expected);
  // The ranked candidates came with the repository's metrics: stored with them, not measured again.
  EXPECT_EQ(rep.measured_by_synthesis, 4);
  EXPECT_EQ(rep.metrics.computed, 0);
  for (const auto& id : expected) {
    SCOPED_TRACE(id);
    const ink::Interaction x = r.load_interaction(id);
    EXPECT_EQ(x.provenance.kind, ink::ProvenanceKind::Synthesised);
    EXPECT_EQ(x.category, "can");
    EXPECT_TRUE(x.quality.has_value());
    EXPECT_TRUE(r.find_contact(id).has_value());
    const bool failed = std::any_of(rep.failures.begin(), rep.failures.end(),
                                    [&](const std::string& f) { return f.rfind(id + ": ", 0) == 0; });
    if (failed) {
      EXPECT_EQ(x.review.status, ink::ReviewStatus::Rejected);
      EXPECT_EQ(x.review.reviewer, "oakink-synth");
      EXPECT_FALSE(x.review.comment.empty());
    } else {
      EXPECT_EQ(x.review.status, ink::ReviewStatus::Pending);
    }
  }
  const ink::Interaction before = r.load_interaction("synth/can1/hold/5-1");
  const pipeline::SynthBatchReport again = pipeline::synthesise_into(r, o);
  EXPECT_EQ(again.stored, 0);
  EXPECT_EQ(again.skipped_existing, 4);
  EXPECT_EQ(again.metrics.computed, 0);
  EXPECT_EQ(r.count_interactions(), 4u);
  EXPECT_EQ(r.load_interaction("synth/can1/hold/5-1"), before);
  // What the synthesis stored is what the metrics pass computes.
  {
    pipeline::MetricsBatchOptions mo;
    mo.recompute = true;
    mo.progress = false;
    std::map<std::string, ink::QualityMetrics> stored;
    for (const auto& id : expected) stored[id] = *r.load_interaction(id).quality;
    EXPECT_EQ(pipeline::compute_metrics(r, mo).computed, 4);
    for (const auto& id : expected) {
      const ink::QualityMetrics q = *r.load_interaction(id).quality;
      for (const char* m : {"penetration_depth", "intersection_volume", "sim_displacement", "in_contact"})
        EXPECT_EQ(q.find(m)->value, stored[id].find(m)->value) << id << " " << m;
      EXPECT_EQ(q.method, stored[id].method);
    }
  }

  // The same grasp from a fresh repository is identical (determinism across runs).
  auto r2 = repo::Repository::open(oakink::testing::temp_dir() + "/repo2", repo::OpenMode::Create);
  r2.add_object(small_object("can", "can1"));
  o.intents = {"hold"};
  o.compute_metrics = false;
  pipeline::synthesise_into(r2, o);
  EXPECT_EQ(r2.load_interaction("synth/can1/hold/5-1").hand, before.hand);
}

TEST(SynthBatch, HandoverPairsKeepTheReceiverClearOfTheGiver) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  r.add_object(small_object("knife", "k1"));
  pipeline::SynthBatchOptions o = fast("knife");
  o.intents = {"receive"};  // either side of a handover asks for the pair
  const pipeline::SynthBatchReport rep = pipeline::synthesise_into(r, o);
  EXPECT_EQ(rep.requested, 4);
  EXPECT_EQ(rep.stored, 4);
  EXPECT_EQ(rep.handover_pairs, 2);
  const auto pairs = r.handover_pairs("k1");
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (ink::HandoverPair{"synth/k1/hand-out/5-0", "synth/k1/receive/5-0"}));
  const hand::HandLayer right(hand::open_hand(hand::Side::Right));
  const ink::HandLayers layers{&right, nullptr};
  const oak::Object knife = r.load_object("k1");
  const auto targets = ink::grasp_targets(knife, ink::Intent::Receive);
  int apart = 0;
  for (const auto& p : pairs) {
    SCOPED_TRACE(p.receiver);
    const ink::Interaction g = r.load_interaction(p.giver), x = r.load_interaction(p.receiver);
    EXPECT_EQ(g.intent, ink::Intent::HandOut);
    EXPECT_EQ(x.intent, ink::Intent::Receive);
    EXPECT_EQ(x.provenance.settings.at("giver"), p.giver);
    const ink::HandoverCheck c = ink::check_handover(layers, g, x);
    // A receiver that passed is at least 5 mm from the giver's hand; one that touches it is rejected.
    apart += !c.hands_touch;
    if (x.review.status != ink::ReviewStatus::Rejected) {
      EXPECT_FALSE(c.hands_touch) << c.summary();
      EXPECT_GE(c.min_distance_m, 0.005);
    } else if (c.hands_touch) {
      EXPECT_NE(x.review.comment.find("giver"), std::string::npos) << x.review.comment;
    }
  }
  EXPECT_GE(apart, 1);
  // The receiver takes the handle, the giver the blade: different parts of the knife.
  EXPECT_EQ(targets.primary_part, "handle");
  EXPECT_EQ(ink::grasp_targets(knife, ink::Intent::HandOut).primary_part, "blade");
}

TEST(SynthBatch, ReportsUnsupportedIntentsAndRefusesBadInput) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  oak::Object can = small_object("can", "can1");
  for (auto& part : can.parts) part.phrases = {"no function"};  // nothing to use, nothing to hold
  r.add_object(can);
  r.add_object(small_object("mug", "mug1"));
  const auto supports = oak::intents_of(r.find_object("can1").value(), r.vocabulary());
  ASSERT_FALSE(supports[0].supported);  // use: the precondition of this test
  pipeline::SynthBatchOptions o = fast("can");
  o.intents = {"use"};
  const pipeline::SynthBatchReport rep = pipeline::synthesise_into(r, o);
  EXPECT_EQ(rep.stored, 0);
  ASSERT_EQ(rep.skipped_intents.size(), 1u);
  EXPECT_EQ(rep.skipped_intents[0].rfind("can1: use: ", 0), 0u) << rep.skipped_intents[0];
  EXPECT_EQ(r.count_interactions(), 0u);

  o.category = "no such category";
  EXPECT_THROW(pipeline::synthesise_into(r, o), oakink::InvalidInputError);
  o.category = "can";
  o.object_ids = {"mug1"};
  EXPECT_THROW(pipeline::synthesise_into(r, o), oakink::InvalidInputError);
  o.object_ids = {"nope"};
  EXPECT_THROW(pipeline::synthesise_into(r, o), oakink::InvalidInputError);
  o.object_ids.clear();
  o.intents = {"grab"};
  EXPECT_THROW(pipeline::synthesise_into(r, o), oakink::InvalidInputError);
  o.intents = {"hold"};
  o.per_object = 0;
  EXPECT_THROW(pipeline::synthesise_into(r, o), oakink::InvalidInputError);
}
