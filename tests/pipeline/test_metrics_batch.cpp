// pipeline::compute_metrics: stored contact and quality equal what the metrics module and the
// paper contact give for the same hands; skipping, recomputing, left hands, unknown ids, and
// an interrupted run that keeps the objects it finished.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
namespace ink = oakink::ink;
namespace oak = oakink::oak;
namespace repo = oakink::repo;
namespace hand = oakink::hand;
namespace pipeline = oakink::pipeline;
namespace metrics = oakink::metrics;

namespace {

oak::Object small_object(const std::string& category, const std::string& id) {
  oak::GenerateOptions g;
  g.id = id;
  g.target_vertices = 500;
  return oak::generate_object(category, 3, g);
}

// A hand of `side` with its palm `offset` (m) from the object's centre (the origin).
ink::Interaction hand_at(const std::string& id, const std::string& object_id, const Eigen::Vector3d& offset,
                         hand::Side side = hand::Side::Right) {
  ink::Interaction x;
  x.id = id;
  x.object_id = object_id;
  x.intent = ink::Intent::Hold;
  x.hand.side = side;
  x.hand.tsl = offset;
  x.provenance.kind = ink::ProvenanceKind::Synthesised;
  return x;
}

struct Fixture {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  repo::Repository r = repo::Repository::open(dir, repo::OpenMode::Create);
};

pipeline::MetricsBatchOptions quiet() {
  pipeline::MetricsBatchOptions o;
  o.progress = false;
  o.threads = 2;
  return o;
}

}  // namespace

TEST(MetricsBatch, StoresWhatTheEvaluatorAndThePaperContactGive) {
  Fixture f;
  const oak::Object can = small_object("can", "can1");
  f.r.add_object(can);
  // Far away (no contact) and right on the object (the hand sinks into it).
  f.r.add_interaction(hand_at("far", "can1", {0.5, 0, 0}));
  f.r.add_interaction(hand_at("deep", "can1", {-0.05, -0.02, 0}));
  f.r.add_interaction(hand_at("left", "can1", {0.05, -0.02, 0}, hand::Side::Left));
  pipeline::MetricsBatchOptions o = quiet();
  o.metrics.simulate = false;
  const pipeline::MetricsBatchReport rep = pipeline::compute_metrics(f.r, o);
  EXPECT_EQ(rep.computed, 3);
  EXPECT_EQ(rep.skipped, 0);
  EXPECT_EQ(rep.objects, 1);

  const hand::HandLayer right(hand::open_hand(hand::Side::Right));
  const hand::HandLayer left(hand::mirror_model(hand::open_hand(hand::Side::Right)));
  const ink::HandLayers layers{&right, &left};
  const oak::Object stored = f.r.load_object("can1");
  const metrics::GraspEvaluator ev(stored.mesh, o.metrics);
  for (const char* id : {"far", "deep", "left"}) {
    SCOPED_TRACE(id);
    const ink::Interaction x = f.r.load_interaction(id);
    ASSERT_TRUE(x.quality.has_value());
    const metrics::GraspMetrics m = ev.evaluate(ink::hand_mesh(layers.get(x.hand.side), x.hand));
    ASSERT_NE(x.quality->find("penetration_depth"), nullptr);
    EXPECT_NEAR(x.quality->find("penetration_depth")->value, m.penetration_depth_cm, 1e-9);
    EXPECT_EQ(x.quality->find("penetration_depth")->unit, "cm");
    EXPECT_NEAR(x.quality->find("intersection_volume")->value, m.intersection_volume_cm3, 1e-9);
    EXPECT_EQ(x.quality->find("in_contact")->value, m.in_contact ? 1.0 : 0.0);
    // Simulation off: no displacement stored (NaN has no JSON form), and the method says so.
    EXPECT_EQ(x.quality->find("sim_displacement"), nullptr);
    EXPECT_NE(x.quality->method.find("simulate=off"), std::string::npos) << x.quality->method;
    EXPECT_FALSE(x.quality->computed_at.empty());
    const auto contact = f.r.find_contact(id);
    ASSERT_TRUE(contact.has_value());
    EXPECT_EQ(contact->method, "paper");
    const ink::ContactMap expected = ink::interaction_contact(layers, x, stored.mesh);
    EXPECT_EQ(contact->map.region, expected.region);
  }
  // The known answers: the far hand touches nothing, the deep one penetrates.
  const ink::Interaction far = f.r.load_interaction("far");
  EXPECT_EQ(far.quality->find("in_contact")->value, 0.0);
  EXPECT_EQ(far.quality->find("penetration_depth")->value, 0.0);
  EXPECT_EQ(f.r.find_contact("far")->map.num_in_contact(), 0);
  const ink::Interaction deep = f.r.load_interaction("deep");
  EXPECT_EQ(deep.quality->find("in_contact")->value, 1.0);
  EXPECT_GT(deep.quality->find("penetration_depth")->value, 0.5);
  EXPECT_GT(f.r.find_contact("deep")->map.num_in_contact(), 0);
  EXPECT_GT(f.r.find_contact("left")->map.num_in_contact(), 0);
}

TEST(MetricsBatch, SkipsMeasuredOnesUnlessRecomputingAndRefusesUnknownIds) {
  Fixture f;
  f.r.add_object(small_object("can", "can1"));
  f.r.add_interaction(hand_at("a", "can1", {-0.05, -0.02, 0}));
  f.r.add_interaction(hand_at("b", "can1", {0.5, 0, 0}));
  pipeline::MetricsBatchOptions o = quiet();
  o.metrics.simulate = false;
  o.ids = {"a"};
  EXPECT_EQ(pipeline::compute_metrics(f.r, o).computed, 1);
  EXPECT_FALSE(f.r.load_interaction("b").quality.has_value());
  o.ids.clear();
  const auto second = pipeline::compute_metrics(f.r, o);
  EXPECT_EQ(second.computed, 1);
  EXPECT_EQ(second.skipped, 1);
  o.recompute = true;
  EXPECT_EQ(pipeline::compute_metrics(f.r, o).computed, 2);
  o.ids = {"a", "nope"};
  EXPECT_THROW(pipeline::compute_metrics(f.r, o), oakink::ConsistencyError);
}

TEST(MetricsBatch, WithSimulationStoresDisplacementInCentimetres) {
  Fixture f;
  f.r.add_object(small_object("can", "can1"));
  f.r.add_interaction(hand_at("far", "can1", {0.5, 0, 0}));
  pipeline::MetricsBatchOptions o = quiet();
  o.metrics.simulation.steps = 20;
  pipeline::compute_metrics(f.r, o);
  const ink::Interaction x = f.r.load_interaction("far");
  const ink::Metric* d = x.quality->find("sim_displacement");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->unit, "cm");
  // Nothing holds the object: it falls freely for 20 steps of 1/240 s, g t^2 / 2 = 3.4 cm.
  const double t = 20.0 / 240;
  EXPECT_NEAR(d->value, 100 * 0.5 * 9.8 * t * t, 1.0);
  EXPECT_NE(x.quality->method.find("simulate=on"), std::string::npos);
}

TEST(MetricsBatch, AnInterruptedRunKeepsTheObjectsItFinished) {
  Fixture f;
  f.r.add_object(small_object("can", "can1"));
  f.r.add_object(small_object("can", "can2"));
  f.r.add_interaction(hand_at("on1", "can1", {0.5, 0, 0}));
  f.r.add_interaction(hand_at("on2", "can2", {0.5, 0, 0}));
  fs::remove(f.r.mesh_path("can2"));  // the second object cannot be loaded
  pipeline::MetricsBatchOptions o = quiet();
  o.metrics.simulate = false;
  EXPECT_THROW(pipeline::compute_metrics(f.r, o), oakink::IOError);
  EXPECT_TRUE(f.r.load_interaction("on1").quality.has_value());
  EXPECT_TRUE(f.r.find_contact("on1").has_value());
  EXPECT_FALSE(f.r.load_interaction("on2").quality.has_value());
}
