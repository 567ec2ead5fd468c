#include "oakink/hand/interior.hpp"

#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/sampling.hpp"

namespace oakink::hand {

std::vector<InsidePoint> points_inside_hand(const geom::Mesh& hand, const geom::MatX3d& points, bool derivatives) {
  require(hand.num_vertices() > 0 && hand.num_faces() > 0, "points_inside_hand: the hand mesh is empty");
  std::vector<InsidePoint> inside;
  constexpr double kMargin = 0.01, kSpread = 0.002, kReach = 0.006;
  const geom::MatX3d& verts = hand.V;
  const Eigen::Array3d lo = verts.colwise().minCoeff().transpose().array() - kMargin;
  const Eigen::Array3d hi = verts.colwise().maxCoeff().transpose().array() + kMargin;
  std::vector<int> near;
  for (int i = 0; i < int(points.rows()); ++i) {
    const Eigen::Array3d q = points.row(i).transpose().array();
    if ((q >= lo).all() && (q <= hi).all()) near.push_back(i);
  }
  if (near.empty()) return inside;
  const geom::KdTree tree(verts);
  const geom::MatX3d normals = geom::vertex_normals(hand);
  std::vector<int> nn;
  std::vector<double> wk;
  for (int i : near) {
    const geom::Vec3 q = points.row(i).transpose();
    double d1 = 0;
    const int v1 = tree.nearest(q, &d1);
    if (v1 < 0 || d1 > kMargin * kMargin) continue;
    // Clearly outside by the nearest vertex's plane (> s): the weighted depth is positive too
    // unless vertices within a few mm disagree by more than s.
    if ((q - verts.row(v1).transpose()).dot(normals.row(v1).transpose()) > kSpread) continue;
    d1 = std::sqrt(d1);
    tree.radius(q, d1 + kReach, nn);
    double wsum = 0, depth = 0;
    wk.resize(nn.size());
    for (std::size_t k = 0; k < nn.size(); ++k) {
      const geom::Vec3 dq = q - verts.row(nn[k]).transpose();
      wk[k] = std::exp(-(dq.squaredNorm() - d1 * d1) / (kSpread * kSpread));
      wsum += wk[k];
      depth += wk[k] * dq.dot(normals.row(nn[k]).transpose());
    }
    if (!(wsum > 0)) continue;
    depth /= wsum;
    if (depth >= 0) continue;
    InsidePoint p;
    p.index = i;
    p.depth = depth;
    if (derivatives) {
      // d depth / d v_k = (w_k / W) (-n_k + (a_k - depth) d log w_k / d v_k), with
      // a_k = (q - v_k).n_k and d log w_k / d v_k = 2 (q - v_k) / s^2 (the d_1 factor of the
      // weights cancels in the ratio).
      p.d_vertex.reserve(nn.size());
      for (std::size_t k = 0; k < nn.size(); ++k) {
        const geom::Vec3 dq = q - verts.row(nn[k]).transpose();
        const geom::Vec3 n = normals.row(nn[k]).transpose();
        const geom::Vec3 dv = -n + (dq.dot(n) - depth) * (2.0 / (kSpread * kSpread)) * dq;
        p.d_vertex.emplace_back(nn[k], (wk[k] / wsum) * dv);
      }
    }
    inside.push_back(std::move(p));
  }
  return inside;
}

}  // namespace oakink::hand
