// The GrabNet / OakInk training losses (losses.hpp, GENERATION.md section 2) on cases small
// enough to work out by hand: a 4-vertex tetrahedral "hand", 5 object points placed so that
// each o2h weight (0.1 far, 1 in the band, 1.5 inside, overriding 0.1) occurs, known nearest
// neighbours and distances; the edges and contact weights the losses need; and, when
// python3 imports torch, a PyTorch transcription of GrabNet's loss code on a larger random
// case (make_reference_losses.py).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "testing/npy_fixtures.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/gen/losses.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/hand/open_hand.hpp"
#include "testing/testing.hpp"

namespace oakink::gen {
namespace {

constexpr double kA = 0.06;  // tetrahedron edge along the axes (m)

// v0 at the origin, v1..v3 on the axes; faces outward, so the vertex normals are
// -(1, 1, 1)/sqrt 3 at v0 and the axes at v1..v3.
geom::MatX3d tetrahedron() {
  geom::MatX3d v(4, 3);
  v << 0, 0, 0, kA, 0, 0, 0, kA, 0, 0, 0, kA;
  return v;
}
geom::MatX3i tetrahedron_faces() {
  geom::MatX3i f(4, 3);
  f << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return f;
}

// The prediction: the ground truth moved by (0.03, 0, 0) m.
geom::MatX3d shifted(const geom::MatX3d& v) {
  geom::MatX3d s = v;
  s.col(0).array() += 0.03;
  return s;
}

geom::MatX3d object_points() {
  geom::MatX3d p(5, 3);
  p << 0.12, 0, 0,        // p0: far outside both hands (beyond v1)
      0, 0.065, 0,        // p1: 5 mm above the ground truth's v2 (in the band)
      0.004, 0.004, 0.004,  // p2: inside the ground truth, 6.9 mm from v0 (below the band)
      0.002, 0.002, 0.002,  // p3: inside the ground truth, 3.5 mm from v0 (in the band)
      0.08, 0.002, 0.002;   // p4: 2 cm beyond the ground truth's v1, behind the prediction's v1
  return p;
}

double norm3(double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); }

const Eigen::Vector4d kW(0.2, 0.5, 0.8, 1.0);  // contact weights of v0..v3

// The distances, nearest neighbours worked out by hand (see object_points).
struct Expected {
  Eigen::Vector4d h2o_gt, h2o;
  Eigen::Matrix<double, 5, 1> o2h_gt, o2h, c;
};
Expected expected() {
  Expected e;
  e.h2o_gt << norm3(0.002, 0.002, 0.002),  // v0 -> p3
      norm3(0.02, 0.002, 0.002),            // v1 -> p4
      0.005,                                // v2 -> p1
      norm3(0.004, 0.004, 0.056);           // v3 -> p2
  e.h2o << norm3(0.026, 0.004, 0.004),      // v0' = (0.03, 0, 0) -> p2
      norm3(0.01, 0.002, 0.002),            // v1' = (0.09, 0, 0) -> p4
      norm3(0.03, 0.005, 0),                // v2' = (0.03, 0.06, 0) -> p1
      norm3(0.026, 0.004, 0.056);           // v3' = (0.03, 0, 0.06) -> p2
  // Signed by the nearest vertex's normal: p2, p3 are behind v0's normal in the ground truth,
  // p4 behind v1' in the prediction.
  e.o2h_gt << 0.06, 0.005, -norm3(0.004, 0.004, 0.004), -norm3(0.002, 0.002, 0.002), norm3(0.02, 0.002, 0.002);
  e.o2h << 0.03, norm3(0.03, 0.005, 0), norm3(0.026, 0.004, 0.004), norm3(0.028, 0.002, 0.002), -norm3(0.01, 0.002, 0.002);
  // Band (-0.005, 0.01) m on the ground truth: p0 (6 cm) and p2 (-6.9 mm) are outside (0.1),
  // p4 too (2 cm) but the prediction has it inside (< 0): 1.5.
  e.c << 0.1, 1, 0.1, 1, 1.5;
  return e;
}

LossInput tetra_input() {
  LossInput in;
  in.gt_verts = {tetrahedron()};
  in.verts = {shifted(tetrahedron())};
  in.object = {object_points()};
  in.mu = RowMatXd::Zero(1, 16);
  in.std = RowMatXd::Ones(1, 16);
  in.mu(0, 0) = 0.5;
  in.std(0, 1) = 2.0;
  return in;
}

// KL(N(0.5, 1) || N(0, 1)) + KL(N(0, 2) || N(0, 1)) = 0.125 + (2 - 1/2 - log 2).
const double kKL = 0.125 + 1.5 - std::log(2.0);

void expect_rel(double got, double want, const char* what) {
  EXPECT_NEAR(got, want, 1e-5 * std::abs(want) + 1e-9) << what;
}

TEST(Losses, HandEdgesAreTheUniqueSortedEdges) {
  const auto e = hand_edges(tetrahedron_faces());
  const std::vector<std::array<int, 2>> want{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  EXPECT_EQ(e, want);
  // A closed genus-0 mesh has V + F - 2 edges (Euler): the open hand 1,754 + 3,504 - 2. (For
  // MANO, open at the wrist: 778 + 1,538 - 1 = 2,315, GrabNet's verts_per_edge.npy count.)
  const hand::HandModel open = hand::open_hand();
  EXPECT_EQ(hand_edges(open.faces).size(), std::size_t(open.num_vertices() + open.faces.rows() - 2));
  EXPECT_EQ(hand_edges(open.faces).size(), 5256u);
  geom::MatX3i bad(1, 3);
  bad << 0, 1, 1;
  EXPECT_THROW(hand_edges(bad), InvalidInputError);
  bad << 0, -1, 2;
  EXPECT_THROW(hand_edges(bad), InvalidInputError);
}

TEST(Losses, ContactWeightsAreNormalisedContactFrequencies) {
  ContactCounter counter(4, 0.005);
  counter.add(Eigen::Vector4d(0.001, 0.006, 0.005, 0.0));   // contacts: v0, v2 (at the radius), v3
  counter.add(Eigen::Vector4d(0.002, 0.1, 0.0049, 0.02));   // v0, v2
  counter.add(Eigen::Vector4d(0.03, 0.03, 0.03, 0.03));     // none
  const ContactWeights r = counter.result();
  EXPECT_EQ(r.grasps, 3);
  EXPECT_EQ(r.radius_m, 0.005);
  EXPECT_TRUE(r.frequency.isApprox(Eigen::Vector4d(2.0 / 3, 0, 2.0 / 3, 1.0 / 3))) << r.frequency.transpose();
  EXPECT_TRUE(r.weights.isApprox(Eigen::Vector4d(1, 0, 1, 0.5))) << r.weights.transpose();  // f / max f
  // No contact at all (or no grasp): every weight 1.
  ContactCounter none(3, 0.001);
  none.add(Eigen::Vector3d(0.01, 0.02, 0.03));
  EXPECT_EQ(none.result().weights, Eigen::Vector3d::Ones());
  EXPECT_EQ(none.result().frequency, Eigen::Vector3d::Zero());
  EXPECT_EQ(ContactCounter(2).result().weights, Eigen::Vector2d::Ones());
  // Bad input.
  EXPECT_THROW(counter.add(Eigen::Vector3d(0, 0, 0)), InvalidInputError);
  EXPECT_THROW(counter.add(Eigen::Vector4d(0, -0.001, 0, 0)), InvalidInputError);
  EXPECT_THROW(counter.add(Eigen::Vector4d(0, NAN, 0, 0)), InvalidInputError);
  EXPECT_THROW(ContactCounter(0), InvalidInputError);
  EXPECT_THROW(ContactCounter(4, 0.0), InvalidInputError);
}

TEST(Losses, CoarseTermsByHand) {
  const Expected e = expected();
  const double f = 1 - 0.005;  // (1 - kl_coef)
  const Eigen::Vector4d w2 = kW.array().pow(1 / 2.5);
  const double h2o = 35 * f * ((e.h2o - e.h2o_gt).cwiseAbs().cwiseProduct(w2)).sum() / 4;
  const double o2h = 30 * f * ((e.o2h - e.o2h_gt).cwiseAbs().cwiseProduct(e.c)).sum() / 5;
  const double vertex = 35 * f * (0.03 * kW.sum()) / 12;  // |dx| = 0.03 on every vertex, raw w
  const LossTerms t = coarse_loss_terms(tetra_input(), kW, tetrahedron_faces());
  expect_rel(t.kl, 0.005 * kKL, "kl");
  expect_rel(t.h2o, h2o, "h2o");
  expect_rel(t.o2h, o2h, "o2h");
  expect_rel(t.vertex, vertex, "vertex");
  EXPECT_NEAR(t.edge, 0, 1e-6);  // a translation keeps every edge
  expect_rel(t.total, t.kl + t.h2o + t.o2h + t.vertex + t.edge, "total");
  // The worked numbers (python, float64): h2o 0.42155, o2h 0.65229, vertex 0.21766.
  EXPECT_NEAR(t.h2o, 0.4215516, 1e-5);
  EXPECT_NEAR(t.o2h, 0.6522883, 1e-5);
  EXPECT_NEAR(t.vertex, 0.2176563, 1e-5);

  // Each weight is the one applied: kl_coef scales KL and (1 - kl_coef) the rest; the band
  // weights change only their points' shares.
  CoarseLossWeights w;
  w.kl_coef = 0.2;
  w.inside_weight = 3.0;  // p4
  w.far_weight = 0.5;     // p0, p2
  w.h2o = 7;
  w.vertex = 2;
  Eigen::Matrix<double, 5, 1> c2;
  c2 << 0.5, 1, 0.5, 1, 3.0;
  const LossTerms u = coarse_loss_terms(tetra_input(), kW, tetrahedron_faces(), w);
  expect_rel(u.kl, 0.2 * kKL, "kl (kl_coef 0.2)");
  expect_rel(u.h2o, h2o / (35 * f) * 7 * 0.8, "h2o (weight 7, kl_coef 0.2)");
  expect_rel(u.vertex, vertex / (35 * f) * 2 * 0.8, "vertex (weight 2, kl_coef 0.2)");
  expect_rel(u.o2h, 30 * 0.8 * ((e.o2h - e.o2h_gt).cwiseAbs().cwiseProduct(c2)).sum() / 5, "o2h (band weights)");
  // A band that holds every ground-truth point: only p4's 1.5 (prediction inside) remains.
  w = {};
  w.band_low_m = -0.1;
  w.band_high_m = 0.1;
  Eigen::Matrix<double, 5, 1> c3;
  c3 << 1, 1, 1, 1, 1.5;
  expect_rel(coarse_loss_terms(tetra_input(), kW, tetrahedron_faces(), w).o2h,
             30 * f * ((e.o2h - e.o2h_gt).cwiseAbs().cwiseProduct(c3)).sum() / 5, "o2h (wide band)");
}

TEST(Losses, EdgeAndVertexTermsOfADeformation) {
  // Only v3 moves, by 1 cm along z: 3 of the 6 edges change by (0, 0, 0.01).
  LossInput in = tetra_input();
  in.verts = {tetrahedron()};
  in.verts[0](3, 2) += 0.01;
  in.object = {geom::MatX3d::Constant(1, 3, 0.5)};  // far away: h2o and o2h change little
  const double f = 0.995;
  const LossTerms c = coarse_loss_terms(in, kW, tetrahedron_faces());
  expect_rel(c.edge, 30 * f * (3 * 0.01) / (6 * 3), "edge (coarse)");
  expect_rel(c.vertex, 35 * f * (0.01 * kW[3]) / 12, "vertex (coarse)");
  const LossTerms r = refine_loss_terms(in, kW, tetrahedron_faces());  // OakInk: 35 / 35 / 30
  expect_rel(r.edge, 30 * f * (3 * 0.01) / 18, "edge (refine)");
  expect_rel(r.vertex, 35 * f * (0.01 * std::pow(kW[3], 0.4)) / 12, "vertex (refine)");
  const LossTerms g = refine_loss_terms(in, kW, tetrahedron_faces(), RefineLossWeights::grabnet());  // 35 / 20 / 10
  expect_rel(g.edge, 10 * f * (3 * 0.01) / 18, "edge (refine, GrabNet)");
  expect_rel(g.vertex, 20 * f * (0.01 * std::pow(kW[3], 0.4)) / 12, "vertex (refine, GrabNet)");
  expect_rel(g.h2o, r.h2o, "h2o (refine, GrabNet = OakInk)");
}

TEST(Losses, RefineTermsByHand) {
  const Expected e = expected();
  const double f = 0.995;
  const Eigen::Vector4d w2 = kW.array().pow(0.4);
  LossInput in = tetra_input();
  in.mu.resize(0, 0);  // RefineNet has no posterior
  in.std.resize(0, 0);
  const LossTerms t = refine_loss_terms(in, kW, tetrahedron_faces());
  EXPECT_EQ(t.kl, 0);
  EXPECT_EQ(t.o2h, 0);
  expect_rel(t.h2o, 35 * f * ((e.h2o - e.h2o_gt).cwiseAbs().cwiseProduct(w2)).sum() / 4, "h2o");
  expect_rel(t.vertex, 35 * f * (0.03 * w2.sum()) / 12, "vertex (w2)");
  EXPECT_NEAR(t.edge, 0, 1e-6);
  expect_rel(t.total, t.h2o + t.vertex + t.edge, "total");
  EXPECT_NEAR(t.vertex, 0.2784062, 1e-5);
}

// HoverGen's RefineHandoverNet: h2o weighted by w (not w2), the giver term h2h by w, vertex by
// w2 with weight 20 (OGG refine_handover_net.py#L215-226). The giver: the ground-truth
// tetrahedron 10 cm below; the nearest giver vertex of each hand vertex by brute force.
TEST(Losses, HandoverRefineTermsByHand) {
  const Expected e = expected();
  const double f = 0.995;
  const Eigen::Vector4d w2 = kW.array().pow(0.4);
  LossInput in = tetra_input();
  in.mu.resize(0, 0);
  in.std.resize(0, 0);
  geom::MatX3d giver = tetrahedron();
  giver.col(2).array() -= 0.1;
  in.giver = {giver};
  auto h2h = [&](const geom::MatX3d& hand) {
    Eigen::Vector4d d;
    for (int v = 0; v < 4; ++v) d[v] = (giver.rowwise() - hand.row(v)).rowwise().norm().minCoeff();
    return d;
  };
  const Eigen::Vector4d h2h_gt = h2h(in.gt_verts[0]), h2h_pred = h2h(in.verts[0]);
  ASSERT_GT((h2h_pred - h2h_gt).cwiseAbs().sum(), 0.01);  // the shift changes them
  const RefineLossWeights w = RefineLossWeights::handover();
  const LossTerms t = refine_loss_terms(in, kW, tetrahedron_faces(), w);
  expect_rel(t.h2o, 35 * f * ((e.h2o - e.h2o_gt).cwiseAbs().cwiseProduct(kW)).sum() / 4, "h2o (w)");
  expect_rel(t.h2h, 35 * f * ((h2h_pred - h2h_gt).cwiseAbs().cwiseProduct(kW)).sum() / 4, "h2h (w)");
  expect_rel(t.vertex, 20 * f * (0.03 * w2.sum()) / 12, "vertex (w2)");
  EXPECT_NEAR(t.edge, 0, 1e-6);
  expect_rel(t.total, t.h2o + t.h2h + t.vertex + t.edge, "total");
  // GraspGen's weights ignore a giver; the handover weights need one.
  EXPECT_EQ(refine_loss_terms(in, kW, tetrahedron_faces()).h2h, 0);
  in.giver.clear();
  EXPECT_THROW(refine_loss_terms(in, kW, tetrahedron_faces(), w), InvalidInputError);
  in.giver = {giver.topRows(3)};
  EXPECT_THROW(refine_loss_terms(in, kW, tetrahedron_faces(), w), InvalidInputError);
}

TEST(Losses, TermsAreBatchMeans) {
  // A second sample predicted exactly, with the prior as posterior, adds nothing: every term halves.
  const LossTerms one = coarse_loss_terms(tetra_input(), kW, tetrahedron_faces());
  LossInput in = tetra_input();
  in.gt_verts.push_back(tetrahedron());
  in.verts.push_back(tetrahedron());
  in.object.push_back(object_points());
  in.mu = RowMatXd::Zero(2, 16);
  in.std = RowMatXd::Ones(2, 16);
  in.mu.row(0) = tetra_input().mu;
  in.std.row(0) = tetra_input().std;
  const LossTerms two = coarse_loss_terms(in, kW, tetrahedron_faces());
  expect_rel(two.kl, one.kl / 2, "kl");
  expect_rel(two.h2o, one.h2o / 2, "h2o");
  expect_rel(two.o2h, one.o2h / 2, "o2h");
  expect_rel(two.vertex, one.vertex / 2, "vertex");
  const LossTerms sum = (one * 0.5) += two;
  expect_rel(sum.total, one.total, "operator* and +=");
}

TEST(Losses, RefuseBadInput) {
  const geom::MatX3i F = tetrahedron_faces();
  LossInput in = tetra_input();
  in.verts.push_back(tetrahedron());
  EXPECT_THROW(coarse_loss_terms(in, kW, F), InvalidInputError);  // 2 predictions, 1 ground truth
  in = tetra_input();
  EXPECT_THROW(coarse_loss_terms(in, Eigen::Vector3d(1, 1, 1), F), InvalidInputError);  // 3 weights, 4 vertices
  EXPECT_THROW(coarse_loss_terms(in, Eigen::Vector4d(1, -1, 1, 1), F), InvalidInputError);
  geom::MatX3i bad_faces = F;
  bad_faces(3, 2) = 4;
  EXPECT_THROW(coarse_loss_terms(in, kW, bad_faces), InvalidInputError);
  in.std(0, 3) = 0;
  EXPECT_THROW(coarse_loss_terms(in, kW, F), InvalidInputError);
  in = tetra_input();
  in.mu.resize(1, 15);
  try {
    coarse_loss_terms(in, kW, F);
    FAIL() << "a 1 x 15 mu was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("1 x 16"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(refine_loss_terms(in, kW, F));  // RefineNet ignores mu and std
  in = tetra_input();
  in.object[0].resize(0, 3);
  EXPECT_THROW(refine_loss_terms(in, kW, F), InvalidInputError);
  in = tetra_input();
  in.verts[0](2, 1) = NAN;
  EXPECT_THROW(refine_loss_terms(in, kW, F), InvalidInputError);
}

// A (B, n, 3) array of the reference file as B point sets.
std::vector<geom::MatX3d> point_sets(const NpyArray& a) {
  std::vector<geom::MatX3d> out;
  const std::size_t B = std::size_t(a.shape.at(0)), n = std::size_t(a.shape.at(1));
  for (std::size_t b = 0; b < B; ++b) {
    geom::MatX3d m(Eigen::Index(n), 3);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = a.values[b * n * 3 + std::size_t(i)];
    out.push_back(m);
  }
  return out;
}

TEST(Losses, MatchGrabNetsLossCodeInPyTorch) {
  const auto python = test::find_python("import torch");
  if (!python) GTEST_SKIP() << "python3 with torch (Debian python3-torch) not found: the PyTorch reference is made at test time";
  const std::string dir = oakink::testing::temp_dir();
  const std::string cmd = "'" + *python + "' '" + oakink::testing::source_dir() + "/tests/gen/make_reference_losses.py' '" +
                          dir + "' >'" + dir + "/log.txt' 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << "make_reference_losses.py failed: " << oakink::testing::read_text(dir + "/log.txt");
    return;
  }
  const auto ref = read_npz(dir + "/reference.npz");
  auto scalar = [&](const std::string& k) { return ref.at(k).values.at(0); };
  // The case exercises every o2h weight.
  for (const char* k : {"count_far", "count_band", "count_inside", "count_inside_over_far"}) EXPECT_GT(scalar(k), 10) << k;

  LossInput in;
  in.gt_verts = point_sets(ref.at("gt"));
  in.verts = point_sets(ref.at("pred"));
  in.object = point_sets(ref.at("obj"));
  const NpyArray& mu = ref.at("mu");
  const NpyArray& sd = ref.at("std");
  in.mu = Eigen::Map<const RowMatXd>(mu.values.data(), mu.shape[0], mu.shape[1]);
  in.std = Eigen::Map<const RowMatXd>(sd.values.data(), sd.shape[0], sd.shape[1]);
  const NpyArray& fa = ref.at("faces");
  geom::MatX3i faces(fa.shape[0], 3);
  for (Eigen::Index i = 0; i < faces.size(); ++i) faces.data()[i] = int(fa.values[std::size_t(i)]);
  const Eigen::VectorXd w = Eigen::Map<const Eigen::VectorXd>(ref.at("weights").values.data(), ref.at("weights").shape[0]);
  EXPECT_EQ(double(hand_edges(faces).size()), scalar("num_edges"));

  // float32 here, float64 there: relative 1e-5 (observed about 1e-7).
  auto near = [&](double got, const std::string& key) {
    const double want = scalar(key);
    EXPECT_GT(want, 1e-3) << key << " is too small to test anything";
    EXPECT_NEAR(got, want, 1e-5 * want) << key;
  };
  const LossTerms c = coarse_loss_terms(in, w, faces);
  near(c.kl, "c_kl");
  near(c.h2o, "c_h2o");
  near(c.o2h, "c_o2h");
  near(c.vertex, "c_vertex");
  near(c.edge, "c_edge");
  const LossTerms o = refine_loss_terms(in, w, faces);
  near(o.h2o, "o_h2o");
  near(o.vertex, "o_vertex");
  near(o.edge, "o_edge");
  const LossTerms g = refine_loss_terms(in, w, faces, RefineLossWeights::grabnet());
  near(g.vertex, "g_vertex");
  near(g.edge, "g_edge");
}

}  // namespace
}  // namespace oakink::gen
