// Tink: contact mapping along a path of shapes, pose refinement and the transfer pipeline, on
// analytic shapes (spheres, boxes) whose answers are known, and once on a tiny DeepSdf.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geom/shapes.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/learn/learn.hpp"
#include "oakink/tink/transfer.hpp"
#include "tiny_deepsdf.hpp"
#include "testing/testing.hpp"

namespace oakink::tink {
namespace {

using geom::Vec3;

geom::Mesh sphere(double r, const Vec3& c = Vec3::Zero()) { return geom::shapes::make_uv_sphere(c, r, 32, 64); }

const hand::HandLayer& right_layer() {
  static const hand::HandLayer layer(hand::open_hand(hand::Side::Right));
  return layer;
}

// Some vertices of a mesh as contact points (region cycling 0..16, contactness 1).
ContactPoints some_vertices(const geom::Mesh& m, int step) {
  ContactPoints cp;
  std::vector<int> ids;
  for (int i = 1; i < m.num_vertices(); i += step) ids.push_back(i);
  cp.points.resize(Eigen::Index(ids.size()), 3);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    cp.points.row(Eigen::Index(k)) = m.V.row(ids[k]);
    cp.region.push_back(int(k % 17));
    cp.contactness.push_back(1.0);
  }
  return cp;
}

MappingOptions method(MappingMethod m) {
  MappingOptions o;
  o.method = m;
  o.surface_samples = 2000;
  return o;
}

// ------------------------------------------------------------------ mapping

TEST(TinkMapping, IdenticalShapesMapPointsToThemselves) {
  const geom::Mesh s = sphere(0.04);
  const geom::Mesh box = geom::shapes::make_box(Vec3(-0.05, -0.03, -0.02), Vec3(0.05, 0.03, 0.02));
  for (const geom::Mesh* m : {&s, &box}) {
    const ContactPoints src = some_vertices(*m, 3);
    for (MappingMethod mm : {MappingMethod::IcpNearest, MappingMethod::NearestOnly}) {
      MappingReport rep;
      const ContactPoints out = map_contact(src, *m, {*m, *m, *m}, *m, method(mm), &rep);
      ASSERT_EQ(out.size(), src.size());
      EXPECT_EQ(out.region, src.region);
      EXPECT_EQ(out.contactness, src.contactness);
      EXPECT_LT((out.points - src.points).cwiseAbs().maxCoeff(), 1e-9) << mapping_method_name(mm);
      EXPECT_EQ(rep.steps, 4);
      EXPECT_EQ(rep.icp_rms_mm.size(), mm == MappingMethod::IcpNearest ? 4u : 0u);
    }
  }
}

TEST(TinkMapping, ScaledSpherePathMapsToTheRadialProjection) {
  const double r0 = 0.03, r1 = 0.05;
  std::vector<geom::Mesh> path;
  for (int i = 1; i <= 5; ++i) path.push_back(sphere(r0 + (r1 - r0) * i / 6.0));
  const geom::Mesh src_mesh = sphere(r0), dst_mesh = sphere(r1);
  const ContactPoints src = some_vertices(src_mesh, 37);
  ASSERT_GT(src.size(), 20);
  for (MappingMethod mm : {MappingMethod::NearestOnly, MappingMethod::IcpNearest}) {
    const ContactPoints out = map_contact(src, src_mesh, path, dst_mesh, method(mm));
    // The closest point on a faceted sphere is the foot on the nearest facet, not the radial
    // point: each step shifts a point sideways by up to about facet size x (dr / r), ~0.25 mm
    // per step for 32 x 64 facets, 1.5 mm over the six steps. ICP adds a little: the rotation of a sphere is unobservable, so each
    // step turns the points by the noise of the sample correspondences.
    const double tol = mm == MappingMethod::NearestOnly ? 0.0015 : 0.0025;
    for (int i = 0; i < src.size(); ++i) {
      const Vec3 p = src.points.row(i).transpose();
      const Vec3 expected = p.normalized() * r1;
      EXPECT_LT((Vec3(out.points.row(i).transpose()) - expected).norm(), tol) << mapping_method_name(mm) << " " << i;
    }
  }
}

// The steps of the path are prepared side by side: the same mapping, bit for bit, for any
// thread count.
TEST(TinkMapping, ThreadsDoNotChangeTheMapping) {
  std::vector<geom::Mesh> path;
  for (int i = 1; i <= 5; ++i) path.push_back(sphere(0.03 + 0.004 * i));
  const geom::Mesh src_mesh = sphere(0.03), dst_mesh = sphere(0.055);
  const ContactPoints src = some_vertices(src_mesh, 37);
  MappingOptions o = method(MappingMethod::IcpNearest);
  MappingReport one, two;
  const ContactPoints a = map_contact(src, src_mesh, path, dst_mesh, o, &one);
  o.threads = 2;
  const ContactPoints b = map_contact(src, src_mesh, path, dst_mesh, o, &two);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(one.icp_rms_mm, two.icp_rms_mm);
  ASSERT_EQ(two.icp_rms_mm.size(), 6u);
  o.threads = 0;
  EXPECT_THROW(map_contact(src, src_mesh, path, dst_mesh, o), InvalidInputError);
}

TEST(TinkMapping, IcpFollowsATranslatedCopyWhereNearestNeighbourFails) {
  const Vec3 lo(-0.05, -0.03, -0.02), hi(0.05, 0.03, 0.02), shift(0.02, 0.012, 0.008);
  const geom::Mesh a = geom::shapes::make_box(lo, hi);
  const geom::Mesh b = geom::shapes::make_box(lo + shift, hi + shift);
  ContactPoints src;
  src.points.resize(3, 3);
  src.points << 0, 0, 0.02,  // centre of the top face
      0.05, 0.01, 0.0,        // on the +x face
      -0.02, -0.03, 0.01;     // on the -y face
  src.region = {2, 5, 16};
  src.contactness = {1, 0.5, 0.2};
  MappingOptions o = method(MappingMethod::IcpNearest);
  o.surface_samples = 4000;
  o.icp_iterations = 60;
  const ContactPoints icp = map_contact(src, a, {}, b, o);
  const ContactPoints nn = map_contact(src, a, {}, b, method(MappingMethod::NearestOnly));
  for (int i = 0; i < 3; ++i) {
    const Vec3 expected = src.points.row(i).transpose() + shift;
    EXPECT_LT((Vec3(icp.points.row(i).transpose()) - expected).norm(), 0.002) << i;
  }
  // Nearest neighbour puts the top-face centre on the top face straight above it: 23 mm off.
  EXPECT_GT((Vec3(nn.points.row(0).transpose()) - (Vec3(0, 0, 0.02) + shift)).norm(), 0.02);
  EXPECT_NEAR(nn.points(0, 2), 0.028, 1e-9);
}

TEST(TinkMapping, BadInputGivesClearErrors) {
  const geom::Mesh s = sphere(0.03);
  const ContactPoints src = some_vertices(s, 50);
  try {
    map_contact(src, s, {s, geom::Mesh{}}, s);
    FAIL() << "expected an error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("path shape 1 is empty"), std::string::npos) << e.what();
  }
  EXPECT_THROW(map_contact(src, geom::Mesh{}, {}, s), InvalidInputError);
  EXPECT_EQ(parse_mapping_method("nn"), MappingMethod::NearestOnly);
  EXPECT_EQ(parse_mapping_method(mapping_method_name(MappingMethod::IcpNearest)), MappingMethod::IcpNearest);
  EXPECT_THROW(parse_mapping_method("rigid"), InvalidInputError);
}

TEST(TinkMapping, ContactPointsKeepOnlyTheVerticesInContact) {
  const geom::Mesh s = sphere(0.03);
  ink::ContactMap map;
  map.region.assign(std::size_t(s.num_vertices()), -1);
  map.contactness.assign(std::size_t(s.num_vertices()), 0.0);
  map.anchor.assign(std::size_t(s.num_vertices()), -1);
  map.anchor_distance_m.assign(std::size_t(s.num_vertices()), 1.0);
  map.region[5] = 2, map.contactness[5] = 0.7, map.anchor[5] = 3;
  map.region[9] = 16, map.contactness[9] = 0.1, map.anchor[9] = 6;
  const ContactPoints cp = contact_points(s, map);
  ASSERT_EQ(cp.size(), 2);
  EXPECT_EQ(cp.region, (std::vector<int>{2, 16}));
  EXPECT_EQ(cp.anchor, (std::vector<int>{3, 6}));
  EXPECT_EQ(cp.contactness, (std::vector<double>{0.7, 0.1}));
  EXPECT_EQ(Vec3(cp.points.row(1).transpose()), s.vertex(9));
  map.region.pop_back();
  EXPECT_THROW(contact_points(s, map), InvalidInputError);
}

// ------------------------------------------------------------------ refinement

// A gently curled hand within the joint limits (so the anatomy term is zero at it).
ink::HandParams curled_hand() {
  const hand::Anatomy anatomy(right_layer().model());
  Eigen::Matrix<double, 45, 1> angles = Eigen::Matrix<double, 45, 1>::Zero();
  for (int j = 1; j < 16; ++j) angles[3 * (j - 1) + 2] = 0.3;  // 17 degrees of bend everywhere
  ink::HandParams p;
  p.pose = anatomy.pose_from_angles(angles, Vec3(0.1, -0.2, 0.05));
  p.tsl = Vec3(0.01, 0.02, -0.01);
  return p;
}

// One contact point exactly at every anchor of the hand.
ContactPoints anchors_as_contact(const ink::HandParams& p) {
  const hand::HandOutput out = ink::pose_hand(right_layer(), p);
  const hand::RowMatXd A = hand::anchor_positions(right_layer().model(), out.verts);
  ContactPoints cp;
  cp.points = A;
  for (int a = 0; a < hand::kNumAnchors; ++a) {
    cp.region.push_back(hand::anchor_region(a));
    cp.contactness.push_back(1.0);
    cp.anchor.push_back(a);
  }
  return cp;
}

// A box far from the hand: the SDF grid exists, nothing penetrates.
geom::Mesh far_box() { return geom::shapes::make_box(Vec3(0.6, 0.6, 0.6), Vec3(0.65, 0.64, 0.63)); }

// These cases place the contact at the anchors themselves, not on the target's surface, so
// they test eq. 4 as written (targets = the contactness-weighted centroids, not moved onto the
// target surface).
RefineOptions fast_refine() {
  RefineOptions o;
  o.sdf_pitch_m = 0.003;
  o.centroids_on_surface = false;
  return o;
}

TEST(TinkRefine, DisplacedHandReturnsToItsContact) {
  const ink::HandParams truth = curled_hand();
  const ContactPoints contact = anchors_as_contact(truth);
  ink::HandParams init = truth;
  init.tsl += Vec3(0.012, -0.009, 0.007);  // neither root nor translation is regularised
  init.pose.head<3>() += Vec3(0.08, 0.05, -0.06);
  const Refiner refiner(right_layer(), far_box(), fast_refine());
  RefineReport rep;
  const ink::HandParams out = refiner.refine(init, contact, &rep);
  EXPECT_GT(rep.contact_error_mm_before, 10.0);
  EXPECT_LT(rep.contact_error_mm_after, 0.05);
  EXPECT_LT((out.tsl - truth.tsl).norm(), 1e-4);
  EXPECT_LT((out.pose - truth.pose).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_LT(rep.after.total(), rep.before.total());
  EXPECT_LT(rep.after.contact, 1e-3 * rep.before.contact);
  EXPECT_EQ(rep.penetration_mm_after, 0.0);
  EXPECT_GT(rep.iterations, 0);
  EXPECT_EQ(rep.solver, "lm");
  EXPECT_FALSE(rep.termination.empty());
  // Deterministic.
  RefineReport again;
  EXPECT_EQ(refiner.refine(init, contact, &again), out);
  EXPECT_EQ(again.iterations, rep.iterations);
  // The Adam baseline on the same objective also gets closer (more slowly).
  RefineReport adam;
  refiner.refine_adam(init, contact, &adam);
  EXPECT_EQ(adam.iterations, 1500);
  EXPECT_EQ(adam.solver, "adam");
  EXPECT_NEAR(adam.before.total(), rep.before.total(), 1e-12);
  EXPECT_LT(adam.after.total(), 0.5 * adam.before.total());
  EXPECT_LT(adam.contact_error_mm_after, rep.contact_error_mm_before);
  // energy() agrees with the report.
  double err = 0;
  const RefineEnergy e = refiner.energy(out, init, contact, &err);
  EXPECT_NEAR(e.total(), rep.after.total(), 1e-12);
  EXPECT_NEAR(err, rep.contact_error_mm_after, 1e-9);
}

TEST(TinkRefine, HandPushedIntoABoxComesOut) {
  // A flat hand (palm towards -y) resting 0.5 mm above a box; the contact is its own anchors.
  const ink::HandParams truth;
  const hand::HandOutput out0 = ink::pose_hand(right_layer(), truth);
  const Vec3 lo = out0.verts.colwise().minCoeff().transpose(), hi = out0.verts.colwise().maxCoeff().transpose();
  const double top = lo.y() - 0.0005;
  const geom::Mesh box = geom::shapes::make_box(Vec3(lo.x() - 0.02, top - 0.05, lo.z() - 0.02),
                                                Vec3(hi.x() + 0.02, top, hi.z() + 0.02));
  const ContactPoints contact = anchors_as_contact(truth);
  // Pushed 8 mm down into the box.
  ink::HandParams init = truth;
  init.tsl.y() -= 0.008;
  const Refiner refiner(right_layer(), box, fast_refine());
  RefineReport rep;
  const ink::HandParams res = refiner.refine(init, contact, &rep);
  EXPECT_GT(rep.penetration_mm_before, 7.0);
  EXPECT_LT(rep.penetration_mm_after, 0.5);
  EXPECT_LT(rep.after.penetration, 1e-3 * rep.before.penetration);
  EXPECT_LT(rep.after.total(), 0.01 * rep.before.total());
  EXPECT_NEAR(res.tsl.y(), truth.tsl.y(), 0.0005);  // back up where it was
  EXPECT_LT(rep.contact_error_mm_after, 0.5);
}

TEST(TinkRefine, PenetrationContinuationPushesFurtherAgainstTheContact) {
  // The contact asks for the hand 8 mm inside a box (its own anchors, pushed down): contact and
  // penetration disagree, and a continuation {1, 16} ends less deep than a plain solve.
  const ink::HandParams truth;
  const hand::HandOutput out0 = ink::pose_hand(right_layer(), truth);
  const Vec3 lo = out0.verts.colwise().minCoeff().transpose(), hi = out0.verts.colwise().maxCoeff().transpose();
  const geom::Mesh box = geom::shapes::make_box(Vec3(lo.x() - 0.02, lo.y() - 0.05, lo.z() - 0.02),
                                                Vec3(hi.x() + 0.02, lo.y() + 0.008, hi.z() + 0.02));
  const ContactPoints contact = anchors_as_contact(truth);
  RefineOptions plain = fast_refine();
  RefineReport rep_plain;
  Refiner(right_layer(), box, plain).refine(truth, contact, &rep_plain);
  RefineOptions cont = plain;
  cont.penetration_continuation = {1, 16};
  RefineReport rep_cont;
  Refiner(right_layer(), box, cont).refine(truth, contact, &rep_cont);
  ASSERT_GT(rep_plain.penetration_mm_after, 0.5) << "the case needs a plain solve that stays inside";
  EXPECT_LT(rep_cont.penetration_mm_after, 0.5 * rep_plain.penetration_mm_after);
  EXPECT_GT(rep_cont.contact_error_mm_after, rep_plain.contact_error_mm_after);  // the price
  EXPECT_GT(rep_cont.iterations, rep_plain.iterations);
  // Nothing to push out: the later stage is skipped and the result is the plain one.
  RefineReport far_plain, far_cont;
  const ink::HandParams init = curled_hand();
  const ContactPoints c = anchors_as_contact(init);
  EXPECT_EQ(Refiner(right_layer(), far_box(), plain).refine(init, c, &far_plain),
            Refiner(right_layer(), far_box(), cont).refine(init, c, &far_cont));
  EXPECT_EQ(far_cont.iterations, far_plain.iterations);
  RefineOptions bad = plain;
  bad.penetration_continuation = {1, 0};
  EXPECT_THROW(Refiner(right_layer(), box, bad), InvalidInputError);
}

TEST(TinkRefine, SmallObjectInsideThePalmIsFeltAndPushedOut) {
  // A 3 mm ball inside the flat hand's palm: no hand vertex is inside the ball, so eq. 6 on
  // the hand vertices alone sees nothing; the object-in-hand term does, and moves the hand off.
  const ink::HandParams truth;
  const geom::Mesh hand = ink::hand_mesh(right_layer(), truth);
  geom::MatX3d centre(1, 3);
  centre.row(0) = hand.V.colwise().mean();
  const double depth = -geom::signed_distance(hand, centre)[0];
  ASSERT_GT(depth, 0.005) << "the test needs the mean vertex inside the hand by more than the ball";
  const geom::Mesh ball = sphere(0.003, centre.row(0).transpose());
  const ContactPoints contact = anchors_as_contact(truth);

  RefineOptions off = fast_refine();
  off.object_penetration_weight = 0;
  RefineReport rep_off;
  const ink::HandParams same = Refiner(right_layer(), ball, off).refine(truth, contact, &rep_off);
  EXPECT_EQ(rep_off.before.penetration, 0.0);
  EXPECT_LT(rep_off.contact_error_mm_after, 1e-3);  // nothing moves it
  EXPECT_LT((same.tsl - truth.tsl).norm(), 1e-6);

  RefineOptions on = fast_refine();
  on.object_penetration_weight = 2.0;  // off by default (the paper's eq. 6)
  on.object_samples = 400;
  on.contact_weight = 0.05;  // a weak pull back to the contact, so the ball can leave
  RefineReport rep;
  const ink::HandParams moved = Refiner(right_layer(), ball, on).refine(truth, contact, &rep);
  EXPECT_GT(rep.before.penetration, 0.0);
  EXPECT_LT(rep.after.penetration, 0.01 * rep.before.penetration) << rep.termination;
  EXPECT_EQ(rep.termination.rfind("converged", 0), 0u) << rep.termination;
  // The ball is out of the moved hand (within the sampling's resolution).
  const geom::Mesh moved_hand = ink::hand_mesh(right_layer(), moved);
  EXPECT_GT(geom::signed_distance(moved_hand, centre)[0], 0.0015);
}

TEST(TinkRefine, RefineFromAddsTheObjectTermToARefinerWithoutIt) {
  // The selection's second candidate: the same solve as a refiner whose options have the
  // weight, from the start given, with the prior and contact pairing of the source hand.
  const ink::HandParams truth;
  const geom::Mesh hand = ink::hand_mesh(right_layer(), truth);
  const geom::Mesh ball = sphere(0.003, hand.V.colwise().mean().transpose());
  const ContactPoints contact = anchors_as_contact(truth);
  RefineOptions off = fast_refine();
  off.object_penetration_weight = 0;
  off.object_samples = 400;
  off.contact_weight = 0.05;
  RefineOptions on = off;
  on.object_penetration_weight = 2.0;
  RefineReport rep_on, rep_from;
  const ink::HandParams a = Refiner(right_layer(), ball, on).refine(truth, contact, &rep_on);
  const Refiner without(right_layer(), ball, off);
  const ink::HandParams b = without.refine_from(truth, truth, contact, 2.0, 1.0, &rep_from);
  EXPECT_EQ(a, b);
  EXPECT_EQ(rep_on.iterations, rep_from.iterations);
  EXPECT_GT(rep_from.before.penetration, 0.0);
  // Weight 0 from the source hand is refine() itself; a bad weight is refused.
  EXPECT_EQ(without.refine_from(truth, truth, contact, 0.0), without.refine(truth, contact));
  EXPECT_THROW(without.refine_from(truth, truth, contact, -1.0), InvalidInputError);
  RefineOptions none = off;
  none.object_samples = 0;
  EXPECT_THROW(Refiner(right_layer(), ball, none).refine_from(truth, truth, contact, 2.0), InvalidInputError);
}

TEST(TinkRefine, BadInputGivesClearErrors) {
  const Refiner refiner(right_layer(), far_box(), fast_refine());
  const ink::HandParams p = curled_hand();
  EXPECT_THROW(refiner.refine(p, ContactPoints{}), InvalidInputError);
  ContactPoints c = anchors_as_contact(p);
  c.region[3] = 17;
  try {
    refiner.refine(p, c);
    FAIL() << "expected an error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("region 17"), std::string::npos) << e.what();
  }
  ink::HandParams left = p;
  left.side = hand::Side::Left;
  EXPECT_THROW(refiner.refine(left, anchors_as_contact(p)), InvalidInputError);
  RefineOptions bad;
  bad.sdf_pitch_m = 0;
  EXPECT_THROW(Refiner(right_layer(), far_box(), bad), InvalidInputError);
  EXPECT_THROW(Refiner(right_layer(), geom::Mesh{}, {}), InvalidInputError);
}

// ------------------------------------------------------------------ transfer

// Centre of the palm anchors (regions 15, 16) of a posed right hand (m).
Vec3 palm_centre(const ink::HandParams& hand) {
  const hand::HandOutput out = ink::pose_hand(right_layer(), hand);
  const hand::RowMatXd A = hand::anchor_positions(right_layer().model(), out.verts);
  Vec3 palm = Vec3::Zero();
  int n = 0;
  for (int a = 0; a < hand::kNumAnchors; ++a)
    if (hand::anchor_region(a) >= 15) palm += A.row(a).transpose(), ++n;
  return palm / n;
}

// A flat hand whose palm rests 2 mm above a sphere of radius r at the origin.
ink::Interaction palm_on_sphere(double r) {
  ink::Interaction in;
  in.id = "src/0";
  in.category = "ball";
  in.object_id = "ball-small";
  in.intent = ink::Intent::Hold;
  in.hand.tsl = Vec3(0, r + 0.002, 0) - palm_centre(in.hand);
  return in;
}

// The flat hand on a 3 cm sphere, carried to a 4.5 cm one along four spheres between.
struct SpherePair {
  double r0 = 0.03, r1 = 0.045;
  ink::Interaction src = palm_on_sphere(r0);
  geom::Mesh a = sphere(r0), b = sphere(r1);
  std::vector<geom::Mesh> path = [this] {
    std::vector<geom::Mesh> p;
    for (int i = 1; i <= 4; ++i) p.push_back(sphere(r0 + (r1 - r0) * i / 5.0));
    return p;
  }();
};

// The sphere pair with what a selection needs: the target's evaluator (gravity -z, as a
// repository's), the pair's mapper, and a refiner with the options' refinement.
struct SelectCase {
  SpherePair pair;
  ink::HandLayers layers{&right_layer(), nullptr};
  metrics::GraspEvaluator evaluator;
  ContactMapper mapper;
  Refiner refiner;
  static metrics::MetricsOptions z_down() {
    metrics::MetricsOptions mo;
    mo.simulation.gravity = Vec3(0, 0, -9.8);
    return mo;
  }
  explicit SelectCase(const TransferOptions& o)
      : evaluator(pair.b, z_down()), mapper(pair.a, pair.path, pair.b, o.mapping),
        refiner(right_layer(), pair.b, o.refine) {}
  // The transfer of the pair's grasp; with_selection: given the evaluator.
  TransferResult run(const TransferOptions& o, bool with_selection = true) const {
    return transfer(layers, pair.src, pair.a, mapper, refiner, 0, "ball-large", "dst/0", o,
                    with_selection ? &evaluator : nullptr);
  }
  metrics::GraspMetrics measure(const ink::HandParams& h) const {
    return evaluator.evaluate(ink::hand_mesh(right_layer(), h));
  }
  // The source hand moved `metres` away from the ball's centre (the origin; negative: into it).
  ink::HandParams moved_out(double metres) const {
    const geom::Mesh h = ink::hand_mesh(right_layer(), pair.src.hand);
    ink::HandParams out = pair.src.hand;
    out.tsl += metres * Vec3(h.V.colwise().mean().transpose().normalized());
    return out;
  }
  // Options for the re-solve's tests: tried on every transfer, no squeezes.
  static TransferOptions resolve_options() {
    TransferOptions o;
    o.refine.sdf_pitch_m = 0.003;
    o.refine.object_samples = 1000;
    o.select.squeeze_deg = {};
    o.select.object_term_above_cm3 = 0;
    return o;
  }
};

void expect_transferred(const TransferResult& res, const ink::Interaction& src) {
  const ink::Interaction& in = res.interaction;
  EXPECT_NO_THROW(ink::validate(in));
  EXPECT_EQ(in.id, "dst/0");
  EXPECT_EQ(in.object_id, "ball-large");
  EXPECT_EQ(in.intent, src.intent);
  EXPECT_EQ(in.hand.side, src.hand.side);
  EXPECT_EQ(in.provenance.kind, ink::ProvenanceKind::Transferred);
  EXPECT_EQ(in.provenance.source_interaction, src.id);
  EXPECT_EQ(in.provenance.settings.at("tink"), kTinkVersion);
  EXPECT_EQ(in.provenance.settings.at("options").at("mapping").at("method"), "icp+nn");
  EXPECT_TRUE(in.provenance.settings.at("timings").contains("refine_s"));
  EXPECT_GT(res.mapped.size(), 10);
}

TEST(TinkTransfer, AnalyticPathMovesTheHandOntoALargerSphere) {
  SpherePair pair;
  auto& [r0, r1, src, a, b, path] = pair;
  path.push_back(geom::Mesh{});  // a code that decoded to nothing is skipped
  const ink::HandLayers layers{&right_layer(), nullptr};
  TransferOptions o;
  o.refine.sdf_pitch_m = 0.003;
  const TransferResult res = transfer(layers, src, a, path, b, "ball-large", "dst/0", o);
  expect_transferred(res, src);
  EXPECT_EQ(res.interaction.provenance.settings.at("path_shapes_empty"), 1);
  // The mapped contact is on the target sphere.
  for (int i = 0; i < res.mapped.size(); ++i) EXPECT_NEAR(res.mapped.points.row(i).norm(), r1, 0.0005);
  // Direct copy would sink 13 mm into the larger sphere; the transfer lifts the hand out.
  EXPECT_GT(res.refine.penetration_mm_before, 10.0);
  EXPECT_LT(res.refine.penetration_mm_after, 3.0);
  // The contact error compares anchors with the contactness-weighted centroids of their mapped
  // patches, which lie under a curved surface: the source grasp on its own sphere has such an
  // error too; on the 1.5 x larger sphere the patches (and their sagitta) scale by 1.5.
  double self_error = 0;
  const Refiner on_source(right_layer(), a, o.refine);
  on_source.energy(src.hand, src.hand, contact_points(a, ink::interaction_contact(layers, src, a)), &self_error);
  EXPECT_GT(self_error, 5.0);
  EXPECT_LT(res.refine.contact_error_mm_after, 1.5 * self_error);
  EXPECT_LT(res.refine.after.total(), res.refine.before.total());
  // The palm, which sat 2 mm above the smaller sphere, is lifted onto the larger one: by more
  // than half the 15 mm difference of the radii (10.7 mm measured; its anchors' centre lies
  // under the curved palm surface) and not beyond it. Not the translation alone: the
  // refinement also turns the wrist, and the root joint is not the palm. The bounds are wide
  // on purpose: an earlier bound on tsl.y (> 8 mm, 8.6 measured here) failed on another CPU,
  // where Eigen blocked a matrix product differently (now fixed: EIGEN_NO_CPUID).
  const double rise = palm_centre(res.interaction.hand).norm() - palm_centre(src.hand).norm();
  EXPECT_GT(rise, 0.0075);
  EXPECT_LT(rise, 0.020);
  // No contact on the source: a clear error.
  ink::Interaction away = src;
  away.hand.tsl.y() += 0.5;
  EXPECT_THROW(transfer(layers, away, a, path, b, "ball-large", "dst/0", o), InvalidInputError);
  EXPECT_THROW(transfer(layers, src, a, path, b, "", "dst/0", o), InvalidInputError);
}

TEST(TinkSelect, SqueezeClosesTheFingersOnly) {
  const hand::Anatomy anatomy(right_layer().model());
  ink::HandParams h = curled_hand();
  h.tsl = Vec3(0.01, 0.02, 0.03);
  const ink::HandParams s = squeeze_fingers(anatomy, h, 2.0);
  EXPECT_EQ(s.tsl, h.tsl);
  EXPECT_EQ(s.shape, h.shape);
  EXPECT_EQ(s.pose.head<3>(), h.pose.head<3>());
  const auto a = anatomy.pose_angles(h.pose), b = anatomy.pose_angles(s.pose);
  for (int j = 1; j <= 15; ++j) {
    const double bend = (j >= 13 ? 1.0 : 2.0) * std::numbers::pi / 180;  // the thumb (13-15) by half
    EXPECT_NEAR(b[(j - 1) * 3 + 2] - a[(j - 1) * 3 + 2], bend, 1e-9) << "joint " << j;
    EXPECT_NEAR(b[(j - 1) * 3], a[(j - 1) * 3], 1e-9) << "twist of joint " << j;
    EXPECT_NEAR(b[(j - 1) * 3 + 1], a[(j - 1) * 3 + 1], 1e-9) << "spread of joint " << j;
  }
  EXPECT_EQ(squeeze_fingers(anatomy, h, 0.0), h);
}

TEST(TinkSelect, AFailingTransferIsSqueezedAndTheBestCandidateKept) {
  TransferOptions o;
  o.refine.sdf_pitch_m = 0.003;
  o.select.squeeze_deg = {1.0, 2.0, 4.0};
  const SelectCase c(o);
  const TransferResult plain = c.run(o, false);
  EXPECT_FALSE(plain.selection.has_value());
  EXPECT_EQ(plain.interaction.provenance.settings.at("select"), "off");
  auto measure = [&](const ink::HandParams& h) { return c.measure(h); };
  // Everything passes: the refined hand is kept, measured once.
  o.select.filter = {1e9, 1e9};
  const TransferResult easy = c.run(o);
  EXPECT_EQ(easy.interaction.hand, plain.interaction.hand);
  ASSERT_TRUE(easy.selection.has_value());
  EXPECT_EQ(easy.selection->candidates_measured, 1);
  EXPECT_EQ(easy.selection->squeeze_deg, 0.0);
  EXPECT_EQ(easy.selection->hand, plain.interaction.hand);
  EXPECT_DOUBLE_EQ(easy.selection->metrics.sim_displacement_cm, measure(plain.interaction.hand).sim_displacement_cm);
  // Nothing passes: every squeeze is measured and the lowest score kept, with its metrics
  // (the object-in-hand candidate has its own test).
  o.select.filter = {-1, -1};
  o.select.object_penetration_weight = 0;
  const TransferResult hard = c.run(o);
  ASSERT_TRUE(hard.selection.has_value());
  EXPECT_EQ(hard.selection->candidates_measured, 4);
  const hand::Anatomy anatomy(right_layer().model());
  double best = metrics::candidate_score(measure(plain.interaction.hand), o.select.filter), best_deg = 0;
  for (double deg : o.select.squeeze_deg) {
    const double score = metrics::candidate_score(measure(squeeze_fingers(anatomy, plain.interaction.hand, deg)),
                                                  o.select.filter);
    if (score < best) best = score, best_deg = deg;
  }
  EXPECT_EQ(hard.selection->squeeze_deg, best_deg);
  EXPECT_EQ(hard.interaction.hand, squeeze_fingers(anatomy, plain.interaction.hand, best_deg));
  EXPECT_DOUBLE_EQ(metrics::candidate_score(hard.selection->metrics, o.select.filter), best);
  EXPECT_EQ(hard.interaction.provenance.settings.at("select").at("squeeze_deg"), best_deg);
  EXPECT_EQ(hard.interaction.provenance.settings.at("select").at("candidates_measured"), 4);
}

TEST(TinkSelect, AVolumeAboveTheThresholdGetsTheObjectTermCandidate) {
  // A transfer with more intersection volume than object_term_above_cm3 (or deeper than
  // object_term_deeper_cm) is refined again from the source hand with the object-in-hand term
  // and eq. 6 weighted up (Refiner::refine_from), measured, and the better of the two by
  // candidate_score kept; below both thresholds it is not tried.
  TransferOptions o;
  o.refine.sdf_pitch_m = 0.003;
  o.refine.object_samples = 1000;
  o.select.squeeze_deg = {};
  o.select.filter = {1e9, 1e9};  // everything passes: only the volume decides
  const SelectCase c(o);
  const TransferResult plain = c.run(o, false);
  const metrics::GraspMetrics m0 = c.measure(plain.interaction.hand);
  ASSERT_GT(m0.intersection_volume_cm3, 0.0) << "the case needs a refined hand that holds some of the ball";
  o.select.object_term_above_cm3 = 1e9;
  o.select.object_term_deeper_cm = 1e9;
  const TransferResult below = c.run(o);
  EXPECT_EQ(below.selection->candidates_measured, 1);
  EXPECT_FALSE(below.selection->object_term);
  o.select.object_term_above_cm3 = 0;
  const TransferResult above = c.run(o);
  ASSERT_TRUE(above.selection.has_value());
  RefineReport rr;
  const ink::HandParams again = c.refiner.refine_from(c.pair.src.hand, c.pair.src.hand, above.mapped, 2.0, 16.0, &rr);
  const metrics::GraspMetrics m1 = c.measure(again);
  double copy_mm = 0;
  c.refiner.energy(c.pair.src.hand, c.pair.src.hand, above.mapped, &copy_mm);
  EXPECT_DOUBLE_EQ(above.selection->object_term_contact_mm, rr.contact_error_mm_after);
  EXPECT_EQ(below.selection->object_term_contact_mm, -1.0);
  // Kept when it scores better and stays nearer the mapped contact than the copy.
  const bool near = rr.contact_error_mm_after <= copy_mm;
  EXPECT_EQ(above.selection->candidates_measured, near ? 2 : 1) << "measured only when near the mapped contact";
  const bool second = near && metrics::candidate_score(m1, o.select.filter) < metrics::candidate_score(m0, o.select.filter);
  EXPECT_EQ(above.selection->object_term, second);
  EXPECT_EQ(above.interaction.hand, second ? again : plain.interaction.hand);
  EXPECT_EQ(above.interaction.provenance.settings.at("select").at("object_term"), second);
  EXPECT_LT(m1.intersection_volume_cm3, m0.intersection_volume_cm3) << "the term pushes the ball out of the hand";
  o.select.object_term_above_cm3 = -1;
  EXPECT_THROW(c.run(o), InvalidInputError);
}

TEST(TinkSelect, AReSolveNearerTheMappedContactThanItsStartIsKeptWhenItScoresBetter) {
  // The guard's other side: the re-solved candidate is considered when it ends no farther
  // from the mapped contact than the hand it starts from (the unrefined copy), and kept when it
  // scores better. Here the copy starts 2 cm off the ball, so the solve comes nearer, and the
  // refined hand given to the selection sits 1 cm inside the ball.
  const TransferOptions o = SelectCase::resolve_options();
  const SelectCase c(o);
  const TransferResult plain = c.run(o, false);  // its mapped contact
  const ink::HandParams start = c.moved_out(0.02), deep = c.moved_out(-0.01);
  const Rerefine again{c.refiner, start, plain.mapped};
  const Selection sel = select_by_metrics(right_layer(), deep, c.evaluator, o.select, &again);
  RefineReport rr;
  const ink::HandParams solved = c.refiner.refine_from(start, start, plain.mapped, 2.0, 16.0, &rr);
  double copy_mm = 0;
  c.refiner.energy(start, start, plain.mapped, &copy_mm);
  ASSERT_LE(rr.contact_error_mm_after, copy_mm) << "the case needs a solve that ends nearer the contact than its start";
  EXPECT_DOUBLE_EQ(sel.object_term_contact_mm, rr.contact_error_mm_after);
  EXPECT_EQ(sel.candidates_measured, 2);
  const metrics::GraspMetrics m_deep = c.measure(deep), m_solved = c.measure(solved);
  ASSERT_LT(metrics::candidate_score(m_solved, o.select.filter), metrics::candidate_score(m_deep, o.select.filter))
      << "the case needs a re-solve that scores better than the hand inside the ball";
  EXPECT_TRUE(sel.object_term);
  EXPECT_EQ(sel.hand, solved);
  EXPECT_DOUBLE_EQ(sel.metrics.intersection_volume_cm3, m_solved.intersection_volume_cm3);
  // Without a Rerefine, the hand inside the ball is all there is.
  const Selection alone = select_by_metrics(right_layer(), deep, c.evaluator, o.select);
  EXPECT_FALSE(alone.object_term);
  EXPECT_EQ(alone.hand, deep);
  EXPECT_EQ(alone.object_term_contact_mm, -1.0);
}

TEST(TinkSelect, AReSolveFartherFromTheContactIsConsideredOnlyForAHandSunkPastTheFilter) {
  // The copy of the source hand on the larger ball: its re-solve ends farther from the mapped
  // contact (14.1 against 7.2 mm measured), so it is refused, unless the refined hand is deeper
  // than the filter allows (here 1 cm inside the ball): no grasp either, and then it is measured.
  TransferOptions o = SelectCase::resolve_options();
  const SelectCase c(o);
  const TransferResult plain = c.run(o, false);
  const ink::HandParams deep = c.moved_out(-0.01);
  const ink::HandParams& start = c.pair.src.hand;
  RefineReport rr;
  const ink::HandParams solved = c.refiner.refine_from(start, start, plain.mapped, 2.0, 16.0, &rr);
  double copy_mm = 0;
  c.refiner.energy(start, start, plain.mapped, &copy_mm);
  ASSERT_GT(rr.contact_error_mm_after, copy_mm) << "the case needs a solve that ends farther from the contact";
  const metrics::GraspMetrics m_deep = c.measure(deep);
  ASSERT_GT(m_deep.penetration_depth_cm, o.select.filter.max_penetration_cm) << "the case needs a sunk hand";
  const Rerefine again{c.refiner, start, plain.mapped};
  const Selection sunk = select_by_metrics(right_layer(), deep, c.evaluator, o.select, &again);
  EXPECT_EQ(sunk.candidates_measured, 2);
  const bool better = metrics::candidate_score(c.measure(solved), o.select.filter) <
                      metrics::candidate_score(m_deep, o.select.filter);
  EXPECT_TRUE(better) << "out of the ball scores better than 1 cm inside it";
  EXPECT_EQ(sunk.object_term, better);
  EXPECT_EQ(sunk.hand, better ? solved : deep);
  o.select.filter.max_penetration_cm = 1e9;  // the same hand, now within the filter's limit
  const Selection within = select_by_metrics(right_layer(), deep, c.evaluator, o.select, &again);
  EXPECT_EQ(within.candidates_measured, 1);
  EXPECT_FALSE(within.object_term);
  EXPECT_EQ(within.hand, deep);
  EXPECT_DOUBLE_EQ(within.object_term_contact_mm, rr.contact_error_mm_after);
}

TEST(TinkTransfer, LearnedPathFromATinyDeepSdfIsCached) {
  const geom::Mesh a = sphere(0.03), b = sphere(0.045);
  const learn::Normalization norm = learn::category_normalization({&a, &b});
  learn::SampleOptions so;
  so.count = 6000;
  const std::vector<learn::SdfSamples> samples = {learn::sample_sdf(a, norm, so, "ball-small"),
                                                  learn::sample_sdf(b, norm, so, "ball-large")};
  learn::DeepSdf model(testing::tiny_decoder(), 3);
  model.train(samples, norm, testing::tiny_training());

  const ink::Interaction src = palm_on_sphere(0.03);
  const ink::HandLayers layers{&right_layer(), nullptr};
  TransferOptions o;
  o.refine.sdf_pitch_m = 0.003;
  o.path.count = 3;
  o.path.reconstruct.resolution = 24;
  o.path.cache_dir = testing::temp_dir();
  const TransferResult res = transfer(layers, model, src, a, model.code(0), b, model.code(1), "ball-large", "dst/0", o);
  expect_transferred(res, src);
  EXPECT_FALSE(res.path_from_cache);
  EXPECT_GT(res.path_seconds, 0.0);
  EXPECT_EQ(res.interaction.provenance.settings.at("path_shapes"), 3);
  EXPECT_LT(res.refine.penetration_mm_after, res.refine.penetration_mm_before);
  EXPECT_LT(res.refine.penetration_mm_after, 3.0);
  const TransferResult again = transfer(layers, model, src, a, model.code(0), b, model.code(1), "ball-large", "dst/0", o);
  EXPECT_TRUE(again.path_from_cache);
  EXPECT_EQ(again.interaction.hand, res.interaction.hand);
  EXPECT_THROW(transfer(layers, model, src, a, {1.f}, b, model.code(1), "ball-large", "dst/0", o), InvalidInputError);
}

}  // namespace
}  // namespace oakink::tink
