// The open hand: topology, proportions, joints, skinning under large bends, shape
// components, regions and anchors (and the manotorch asset loader).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/regions.hpp"
#include "testing/jacobian_check.hpp"
#include "testing/testing.hpp"

#if __has_include("oakink/hand/model_io.hpp")
#include "oakink/hand/model_io.hpp"
#define OAKINK_HAVE_MODEL_IO 1
#endif

using namespace oakink::hand;
using oakink::testing::check_jacobian;

namespace {
constexpr double kDeg = M_PI / 180.0;

const HandModel& right_hand() {
  static const HandModel m = open_hand(Side::Right);
  return m;
}

oakink::geom::Mesh mesh_of(const HandModel& m, const RowMatXd& V) {
  oakink::geom::Mesh mesh;
  mesh.V = V;
  mesh.F = m.faces;
  return mesh;
}

// Edge-count check written here: every undirected edge in exactly two faces, every
// directed edge once (consistent orientation), Euler characteristic 2 (a sphere).
void expect_closed_sphere(const HandModel& m) {
  std::map<std::pair<int, int>, int> undirected, directed;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = m.faces(f, k), b = m.faces(f, (k + 1) % 3);
      ASSERT_NE(a, b);
      undirected[{std::min(a, b), std::max(a, b)}]++;
      directed[{a, b}]++;
    }
  for (const auto& [e, n] : undirected) ASSERT_EQ(n, 2) << "edge " << e.first << "-" << e.second;
  for (const auto& [e, n] : directed) ASSERT_EQ(n, 1) << "directed edge " << e.first << "-" << e.second;
  const long chi = long(m.num_vertices()) - long(undirected.size()) + long(m.faces.rows());
  EXPECT_EQ(chi, 2);
}

// Generalised winding number of point p with respect to the closed mesh (1 inside, 0 outside).
double winding_number(const HandModel& m, const Eigen::Vector3d& p) {
  double w = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    const Eigen::Vector3d a = m.v_template.row(m.faces(f, 0)).transpose() - p;
    const Eigen::Vector3d b = m.v_template.row(m.faces(f, 1)).transpose() - p;
    const Eigen::Vector3d c = m.v_template.row(m.faces(f, 2)).transpose() - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    w += 2 * std::atan2(num, den);
  }
  return w / (4 * M_PI);
}

double hand_length(const HandModel& m, const RowMatXd& V) {
  const Mat16x3 J = m.J_regressor * V;
  return (V.row(m.tip_vertex_ids[2]) - J.row(0)).norm();
}

// Palm width: lateral (z) extent of the palm vertices near the knuckle line.
double palm_width(const HandModel& m, const RowMatXd& V) {
  const Mat16x3 J = m.J_regressor * V;
  double lo = 1e9, hi = -1e9;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const int r = m.vertex_regions[v];
    if (r != 15 && r != 16) continue;
    if (std::abs(V(v, 0) - J(4, 0)) > 0.025) continue;  // within 2.5 cm of the middle MCP
    lo = std::min(lo, V(v, 2)), hi = std::max(hi, V(v, 2));
  }
  return hi - lo;
}

double palm_thickness(const HandModel& m, const RowMatXd& V) {
  const Mat16x3 J = m.J_regressor * V;
  double lo = 1e9, hi = -1e9;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (m.vertex_regions[v] != 15 && m.vertex_regions[v] != 16) continue;
    const Eigen::RowVector3d d = V.row(v) - 0.5 * (J.row(0) + J.row(4));
    if (std::abs(d.x()) > 0.01 || std::abs(d.z()) > 0.01) continue;
    lo = std::min(lo, V(v, 1)), hi = std::max(hi, V(v, 1));
  }
  return hi - lo;
}

// Mean distance of the vertices of a region from the bone through joints a -> b.
double girth(const HandModel& m, const RowMatXd& V, int region, int ja, int jb) {
  const Mat16x3 J = m.J_regressor * V;
  const Eigen::Vector3d A = J.row(ja).transpose(), B = J.row(jb).transpose();
  const Eigen::Vector3d d = (B - A).normalized();
  double s = 0;
  int n = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (m.vertex_regions[v] != region) continue;
    const Eigen::Vector3d x = V.row(v).transpose() - A;
    s += (x - x.dot(d) * d).norm();
    ++n;
  }
  return s / n;
}

}  // namespace

TEST(OpenHand, IsAClosedOrientedManifold) {
  const HandModel& m = right_hand();
  EXPECT_NO_THROW(validate(m));
  EXPECT_GT(m.num_vertices(), 1000);
  EXPECT_LT(m.num_vertices(), 3000);
  expect_closed_sphere(m);
  const auto rep = oakink::geom::check_topology(mesh_of(m, m.v_template));
  EXPECT_TRUE(rep.watertight) << rep.summary();
  EXPECT_TRUE(rep.manifold) << rep.summary();
  EXPECT_TRUE(rep.oriented) << rep.summary();
  EXPECT_TRUE(rep.outward) << rep.summary();
  EXPECT_EQ(rep.components, 1);
  EXPECT_EQ(rep.degenerate_faces, 0);
  const double vol = oakink::geom::signed_volume(mesh_of(m, m.v_template));
  EXPECT_GT(vol, 250e-6);  // an adult hand is about 350-450 cm^3
  EXPECT_LT(vol, 600e-6);
}

TEST(OpenHand, IsDeterministicAndStructuredLikeMano) {
  const HandModel a = build_open_hand(), &b = right_hand();
  EXPECT_EQ((a.v_template - b.v_template).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.weights - b.weights).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.hands_components - b.hands_components).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(a.parents, (std::vector<int>{-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14}));
  EXPECT_EQ(a.num_shape(), 10);
  EXPECT_EQ(a.posedirs.cols(), 135);
  EXPECT_EQ(a.posedirs.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(a.hands_components.rows(), 45);
  EXPECT_EQ(int(a.vertex_regions.size()), a.num_vertices());
  EXPECT_EQ(int(a.anchor_vertices.size()), 32);
  EXPECT_FALSE(HandLayer(a).has_pose_blend_shapes());
}

TEST(OpenHand, HasAdultProportionsInManoAxes) {
  const HandModel& m = right_hand();
  const Mat16x3 J = m.J_regressor * m.v_template;
  const double L = hand_length(m, m.v_template);
  EXPECT_GT(L, 0.180);
  EXPECT_LT(L, 0.190);
  const double W = palm_width(m, m.v_template);
  EXPECT_GT(W, 0.080);
  EXPECT_LT(W, 0.090);
  const double T = palm_thickness(m, m.v_template);
  EXPECT_GT(T, 0.020);
  EXPECT_LT(T, 0.035);
  // MANO's right-hand axes: fingers to -x, index on +z, little on -z, thumb beyond the index side.
  EXPECT_NEAR(J(0, 0), 0.095, 0.005);
  for (int f : {1, 4, 7, 10}) {
    EXPECT_LT(J(f + 1, 0), J(f, 0) - 0.02);
    EXPECT_LT(J(f + 2, 0), J(f + 1, 0) - 0.015);
  }
  EXPECT_GT(J(1, 2), J(4, 2));
  EXPECT_GT(J(4, 2), J(10, 2));
  EXPECT_GT(J(10, 2), J(7, 2));
  EXPECT_GT(J(14, 2), J(1, 2));
  // The back of the hand faces +y: dorsal knuckle skin is above the joints.
  double ymax_mcp = -1e9;
  for (int v = 0; v < m.num_vertices(); ++v)
    if ((m.v_template.row(v) - J.row(4)).norm() < 0.015) ymax_mcp = std::max(ymax_mcp, m.v_template(v, 1));
  EXPECT_GT(ymax_mcp, J(4, 1) + 0.006);
  // Finger lengths: middle longest, little shortest; thumb tip short of the index PIP.
  auto tip = [&](int t) { return Eigen::Vector3d(m.v_template.row(m.tip_vertex_ids[t]).transpose()); };
  EXPECT_LT(tip(2).x(), tip(1).x());
  EXPECT_LT(tip(2).x(), tip(3).x());
  EXPECT_GT(tip(4).x(), tip(3).x());
  EXPECT_GT(tip(0).x(), J(2, 0));
}

TEST(OpenHand, RegressorReproducesJointCentresInsideTheHand) {
  const HandModel& m = right_hand();
  const Mat16x3 J = m.J_regressor * m.v_template;
  for (int j = 0; j < 16; ++j) {
    EXPECT_NEAR(m.J_regressor.row(j).sum(), 1.0, 1e-12);
    int nz = 0;
    for (int v = 0; v < m.num_vertices(); ++v) nz += m.J_regressor(j, v) != 0;
    EXPECT_GE(nz, 8) << "joint " << j;
    EXPECT_LE(nz, 200) << "joint " << j;
    EXPECT_GT(winding_number(m, J.row(j).transpose()), 0.99) << "joint " << j << " is not inside the mesh";
  }
  // Joints move with the shape: a larger hand has its joints further from the wrist.
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(10);
  beta[0] = 1;
  const HandLayer layer(m);
  HandOutput out = layer.make_output();
  layer.forward(Pose48::Zero(), beta, Eigen::Vector3d::Zero(), out);
  EXPECT_NEAR((out.joints.row(6) - out.joints.row(0)).norm() / (J.row(6) - J.row(0)).norm(), 1.035, 1e-9);
}

TEST(OpenHand, TipVerticesAreTheFingertipMostVertices) {
  const HandModel& m = right_hand();
  const Mat16x3 J = m.J_regressor * m.v_template;
  const int dip[5] = {15, 3, 6, 12, 9};
  const int tip_region[5] = {2, 5, 8, 11, 14};
  for (int t = 0; t < 5; ++t) {
    const int tv = m.tip_vertex_ids[t];
    EXPECT_EQ(m.vertex_regions[tv], tip_region[t]);
    const Eigen::RowVector3d d = (m.v_template.row(tv) - J.row(dip[t])).normalized();
    for (int v = 0; v < m.num_vertices(); ++v)
      if (m.vertex_regions[v] == tip_region[t]) {
        EXPECT_LE((m.v_template.row(v) - J.row(dip[t])).dot(d), (m.v_template.row(tv) - J.row(dip[t])).dot(d) + 1e-3);
      }
  }
}

TEST(OpenHand, WeightsArePartitionsOfUnity) {
  const HandModel& m = right_hand();
  EXPECT_GE(m.weights.minCoeff(), 0.0);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_NEAR(m.weights.row(v).sum(), 1.0, 1e-12);
  const HandLayer layer(m);
  EXPECT_LT(layer.skin_nonzeros(), 4 * m.num_vertices());  // sparse: a few joints per vertex
  // Fingertips follow the distal joint only.
  EXPECT_NEAR(m.weights(m.tip_vertex_ids[2], 6), 1.0, 1e-9);
}

namespace {
// Checks the posed mesh has no inverted or collapsed triangles: each face normal must
// agree with the rest normal turned by the face's blended rotation, and edges and areas
// must not shrink to nothing.
void expect_clean_deformation(const HandModel& m, const Pose48& pose, const std::string& what,
                              double max_volume_change, int max_inverted = 0, double min_edge = 0.2) {
  const HandLayer layer(m);
  HandOutput rest = layer.make_output(), out = layer.make_output();
  layer.forward(Pose48::Zero().eval().data(), nullptr, nullptr, rest);
  layer.forward(pose.data(), nullptr, nullptr, out);
  const double v0 = oakink::geom::signed_volume(mesh_of(m, rest.verts));
  const double v1 = oakink::geom::signed_volume(mesh_of(m, out.verts));
  EXPECT_LT(std::abs(v1 / v0 - 1.0), max_volume_change) << what << ": volume " << v0 * 1e6 << " -> " << v1 * 1e6 << " cm^3";
  int inverted = 0;
  double min_edge_ratio = 1e9, min_area_ratio = 1e9;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    Eigen::Vector3d p[3], q[3];
    Eigen::Matrix3d Rbar = Eigen::Matrix3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const int v = m.faces(f, k);
      p[k] = rest.verts.row(v).transpose();
      q[k] = out.verts.row(v).transpose();
      for (int j = 0; j < 16; ++j) Rbar += m.weights(v, j) * out.transforms[j].topLeftCorner<3, 3>();
    }
    const Eigen::Vector3d n0 = (p[1] - p[0]).cross(p[2] - p[0]), n1 = (q[1] - q[0]).cross(q[2] - q[0]);
    if (n1.dot(Rbar * n0) <= 0) ++inverted;
    min_area_ratio = std::min(min_area_ratio, n1.norm() / n0.norm());
    for (int k = 0; k < 3; ++k)
      min_edge_ratio = std::min(min_edge_ratio, (q[(k + 1) % 3] - q[k]).norm() / (p[(k + 1) % 3] - p[k]).norm());
  }
  EXPECT_LE(inverted, max_inverted) << what;
  EXPECT_GT(min_edge_ratio, min_edge) << what;
  EXPECT_GT(min_area_ratio, 0.05) << what;
}
}  // namespace

TEST(OpenHand, NinetyDegreeBendsDeformCleanly) {
  const HandModel& m = right_hand();
  const Anatomy a(m);
  // Every finger joint and the thumb IP at 90 degrees: no inverted face, no edge shorter
  // than 20% of its rest length, volume within 1%.
  for (int j : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 15}) {
    Pose48 p = Pose48::Zero();
    p.segment<3>(3 * j) = a.rotation(j, 0, 0, 90 * kDeg);
    expect_clean_deformation(m, p, joint_name(j) + " at 90 deg", 0.01);
  }
  Pose48 p = Pose48::Zero();
  p.segment<3>(3 * 14) = a.rotation(14, 0, 0, 60 * kDeg);
  expect_clean_deformation(m, p, "thumb MCP at 60 deg", 0.01);
  // Known weak spot: the first web (thumb-index) folds a few faces when the whole thumb
  // swings at the CMC, and in the fist (0.2% of the faces at most).
  const int few = int(m.faces.rows() / 500);
  p = Pose48::Zero();
  p.segment<3>(3 * 13) = a.rotation(13, 0, 0, 45 * kDeg);
  expect_clean_deformation(m, p, "thumb CMC at 45 deg", 0.02, few);
  expect_clean_deformation(m, a.fist_pose(), "fist", 0.06, few, 0.15);
}

TEST(OpenHand, ShapeComponentsDoWhatTheySay) {
  const HandModel& m = right_hand();
  const HandLayer layer(m);
  HandOutput out = layer.make_output();
  auto shaped = [&](int s, double b) {
    Eigen::VectorXd beta = Eigen::VectorXd::Zero(10);
    beta[s] = b;
    layer.forward(Pose48::Zero(), beta, Eigen::Vector3d::Zero(), out);
    return RowMatXd(out.verts);
  };
  const RowMatXd& V0 = m.v_template;
  const Mat16x3 J0 = m.J_regressor * V0;
  auto J_of = [&](const RowMatXd& V) { return Mat16x3(m.J_regressor * V); };
  auto dist = [](const Mat16x3& J, int a, int b) { return (J.row(a) - J.row(b)).norm(); };
  auto tipd = [&](const RowMatXd& V, int tip, int joint) { return (V.row(m.tip_vertex_ids[tip]) - J_of(V).row(joint)).norm(); };

  const RowMatXd S0 = shaped(0, 1.0);  // size
  EXPECT_NEAR(hand_length(m, S0) / hand_length(m, V0), 1.035, 0.002);
  EXPECT_NEAR(palm_width(m, S0) / palm_width(m, V0), 1.035, 0.01);

  const RowMatXd S1 = shaped(1, 1.0);  // palm width
  EXPECT_GT(palm_width(m, S1) / palm_width(m, V0), 1.03);
  EXPECT_NEAR(hand_length(m, S1) / hand_length(m, V0), 1.0, 0.005);
  EXPECT_GT(dist(J_of(S1), 1, 7), 1.03 * dist(J0, 1, 7));  // MCPs spread apart

  const RowMatXd S2 = shaped(2, 1.0);  // finger length
  EXPECT_NEAR(tipd(S2, 2, 4) / tipd(V0, 2, 4), 1.05, 0.01);
  EXPECT_NEAR(dist(J_of(S2), 0, 4) / dist(J0, 0, 4), 1.0, 0.005);  // palm unchanged
  EXPECT_NEAR(tipd(S2, 0, 13) / tipd(V0, 0, 13), 1.0, 0.005);      // thumb unchanged

  const RowMatXd S3 = shaped(3, 1.0);  // finger thickness
  EXPECT_NEAR(girth(m, S3, 7, 5, 6) / girth(m, V0, 7, 5, 6), 1.06, 0.01);
  EXPECT_NEAR(tipd(S3, 2, 4) / tipd(V0, 2, 4), 1.0, 0.02);

  const RowMatXd S4 = shaped(4, 1.0);  // thumb length
  EXPECT_NEAR(tipd(S4, 0, 13) / tipd(V0, 0, 13), 1.06, 0.01);
  EXPECT_NEAR(tipd(S4, 2, 4) / tipd(V0, 2, 4), 1.0, 0.002);

  const RowMatXd S5 = shaped(5, 1.0);  // palm length
  EXPECT_NEAR(dist(J_of(S5), 0, 4) / dist(J0, 0, 4), 1.05, 0.01);
  EXPECT_NEAR(tipd(S5, 2, 4) / tipd(V0, 2, 4), 1.0, 0.005);

  const RowMatXd S6 = shaped(6, 1.0);  // digit ratio
  EXPECT_NEAR(tipd(S6, 1, 1) / tipd(V0, 1, 1), 1.04, 0.01);
  EXPECT_NEAR(tipd(S6, 3, 10) / tipd(V0, 3, 10), 0.96, 0.01);

  const RowMatXd S7 = shaped(7, 1.0);  // little finger
  EXPECT_NEAR(tipd(S7, 4, 7) / tipd(V0, 4, 7), 1.07, 0.01);
  EXPECT_NEAR(tipd(S7, 3, 10) / tipd(V0, 3, 10), 1.0, 0.002);

  const RowMatXd S8 = shaped(8, 1.0);  // taper: distal thinner, proximal about the same
  EXPECT_LT(girth(m, S8, 8, 6, 4) / girth(m, V0, 8, 6, 4), 0.96);  // middle distal (axis DIP->MCP line)
  EXPECT_GT(girth(m, S8, 6, 4, 5) / girth(m, V0, 6, 4, 5), 0.97);

  const RowMatXd S9 = shaped(9, 1.0);  // palm thickness
  EXPECT_NEAR(palm_thickness(m, S9) / palm_thickness(m, V0), 1.07, 0.015);
  EXPECT_NEAR(palm_width(m, S9) / palm_width(m, V0), 1.0, 0.005);
  EXPECT_EQ(open_hand_shape_names()[3].rfind("finger thickness", 0), 0u);
}

TEST(OpenHand, PosePcaComesFromValidPoses) {
  const HandModel& m = right_hand();
  const Anatomy a(m);
  // Rows are orthogonal (MANO convention: principal directions scaled by their std).
  const Eigen::MatrixXd G = m.hands_components * m.hands_components.transpose();
  for (int i = 0; i < 45; ++i)
    for (int k = 0; k < 45; ++k)
      if (i != k) {
        EXPECT_NEAR(G(i, k), 0.0, 1e-9);
      }
  for (int i = 0; i + 1 < 45; ++i) EXPECT_GE(G(i, i), G(i + 1, i + 1) - 1e-15);
  // The mean pose (flat_hand_mean = false, zero coefficients) is a valid, half-closed hand.
  Pose48 mean = Pose48::Zero();
  mean.tail<45>() = m.hands_mean;
  EXPECT_TRUE(a.check(mean).ok()) << a.check(mean).summary();
  EXPECT_GT(a.pose_angles(mean)[3 * 4 + 2], 20 * kDeg);  // middle PIP bent
  // The first component mostly closes / opens the hand: it moves every finger's bend.
  const Pose48 p1 = pose_from_pca(m, Eigen::Vector3d::Zero(), Eigen::VectorXd::Ones(1), false);
  const Eigen::VectorXd d = a.pose_angles(p1) - a.pose_angles(mean);  // not auto: an expression of two temporaries
  for (int j : {1, 2, 4, 5, 7, 8, 10, 11}) EXPECT_GT(std::abs(d[3 * (j - 1) + 2]), 5 * kDeg) << joint_name(j);
  // Small coefficients stay within the limits.
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0, 0.3);
  int valid = 0;
  for (int t = 0; t < 50; ++t) {
    Eigen::VectorXd c(6);
    for (int i = 0; i < 6; ++i) c[i] = N(rng);
    valid += a.check(pose_from_pca(m, Eigen::Vector3d::Zero(), c, false), 2.0).ok();
  }
  EXPECT_GT(valid, 35);
}

TEST(OpenHand, LeftHandIsTheMirror) {
  const HandModel r = open_hand(Side::Right), l = open_hand(Side::Left);
  EXPECT_EQ(l.side, Side::Left);
  EXPECT_EQ(l.name, "oakink-open-hand-left");
  EXPECT_NO_THROW(validate(l));
  EXPECT_EQ((l.v_template.col(0) + r.v_template.col(0)).cwiseAbs().maxCoeff(), 0.0);
  const auto rep = oakink::geom::check_topology(mesh_of(l, l.v_template));
  EXPECT_TRUE(rep.watertight && rep.outward) << rep.summary();
  expect_closed_sphere(l);
}

// ---- regions and anchors ----

TEST(Regions, MapAndNames) {
  const auto& map = region_anchors();
  std::set<int> all;
  for (int r = 0; r < kNumRegions; ++r)
    for (int a : map[r]) {
      EXPECT_TRUE(all.insert(a).second) << "anchor " << a << " twice";
      EXPECT_EQ(anchor_region(a), r);
    }
  EXPECT_EQ(int(all.size()), 32);
  EXPECT_EQ(*all.rbegin(), 31);
  EXPECT_EQ(map[15], (std::vector<int>{5, 12, 18, 25}));
  EXPECT_EQ(map[16], (std::vector<int>{6, 19, 26}));
  EXPECT_EQ(map[14], (std::vector<int>{29, 30, 31}));
  EXPECT_EQ(region_name(0), "thumb proximal");
  EXPECT_EQ(region_name(8), "middle distal");
  EXPECT_EQ(region_name(16), "palm proximal");
  EXPECT_TRUE(is_tip_region(11));
  EXPECT_FALSE(is_tip_region(15));
  EXPECT_THROW(anchor_region(32), oakink::InvalidInputError);
}

TEST(Regions, OpenHandRegionsAndAnchorsAreConsistent) {
  const HandModel& m = right_hand();
  std::vector<int> count(kNumRegions, 0);
  for (int r : m.vertex_regions) count[r]++;
  for (int r = 0; r < kNumRegions; ++r) EXPECT_GT(count[r], 15) << region_name(r);
  const RowMatXd A = anchor_positions(m, m.v_template);
  const Mat16x3 J = m.J_regressor * m.v_template;
  for (int a = 0; a < kNumAnchors; ++a) {
    for (int v : m.anchor_vertices[a]) EXPECT_EQ(m.vertex_regions[v], anchor_region(a)) << "anchor " << a;
    const double w1 = m.anchor_weights[a][0], w2 = m.anchor_weights[a][1];
    EXPECT_GE(w1, -1e-12);
    EXPECT_GE(w2, -1e-12);
    EXPECT_LE(w1 + w2, 1 + 1e-12);
  }
  // Segment and palm anchors sit on the palmar side (below the joints: -y).
  for (int a : {1, 7, 8, 9, 13, 14, 15, 20, 21, 22, 27, 28, 29, 12, 18, 25, 19}) {
    const int r = anchor_region(a);
    const int joint = r >= 15 ? 4 : std::vector<int>{13, 14, 15, 1, 2, 3, 4, 5, 6, 10, 11, 12, 7, 8, 9}[r];
    EXPECT_LT(A(a, 1), J(joint, 1) - 0.004) << "anchor " << a;
  }
  // Tip anchors: the three of each tip region are distinct points.
  for (int r : {2, 5, 8, 11, 14}) {
    const auto& ids = region_anchors()[r];
    EXPECT_GT((A.row(ids[0]) - A.row(ids[1])).norm(), 0.004);
    EXPECT_GT((A.row(ids[0]) - A.row(ids[2])).norm(), 0.004);
  }
}

TEST(Regions, AnchorJacobianFollowsVertexJacobian) {
  const HandModel& m = right_hand();
  const HandLayer layer(m);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> U(-1, 1);
  Eigen::VectorXd x(layer.num_params());
  for (int i = 0; i < x.size(); ++i) x[i] = 0.4 * U(rng);
  HandOutput out = layer.make_output(true), tmp = layer.make_output();
  layer.forward(x.data(), x.data() + 48, x.data() + 58, out, {true});
  const RowMatXd JA = anchor_jacobian(m, out.d_verts);
  auto f = [&](const Eigen::VectorXd& y) {
    layer.forward(y.data(), y.data() + 48, y.data() + 58, tmp);
    const RowMatXd A = anchor_positions(m, tmp.verts);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(A.data(), A.size()));
  };
  const auto res = check_jacobian(f, x, JA);
  EXPECT_LT(res.max_abs_error, 1e-7) << res.summary();
  // The open hand's full Jacobians too (no pose blend shapes: the sparse path).
  auto fv = [&](const Eigen::VectorXd& y) {
    layer.forward(y.data(), y.data() + 48, y.data() + 58, tmp);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(tmp.keypoints.data(), 63));
  };
  const auto rk = check_jacobian(fv, x, out.d_keypoints);
  EXPECT_LT(rk.max_abs_error, 1e-7) << rk.summary();
}

TEST(Regions, LoadsManotorchAssetLayout) {
  namespace fs = std::filesystem;
  const std::string dir = oakink::testing::temp_dir();
  const int V = 40;
  fs::create_directories(dir + "/anchor");
  {
    std::ofstream fv(dir + "/anchor/face_vertex_idx.txt"), aw(dir + "/anchor/anchor_weight.txt"),
        ma(dir + "/anchor/merged_vertex_assignment.txt");
    for (int a = 0; a < 32; ++a) {
      fv << a << " " << a + 1 << " " << a + 2 << "\n";
      aw << 0.25 << " " << 0.125 * (a % 4) << "\n";
    }
    for (int v = 0; v < V; ++v) ma << v % 17 << "\n";
  }
  const RegionAssets assets = load_region_assets(dir, V);  // finds dir/anchor
  ASSERT_EQ(assets.anchor_vertices.size(), 32u);
  EXPECT_EQ(assets.anchor_vertices[5], (std::array<int, 3>{5, 6, 7}));
  EXPECT_EQ(assets.anchor_weights[3][1], 0.375);
  EXPECT_EQ(assets.vertex_regions[18], 1);
  // Anchor positions of a simple vertex set follow a = v0 + w1 (v1 - v0) + w2 (v2 - v0).
  HandModel m;
  m.v_template.resize(V, 3);
  for (int v = 0; v < V; ++v) m.v_template.row(v) << v, v * v, 1.0;
  apply_region_assets(m, assets);
  const RowMatXd A = anchor_positions(m, m.v_template);
  EXPECT_NEAR(A(7, 1), 49 + 0.25 * (64 - 49) + 0.375 * (81 - 49), 1e-12);
  // A model with fewer vertices is refused.
  HandModel small;
  small.v_template.resize(10, 3);
  EXPECT_THROW(apply_region_assets(small, assets), oakink::InvalidInputError);
  // Round trip through save_region_assets.
  const std::string dir2 = dir + "/copy";
  save_region_assets(dir2, m);
  const RegionAssets back = load_region_assets(dir2, V);
  EXPECT_EQ(back.anchor_vertices, assets.anchor_vertices);
  EXPECT_EQ(back.anchor_weights, assets.anchor_weights);
  EXPECT_EQ(back.vertex_regions, assets.vertex_regions);
  // Errors name the file and line.
  { std::ofstream(dir + "/anchor/anchor_weight.txt") << "0.1 0.2\n0.3\n"; }
  try {
    load_region_assets(dir, V);
    FAIL() << "expected IOError";
  } catch (const oakink::IOError& e) {
    EXPECT_NE(std::string(e.what()).find("anchor_weight.txt line 2: 1 values, expected 2"), std::string::npos) << e.what();
  }
  { std::ofstream(dir + "/anchor/anchor_weight.txt") << "0.1 0.2\n"; }
  { std::ofstream(dir + "/anchor/face_vertex_idx.txt") << "0 1 99\n"; }
  EXPECT_THROW(load_region_assets(dir, V), oakink::IOError);
  EXPECT_THROW(load_region_assets(dir + "/missing", V), oakink::IOError);
}

#ifdef OAKINK_HAVE_MODEL_IO
TEST(OpenHand, RoundTripsThroughManoPickleAndOwnFormat) {
  const std::string dir = oakink::testing::temp_dir();
  for (Side side : {Side::Right, Side::Left}) {
    const HandModel m = open_hand(side);
    const std::string pkl = dir + (side == Side::Right ? "/open_right.pkl" : "/open_left.pkl");
    save_mano_pickle(m, pkl);
    LoadOptions lo;
    lo.side = side;
    lo.tip_vertex_ids = m.tip_vertex_ids;
    const HandModel back = load_mano_pickle(pkl, lo);
    EXPECT_LT((back.v_template - m.v_template).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((back.shapedirs - m.shapedirs).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((back.J_regressor - m.J_regressor).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((back.weights - m.weights).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(back.faces, m.faces);
    const std::string own = dir + "/open.oakhand";
    save_model(m, own);
    const HandModel b2 = load_model(own);
    EXPECT_EQ(b2.vertex_regions, m.vertex_regions);
    EXPECT_EQ(b2.anchor_vertices, m.anchor_vertices);
    EXPECT_EQ((b2.v_template - m.v_template).cwiseAbs().maxCoeff(), 0.0);
  }
}
#endif
