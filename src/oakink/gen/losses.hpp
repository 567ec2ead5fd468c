#pragma once
// The training losses of GrabNet's CoarseNet and RefineNet as OakInk trains them
// (GENERATION.md section 2; GN:grabnet/train/trainer.py#L319-392, OGG coarse_net.py#L169-233,
// refine_net.py#L244-251). With V hand vertices, N object points, B samples, k = kl_coef:
//
//   h2o_v  = |hand vertex v - nearest object point|                  (unsigned)
//   o2h_n  = |object point n - nearest hand vertex u| * sign(normal_u . (p_n - hand_u))
//            (negative inside the hand; GN point2point_signed with the hand's vertex normals)
//   KL     = kl_coef * mean_b sum_z KL(N(mu, std) || N(0, 1))
//          = kl_coef * mean_b sum_z (-log std + (std^2 + mu^2) / 2 - 1/2)
//   h2o    = a_h2o (1 - k) mean_{b,v} | |h2o_v| - |h2o_gt_v| | * w2_v
//   o2h    = a_o2h (1 - k) mean_{b,n} |o2h_n - o2h_gt_n| * c_n,  c_n = 1, 0.1 where the ground
//            truth o2h_gt_n is not in (-0.005, 0.01) m, then 1.5 where the prediction o2h_n < 0
//            (the 1.5 overrides the 0.1)
//   vertex = a_v (1 - k) mean_{b,v,xyz} |V_gt - V| * (w_v for CoarseNet, w2_v for RefineNet)
//   edge   = a_e (1 - k) mean_{b,e,xyz} |(V_i - V_j) - (V_gt_i - V_gt_j)| over the edges (i, j)
//   CoarseNet total = KL + h2o + o2h + vertex + edge;  RefineNet total = h2o + vertex + edge
// where w is the per-vertex contact weight (contact_weights below; GrabNet ships
// rhand_weight.npy instead) and w2 = w^(1/2.5).
// HoverGen's RefineHandoverNet (OGG refine_handover_net.py#L195-226, RefineLossWeights::handover):
//   h2h_v  = |hand vertex v - nearest giver-hand vertex|               (unsigned)
//   h2h    = a_h2h (1 - k) mean_{b,v} | h2h_v - h2h_gt_v | * w_v
//   h2o weighted by w (not w2), vertex by w2; total = h2o + h2h + vertex + edge
// (CoarseHandoverNet's loss is CoarseNet's, OGG coarse_handover_net.py compute_loss).
#include <array>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/hand/model.hpp"

namespace oakink::gen {

using hand::RowMatXd;

// GN/OGG CoarseNet (identical in both).
struct CoarseLossWeights {
  double kl_coef = 0.005;  // KL weight, and every other term is multiplied by (1 - kl_coef)
  double h2o = 35, o2h = 30, vertex = 35, edge = 30;
  double band_low_m = -0.005, band_high_m = 0.01;  // o2h ground-truth band with weight 1
  double far_weight = 0.1, inside_weight = 1.5;
};

// RefineNet, OakInk's weights (OGG refine_net.py#L244-251; GN: vertex 20, edge 10).
struct RefineLossWeights {
  double kl_coef = 0.005;  // only for the (1 - kl_coef) factor (GN keeps it on RefineNet too)
  double h2o = 35, vertex = 35, edge = 30;
  double h2h = 0;                 // HoverGen's giver-distance term (0: none, GraspGen / IntGen)
  bool h2o_raw_weights = false;   // h2o weighted by w instead of w2 and vertex by w2 (HoverGen)
  static RefineLossWeights grabnet() { return {0.005, 35, 20, 10}; }
  // OGG refine_handover_net.py#L215-226: h2o 35 (w), h2h 35 (w), vertex 20 (w2), edge 30.
  static RefineLossWeights handover() { return {0.005, 35, 20, 30, 35, true}; }
};

// Weighted terms (each already multiplied by its weight and (1 - kl_coef)); total their sum.
struct LossTerms {
  double kl = 0, h2o = 0, o2h = 0, vertex = 0, edge = 0, total = 0;
  double h2h = 0;  // HoverGen's RefineNet only
  LossTerms& operator+=(const LossTerms& o);
  LossTerms operator*(double s) const;
};

// The unique undirected edges of the faces, (min, max) pairs sorted lexicographically (instead
// of GrabNet's verts_per_edge.npy, whose 2,315 pairs are as many as MANO's 778 vertices and
// 1,538 faces, open at the wrist, have edges: 778 + 1,538 - 1 by Euler's formula; the file
// itself was not compared). \pre no negative or repeated index in a face
std::vector<std::array<int, 2>> hand_edges(const geom::MatX3i& faces);

// Per-vertex contact weights from ground-truth hands (instead of GrabNet's rhand_weight.npy):
//   f_v = (number of grasps whose vertex v is within radius_m of the object surface) / #grasps
//   w_v = f_v / max_u f_u   (in [0, 1]; all 1 when no vertex is ever in contact)
// Counting happens over the grasps given (a training set's train split); the frequencies
// before normalisation are also returned.
struct ContactWeights {
  Eigen::VectorXd weights;    // V, in [0, 1]
  Eigen::VectorXd frequency;  // V, in [0, 1]
  int grasps = 0;
  double radius_m = 0.005;
};
// Accumulates grasps one at a time, each as the unsigned distance (m) of every hand vertex to
// the object's surface (e.g. |signed distance| from geom). A vertex counts as in contact when
// its distance is <= radius_m. With no grasp added, frequency is 0 and every weight 1.
class ContactCounter {
 public:
  // \pre num_vertices >= 1, radius_m > 0
  explicit ContactCounter(int num_vertices, double radius_m = 0.005);
  // \pre num_vertices finite values >= 0
  void add(const Eigen::VectorXd& surface_distance_m);
  ContactWeights result() const;

 private:
  Eigen::VectorXd counts_;
  int grasps_ = 0;
  double radius_m_;
};

// The loss terms on small inputs given as Eigen (double in; float32 inside, the same code the
// trainer runs; values only, no gradient). Per sample b: hand vertices V x 3 (prediction and
// ground truth, m), object points N x 3 (m, N the same for every sample); the hand's faces
// give its vertex normals (the o2h sign) and its edges (hand_edges); contact_weights is w
// (V values >= 0). The ground truth's h2o / o2h are computed here. \pre B >= 1, matching
// sizes, finite values; for CoarseNet mu and std B x 16, std > 0
struct LossInput {
  std::vector<geom::MatX3d> verts, gt_verts, object;
  std::vector<geom::MatX3d> giver;  // V x 3 per sample: the giver's hand (RefineLossWeights::h2h > 0 only)
  RowMatXd mu, std;  // B x 16 (CoarseNet only)
};
LossTerms coarse_loss_terms(const LossInput& in, const Eigen::VectorXd& contact_weights, const geom::MatX3i& faces,
                            const CoarseLossWeights& w = {});
LossTerms refine_loss_terms(const LossInput& in, const Eigen::VectorXd& contact_weights, const geom::MatX3i& faces,
                            const RefineLossWeights& w = {});

}  // namespace oakink::gen
