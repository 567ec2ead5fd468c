// Intent-oriented grasp synthesis on procedural library objects (a can, a mug).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/ink/synthesis.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/oak/aperture.hpp"
#include "oakink/oak/library.hpp"

using namespace oakink;
using namespace oakink::ink;

namespace {

const hand::HandLayer& right_layer() {
  static const hand::HandLayer layer(hand::open_hand(hand::Side::Right));
  return layer;
}

const oak::Object& can() {
  static const oak::Object o = [] {
    oak::GenerateOptions g;
    g.target_vertices = 1500;
    return oak::generate_object("can", 7, g);
  }();
  return o;
}

SynthesisOptions fast_options(std::uint64_t seed, int k) {
  SynthesisOptions o;
  o.seed = seed;
  o.num_grasps = k;
  o.sdf_pitch_m = 0.003;
  o.iterations = 40;
  o.candidates = 1;  // the optimiser alone; the ranking has its own test
  return o;
}

// The ranking's order of a grasp: tier (0 passes the checks and the filter, 1 the checks, 2
// neither) first, then the metrics over the OakInk-Shape figures.
double rank_score(const SynthesisResult& r, const metrics::GraspMetrics& m) {
  const bool filter = m.in_contact && m.penetration_depth_cm <= 0.5 && m.sim_displacement_cm <= 2.0;
  const int tier = !r.report.success ? 2 : filter ? 0 : 1;
  return 1000.0 * tier + m.sim_displacement_cm / 0.94 + m.intersection_volume_cm3 / 0.62 +
         m.penetration_depth_cm / 0.11;
}

}  // namespace

TEST(SynthesisTargets, UseOfATriggerPutsTheIndexFingerOnTheTrigger) {
  const oak::Object sprayer = oak::generate_object("trigger sprayer", 3, {.id = "", .target_vertices = 1500});
  const GraspTargets t = grasp_targets(sprayer, Intent::Use);
  EXPECT_EQ(t.primary_part, "trigger");
  const int trigger = oak::find_part(sprayer, "trigger");
  for (int r = 0; r < hand::kNumRegions; ++r) {
    const bool index = r >= 3 && r <= 5;
    EXPECT_EQ(t.region_part[std::size_t(r)] == trigger, index) << hand::region_name(r);
  }
  // Hold grasps the whole hand on one part, not the trigger.
  const GraspTargets h = grasp_targets(sprayer, Intent::Hold);
  for (int p : h.region_part) EXPECT_NE(p, trigger);
}

TEST(SynthesisTargets, MugUseTargetsTheHandleWithTwoFingersThroughIt) {
  const oak::Object mug = oak::generate_object("mug", 1, {.id = "", .target_vertices = 1500});
  const GraspTargets t = grasp_targets(mug, Intent::Use);
  EXPECT_EQ(t.primary_part, "handle");
  for (int p : t.region_part) EXPECT_EQ(p, oak::find_part(mug, "handle"));
  // The middle and distal segments of the index and middle fingers go to the inner face.
  for (int r = 0; r < hand::kNumRegions; ++r)
    EXPECT_EQ(t.region_through[std::size_t(r)], r == 4 || r == 5 || r == 7 || r == 8) << hand::region_name(r);
  EXPECT_EQ(t.through_fingers, (std::vector<int>{1, 2}));
  // Not when switched off, nor for the other intents on the handle, nor on the body.
  EXPECT_TRUE(grasp_targets(mug, Intent::Use, false).through_fingers.empty());
  for (Intent i : {Intent::Hold, Intent::LiftUp, Intent::HandOut, Intent::Receive})
    EXPECT_TRUE(grasp_targets(mug, i).through_fingers.empty()) << intent_name(i);
  // A solid handle (a knife's) has no opening to go through.
  const oak::Object knife = oak::generate_object("knife", 1, {.id = "", .target_vertices = 1500});
  EXPECT_TRUE(grasp_targets(knife, Intent::Use).through_fingers.empty());
  // Scissors have two handles, a finger each: not this rule.
  const oak::Object scissors = oak::generate_object("scissors", 0, {.id = "", .target_vertices = 3000});
  EXPECT_TRUE(grasp_targets(scissors, Intent::Use).through_fingers.empty());
}

TEST(SynthesisTargets, APartTooWideToEncloseIsHeldByItsHandle) {
  // A teapot's body (the Oak rule's held part) is 14-18 cm across: hold and lift-up take the
  // handle; a mug's 8 cm body is held as the rule says.
  const oak::Object teapot = oak::generate_object("teapot", 3, {.id = "", .target_vertices = 1500});
  for (Intent i : {Intent::Hold, Intent::LiftUp}) EXPECT_EQ(grasp_targets(teapot, i).primary_part, "handle");
  EXPECT_EQ(grasp_targets(teapot, Intent::Use).primary_part, "handle");
  const oak::Object mug = oak::generate_object("mug", 3, {.id = "", .target_vertices = 1500});
  EXPECT_EQ(grasp_targets(mug, Intent::Hold).primary_part, "body");
  // Without geometry (a record without its mesh) the rule's part stays.
  oak::Object record = teapot;
  record.mesh = geom::Mesh{};
  EXPECT_EQ(grasp_targets(record, Intent::Hold).primary_part, "body");
}

TEST(Synthesis, AHandOutOfAPartTooWideToEncloseCarriesItFromBelow) {
  // A teapot's hand-out leaves the handle free and takes the 15 cm body, which no hand closes
  // around: the hand comes from below, palm up under the centre, and the object rests on it
  // (the simulation's gravity is -z); the handle stays free for the receiver.
  const oak::Object teapot = oak::generate_object("teapot", 3, {.id = "", .target_vertices = 2500});
  ASSERT_EQ(grasp_targets(teapot, Intent::HandOut).primary_part, "body");
  SynthesisOptions o = fast_options(2, 3);
  o.iterations = 60;
  const GraspSynthesizer synth(right_layer(), teapot, o);
  const metrics::GraspEvaluator evaluator(teapot.mesh, SynthesisOptions::z_up_metrics());
  const Eigen::Vector3d centre = teapot.mesh.V.colwise().mean().transpose();
  int handle = -1;
  for (std::size_t p = 0; p < teapot.parts.size(); ++p)
    if (teapot.parts[p].name == "handle") handle = int(p);
  ASSERT_GE(handle, 0);
  const std::vector<int>& handle_vertices = teapot.parts[std::size_t(handle)].vertices;
  ASSERT_FALSE(handle_vertices.empty());
  for (const auto& r : synth.synthesise(Intent::HandOut)) {
    EXPECT_TRUE(r.report.success) << r.report.failure;
    EXPECT_GT(r.report.approach.z(), 0.9) << "from below";
    const hand::HandOutput h = pose_hand(right_layer(), r.interaction.hand);
    const Eigen::Vector3d palm = h.verts.colwise().mean().transpose();
    EXPECT_LT(palm.z(), centre.z() - 0.02) << "the hand is under the object";
    EXPECT_LT((palm - centre).head<2>().norm(), 0.05) << "under its centre";
    double to_handle = 1e9;
    for (int v = 0; v < h.verts.rows(); ++v)
      for (int i : handle_vertices) to_handle = std::min(to_handle, (h.verts.row(v) - teapot.mesh.V.row(i)).norm());
    EXPECT_GT(to_handle, 0.005) << "the handle is left free (no contact with it)";
    const metrics::GraspMetrics m = evaluator.evaluate(hand_mesh(right_layer(), r.interaction.hand));
    EXPECT_LT(m.sim_displacement_cm, 1.0) << "it rests on the hand";
  }
  // A can's 6 cm body is still gripped from the side, low on it.
  const GraspSynthesizer can_synth(right_layer(), can(), fast_options(2, 2));
  for (const auto& r : can_synth.synthesise(Intent::HandOut)) EXPECT_LT(std::abs(r.report.approach.z()), 0.5);
}

TEST(Synthesis, AGraspSunkIntoAThinWallIsTriedAgainWithThePenetrationWeightedUp) {
  // A mug's wall is 4.5-6 mm thick: its signed distance stops growing at half of that, where
  // the gradient vanishes, and contact pulls leave the hold grasps 2-3 mm deep in the wall.
  // The ranked search then runs the kept start again with eq. 6 at
  // second_pass_penetration_weight and keeps the better of the two.
  const oak::Object mug = oak::generate_object("mug", 0, {.id = "", .target_vertices = 5500});
  SynthesisOptions o = fast_options(0, 3);
  o.sdf_pitch_m = 0.002;
  o.iterations = 80;
  o.candidates = 2;
  o.max_candidates = 2;
  SynthesisOptions once = o;
  once.second_pass_penetration_weight = 0;
  const auto first = GraspSynthesizer(right_layer(), mug, once).synthesise(Intent::Hold);
  const auto kept = GraspSynthesizer(right_layer(), mug, o).synthesise(Intent::Hold);
  ASSERT_EQ(first.size(), kept.size());
  int deep = 0, second = 0;
  double depth_first = 0, depth_kept = 0;  // sums over the grasps (cm)
  for (std::size_t k = 0; k < kept.size(); ++k) {
    ASSERT_TRUE(first[k].report.metrics && kept[k].report.metrics);
    EXPECT_FALSE(first[k].report.second_pass);
    deep += first[k].report.metrics->penetration_depth_cm > o.good_penetration_cm;
    depth_first += first[k].report.metrics->penetration_depth_cm;
    depth_kept += kept[k].report.metrics->penetration_depth_cm;
    EXPECT_LE(rank_score(kept[k], *kept[k].report.metrics), rank_score(first[k], *first[k].report.metrics));
    EXPECT_EQ(kept[k].interaction.provenance.settings.at("second_pass"), kept[k].report.second_pass);
    if (kept[k].report.second_pass) {
      ++second;
      EXPECT_EQ(kept[k].interaction.provenance.settings.at("weights").at("penetration"), 16.0);
    } else {
      EXPECT_EQ(kept[k].interaction.hand, first[k].interaction.hand);
    }
  }
  ASSERT_GT(deep, 0) << "the case needs grasps sunk into the wall";
  EXPECT_GT(second, 0) << "the second pass never won: it is not exercised";
  // Measured here: 0.316 cm mean before, 0.180 after (one grasp out of the wall, 0.011 cm).
  EXPECT_LT(depth_kept, 0.8 * depth_first);
  SynthesisOptions bad = o;
  bad.second_pass_penetration_weight = -1;
  EXPECT_THROW(GraspSynthesizer(right_layer(), mug, bad), InvalidInputError);
}

TEST(SynthesisTargets, BadInputGivesClearErrors) {
  EXPECT_THROW(parse_intent("juggle"), InvalidInputError);
  oak::Object noparts = can();
  noparts.parts.clear();
  try {
    grasp_targets(noparts, Intent::Hold);
    FAIL() << "expected an error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no parts"), std::string::npos) << e.what();
  }
  // Every part "no function": nothing to use.
  oak::Object inert = can();
  for (auto& p : inert.parts) p.phrases = {"no function"};
  try {
    grasp_targets(inert, Intent::Use);
    FAIL() << "expected an error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not support intent 'use'"), std::string::npos) << e.what();
  }
  const GraspSynthesizer synth(right_layer(), can(), fast_options(1, 1));
  EXPECT_THROW(synth.synthesise("juggle"), InvalidInputError);
  oak::Object empty = can();
  empty.mesh = geom::Mesh{};
  EXPECT_THROW(GraspSynthesizer(right_layer(), empty), InvalidInputError);
}

TEST(Synthesis, CanHoldGraspsTouchWithoutPenetrating) {
  const oak::Object& obj = can();
  const GraspSynthesizer synth(right_layer(), obj, fast_options(11, 3));
  const auto results = synth.synthesise(Intent::Hold);
  ASSERT_EQ(results.size(), 3u);
  const hand::Anatomy anatomy(right_layer().model());
  const geom::SignedDistance exact(obj.mesh);
  int successes = 0;
  for (const auto& r : results) {
    const auto& rep = r.report;
    SCOPED_TRACE(r.interaction.id + ": " + rep.failure);
    EXPECT_EQ(r.interaction.provenance.kind, ProvenanceKind::Synthesised);
    EXPECT_EQ(r.interaction.provenance.settings.at("seed").get<std::uint64_t>(), 11u);
    EXPECT_EQ(r.interaction.intent, Intent::Hold);
    EXPECT_NO_THROW(validate(r.interaction));
    EXPECT_LT(rep.after.total(), rep.before.total());
    // Independent check with the exact signed distance (not the grid the optimiser used).
    const hand::HandOutput out = pose_hand(right_layer(), r.interaction.hand);
    const Eigen::VectorXd d = exact(geom::MatX3d(out.verts));
    EXPECT_GT(d.minCoeff(), -0.004) << "penetration (m)";
    const hand::RowMatXd anchors = hand::anchor_positions(right_layer().model(), out.verts);
    const Eigen::VectorXd da = exact(geom::MatX3d(anchors)).cwiseAbs();
    int palm_side_close = 0;  // anchors (all on the palmar side) within 5 mm of the surface
    for (int a = 0; a < hand::kNumAnchors; ++a) palm_side_close += da[a] < 0.005;
    EXPECT_GE(palm_side_close, 8);
    // Both palm regions and the thumb touch.
    EXPECT_LT(std::min({da[5], da[12], da[18], da[25]}), 0.005) << "palm distal";
    EXPECT_LT(std::min({da[0], da[1], da[2], da[3], da[4]}), 0.006) << "thumb";
    EXPECT_LT(anatomy.check(r.interaction.hand.pose, 0.0).max_excess_deg, 5.0);
    EXPECT_GT(rep.iterations, 0);
    EXPECT_GT(rep.time_ms, 0);
    successes += rep.success;
  }
  EXPECT_GE(successes, 2);
}

TEST(Synthesis, DeterministicForASeedAndDistinctApproaches) {
  SynthesisOptions o = fast_options(5, 3);
  o.iterations = 10;
  const GraspSynthesizer synth(right_layer(), can(), o);
  const auto a = synth.synthesise(Intent::Hold);
  const auto b = synth.synthesise(Intent::Hold);
  ASSERT_EQ(a.size(), 3u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].interaction, b[i].interaction);
  // Distinct: approach directions at least 60 degrees apart, wrists at least 3 cm apart.
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      EXPECT_LT(a[i].report.approach.dot(a[j].report.approach), std::cos(60 * std::numbers::pi / 180));
      const auto hi = pose_hand(right_layer(), a[i].interaction.hand);
      const auto hj = pose_hand(right_layer(), a[j].interaction.hand);
      EXPECT_GT((hi.joints.row(0) - hj.joints.row(0)).norm(), 0.03);
    }
  // Another seed gives other grasps.
  SynthesisOptions o2 = o;
  o2.seed = 6;
  const auto c = GraspSynthesizer(right_layer(), can(), o2).synthesise(Intent::Hold);
  EXPECT_NE(c[0].interaction.hand, a[0].interaction.hand);
}

TEST(Synthesis, IntentsOnTheSamePartTakeItDifferently) {
  // Hold, lift-up and hand-out all grip a can's body: lift-up comes from above and high on
  // it, hand-out low on it (the top stays free for the receiver), hold in between.
  SynthesisOptions o = fast_options(5, 3);
  o.iterations = 10;
  const GraspSynthesizer synth(right_layer(), can(), o);
  auto mean_wrist_z = [&](const std::vector<SynthesisResult>& r) {
    double z = 0;
    for (const auto& x : r) z += pose_hand(right_layer(), x.interaction.hand).joints(0, 2);
    return z / double(r.size());
  };
  const auto hold = synth.synthesise(Intent::Hold);
  const auto lift = synth.synthesise(Intent::LiftUp);
  const auto give = synth.synthesise(Intent::HandOut);
  for (const auto& x : lift) EXPECT_LT(x.report.approach.z(), -0.4) << "lift-up approaches from above";
  for (const auto& x : hold) EXPECT_GT(x.report.approach.z(), -0.4);
  EXPECT_GT(mean_wrist_z(lift), mean_wrist_z(hold) + 0.005);
  EXPECT_LT(mean_wrist_z(give), mean_wrist_z(hold) - 0.005);
}

TEST(Synthesis, FailuresAreReportedWithTheReason) {
  // No optimisation: the initial hand stands off the can with open fingers, out of contact.
  SynthesisOptions o = fast_options(3, 2);
  o.iterations = 0;
  const auto results = GraspSynthesizer(right_layer(), can(), o).synthesise(Intent::Hold);
  ASSERT_EQ(results.size(), 2u);
  for (const auto& r : results) {
    EXPECT_EQ(r.report.iterations, 0);
    EXPECT_DOUBLE_EQ(r.report.after.total(), r.report.before.total());
    EXPECT_LT(r.report.penetration_depth_mm, 0.5);  // started outside
    EXPECT_FALSE(r.report.success);
    EXPECT_NE(r.report.failure.find("regions in contact"), std::string::npos) << r.report.failure;
  }
  // The same grasps optimised succeed, so the failure above is the missing optimisation.
  o.iterations = 40;
  const auto fixed = GraspSynthesizer(right_layer(), can(), o).synthesise(Intent::Hold);
  for (const auto& r : fixed) EXPECT_TRUE(r.report.success) << r.report.failure;
}

TEST(Synthesis, CandidatesAreRankedByTheGraspMetrics) {
  // Every start tried (no early stop): the kept grasp is the best of them by the metrics, so
  // at least as good as the first start alone, and its metrics are the evaluator's.
  SynthesisOptions one = fast_options(21, 3);
  SynthesisOptions many = one;
  many.candidates = 4;
  many.max_candidates = 4;         // no extra starts (their own test below)
  many.good_displacement_cm = -1;  // never good enough: all four are measured
  const metrics::GraspEvaluator evaluator(can().mesh, SynthesisOptions::z_up_metrics());
  const auto first = GraspSynthesizer(right_layer(), can(), one).synthesise(Intent::Hold);
  const GraspSynthesizer synth(right_layer(), can(), many);
  const auto best = synth.synthesise(Intent::Hold);
  ASSERT_EQ(best.size(), 3u);
  int improved = 0;  // grasps where another start beat the first
  for (std::size_t k = 0; k < best.size(); ++k) {
    EXPECT_FALSE(first[k].report.metrics.has_value());
    ASSERT_TRUE(best[k].report.metrics.has_value());
    EXPECT_EQ(best[k].report.candidates_tried, 4);
    EXPECT_EQ(best[k].interaction.provenance.settings.at("candidate"), best[k].report.candidate);
    const metrics::GraspMetrics mb = evaluator.evaluate(hand_mesh(right_layer(), best[k].interaction.hand));
    EXPECT_DOUBLE_EQ(mb.sim_displacement_cm, best[k].report.metrics->sim_displacement_cm);
    EXPECT_DOUBLE_EQ(mb.intersection_volume_cm3, best[k].report.metrics->intersection_volume_cm3);
    const metrics::GraspMetrics m0 = evaluator.evaluate(hand_mesh(right_layer(), first[k].interaction.hand));
    EXPECT_LE(rank_score(best[k], mb), rank_score(first[k], m0));
    improved += rank_score(best[k], mb) < rank_score(first[k], m0);
    // Candidate 0 of the ranked search is the single start (unless a second pass won).
    if (best[k].report.candidate == 0 && !best[k].report.second_pass) {
      EXPECT_EQ(best[k].interaction.hand, first[k].interaction.hand);
    }
  }
  EXPECT_GT(improved, 0) << "no other start was better: the ranking is not exercised";
  // Deterministic.
  const auto again = synth.synthesise(Intent::Hold);
  for (std::size_t k = 0; k < best.size(); ++k) EXPECT_EQ(again[k].interaction, best[k].interaction);
}

TEST(Synthesis, ExtraStartsAreTriedOnlyWhileNoneHasPassedTheFilter) {
  SynthesisOptions o = fast_options(21, 3);
  o.candidates = 2;
  o.max_candidates = 5;
  o.good_displacement_cm = -1;  // no early stop within the first two
  // A filter nothing passes: every grasp gets all five starts.
  SynthesisOptions impossible = o;
  impossible.filter_max_displacement_cm = -1;
  for (const auto& r : GraspSynthesizer(right_layer(), can(), impossible).synthesise(Intent::Hold)) {
    EXPECT_EQ(r.report.candidates_tried, 5);
    EXPECT_EQ(r.interaction.provenance.settings.at("max_candidates"), 5);
  }
  // The real filter: a grasp whose first two starts include a passing one stops at two; one
  // that went on either passed with a later start or used all five.
  int stopped_at_two = 0;
  for (const auto& r : GraspSynthesizer(right_layer(), can(), o).synthesise(Intent::Hold)) {
    const metrics::GraspMetrics& m = *r.report.metrics;
    const bool passes = r.report.success && m.in_contact && m.penetration_depth_cm <= 0.5 && m.sim_displacement_cm <= 2.0;
    if (r.report.candidates_tried == 2) {
      ++stopped_at_two;
      EXPECT_TRUE(passes) << "stopped at two starts without a passing one";
    } else {
      if (passes) {
        EXPECT_GE(r.report.candidate, 2) << "went on although an early start passed";
      } else {
        EXPECT_EQ(r.report.candidates_tried, 5) << "stopped early without a passing start";
      }
    }
  }
  EXPECT_GT(stopped_at_two, 0) << "no grasp of the can passed within two starts: the case does not exercise the stop";
}

TEST(Synthesis, OneGraspAloneEqualsItsPlaceInTheBatch) {
  const GraspSynthesizer synth(right_layer(), can(), fast_options(11, 3));
  const auto all = synth.synthesise(Intent::Hold);
  const SynthesisResult one = synth.synthesise_one(Intent::Hold, 2);
  EXPECT_EQ(one.interaction, all[2].interaction);
  EXPECT_THROW(synth.synthesise_one(Intent::Hold, 3), InvalidInputError);
}

TEST(Synthesis, AnObstacleHandIsKeptAtItsClearance) {
  // The obstacle is the very hand the unobstructed optimisation finds: with the obstacle term
  // the result must move off it, to the clearance.
  const GraspSynthesizer synth(right_layer(), can(), fast_options(4, 2));
  const SynthesisResult free = synth.synthesise_one(Intent::Receive, 0);
  EXPECT_EQ(free.report.obstacle_distance_mm, -1);
  SynthesisObstacle obstacle;
  obstacle.mesh = hand_mesh(right_layer(), free.interaction.hand);
  obstacle.clearance_m = 0.01;
  const SynthesisResult kept = synth.synthesise_one(Intent::Receive, 0, &obstacle);
  const geom::Mesh kept_mesh = hand_mesh(right_layer(), kept.interaction.hand);
  const geom::Bvh bvh(obstacle.mesh);
  double closest = 1e9;
  for (int v = 0; v < kept_mesh.num_vertices(); ++v)
    closest = std::min(closest, bvh.closest_point(kept_mesh.vertex(v)).distance);
  EXPECT_NEAR(kept.report.obstacle_distance_mm, closest * 1000, 1e-6);
  EXPECT_GE(closest, 0.005) << kept.report.failure;
  EXPECT_EQ(kept.interaction.provenance.settings.at("obstacle").at("clearance_m"), 0.01);
  // Whether it passes is decided by the obstacle distance too.
  if (kept.report.success) {
    EXPECT_GE(kept.report.obstacle_distance_mm, synth.options().min_obstacle_distance_mm);
  }
  SynthesisObstacle bad = obstacle;
  bad.clearance_m = 0;
  EXPECT_THROW(synth.synthesise_one(Intent::Receive, 0, &bad), InvalidInputError);
}

// refine(): the optimisation from a given hand. A synthesised hold grasp moved 2 cm away from
// the can and its fingers opened comes back into contact without penetrating; the energy
// falls; a hand already fitted stays close to where it was.
TEST(Synthesis, RefineBringsADisplacedGraspBackIntoContact) {
  const GraspSynthesizer synth(right_layer(), can(), fast_options(11, 1));
  const SynthesisResult good = synth.synthesise(Intent::Hold).at(0);
  ASSERT_TRUE(good.report.success) << good.report.failure;
  HandParams start = good.interaction.hand;
  const Eigen::Vector3d away = -good.report.approach * 0.02;  // back along the approach
  start.tsl += away;
  for (int i = 3; i < 48; ++i) start.pose[i] *= 0.5;
  const SynthesisResult r = synth.refine(Intent::Hold, start);
  SCOPED_TRACE(r.report.failure);
  EXPECT_LT(r.report.after.total(), r.report.before.total());
  EXPECT_LT(r.report.mean_target_distance_mm, 6.0);
  EXPECT_LE(r.report.penetration_depth_mm, 3.0);
  EXPECT_GE(r.report.contact_regions.size(), 4u);
  EXPECT_EQ(r.interaction.provenance.settings.at("refined_from_start"), true);
  // From the fitted grasp itself: little to do (it may slide a few mm along the surface).
  const SynthesisResult again = synth.refine(Intent::Hold, good.interaction.hand);
  EXPECT_LE(again.report.after.total(), again.report.before.total());
  EXPECT_LT((again.interaction.hand.tsl - good.interaction.hand.tsl).norm(), 0.01);
  HandParams left = start;
  left.side = hand::Side::Left;
  EXPECT_THROW(synth.refine(Intent::Hold, left), InvalidInputError);
}

namespace {

// Fingers (1 index, 2 middle) whose bones cross the opening, measured on the stored hand.
std::vector<int> fingers_through(const oak::Aperture& ap, const HandParams& h) {
  const hand::HandOutput out = pose_hand(right_layer(), h);
  std::vector<int> f;
  for (int finger = 0; finger < 5; ++finger)
    for (int b = 0; b < 3; ++b)
      if (oak::passes_through(ap, out.keypoints.row(1 + 4 * finger + b).transpose(),
                              out.keypoints.row(2 + 4 * finger + b).transpose())) {
        f.push_back(finger);
        break;
      }
  return f;
}

bool has(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

}  // namespace

TEST(Synthesis, MugUsePutsTheIndexAndMiddleFingersThroughTheHandle) {
  // Issue 18: as people drink from a mug, the index and middle fingers through the handle.
  // Measured (bench_synth_quality --categories mug --objects 4 --intents use): 23 of 24
  // grasps over two seeds; without the targets, the fist round the handle had the middle and
  // ring fingers through, or none.
  int grasps = 0, through = 0, through_without = 0;
  for (std::uint64_t seed : {0, 1}) {
    const oak::Object mug = oak::generate_object("mug", seed, {.id = "", .target_vertices = 5500});
    const oak::Aperture ap = oak::part_aperture(mug, oak::find_part(mug, "handle"));
    ASSERT_TRUE(ap.found);
    SynthesisOptions o;
    o.num_grasps = 3;
    o.seed = seed;
    SynthesisOptions off = o;
    off.fingers_through = false;
    const auto with = GraspSynthesizer(right_layer(), mug, o).synthesise(Intent::Use);
    const auto without = GraspSynthesizer(right_layer(), mug, off).synthesise(Intent::Use);
    for (const auto& r : with) {
      ++grasps;
      const auto f = fingers_through(ap, r.interaction.hand);
      EXPECT_EQ(f, r.report.fingers_through) << "the report agrees with the stored hand";
      EXPECT_EQ(r.interaction.provenance.settings.at("fingers_through").get<std::vector<int>>(), f);
      const bool both = has(f, 1) && has(f, 2);
      through += both;
      if (r.report.success) EXPECT_TRUE(both) << "a success has both fingers through";
      else EXPECT_FALSE(r.report.failure.empty());
      ASSERT_TRUE(r.report.metrics);
      EXPECT_LE(r.report.metrics->penetration_depth_cm, 0.3);
    }
    for (const auto& r : without) {
      const auto f = fingers_through(ap, r.interaction.hand);
      through_without += has(f, 1) && has(f, 2);
    }
  }
  EXPECT_GE(through, grasps - 1) << through << " of " << grasps;
  EXPECT_LT(through_without, through);
}

TEST(Synthesis, TriggerSprayerUsePutsTheIndexPadOnTheTrigger) {
  // Issue 18: the index finger's pad (its distal segment's anchors) on the trigger.
  const oak::Object sprayer = oak::generate_object("trigger sprayer", 0, {.id = "", .target_vertices = 4000});
  const int trigger = oak::find_part(sprayer, "trigger");
  std::vector<int> faces;
  for (int f = 0; f < sprayer.mesh.num_faces(); ++f) {
    int in = 0;
    for (int c = 0; c < 3; ++c) in += sprayer.mesh.labels[std::size_t(sprayer.mesh.F(f, c))] == trigger;
    if (in == 3) faces.push_back(f);
  }
  ASSERT_FALSE(faces.empty());
  geom::Mesh part;
  part.V = sprayer.mesh.V;
  part.F.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) part.F.row(Eigen::Index(i)) = sprayer.mesh.F.row(faces[i]);
  const geom::Bvh on_trigger(part);
  SynthesisOptions o;
  o.num_grasps = 3;
  const auto grasps = GraspSynthesizer(right_layer(), sprayer, o).synthesise(Intent::Use);
  int pads = 0;
  for (const auto& r : grasps) {
    const hand::HandOutput out = pose_hand(right_layer(), r.interaction.hand);
    const hand::RowMatXd anchors = hand::anchor_positions(right_layer().model(), out.verts);
    double nearest = 1e9;
    for (int a : hand::region_anchors()[5])  // index distal
      nearest = std::min(nearest, on_trigger.closest_point(anchors.row(a).transpose()).distance);
    pads += nearest * 1000 <= o.contact_distance_mm;
  }
  EXPECT_GE(pads, 2) << pads << " of 3 grasps with the index pad on the trigger";
}
