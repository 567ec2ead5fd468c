// Confidence-weighted DLT triangulation with reprojection outlier rejection.
#include "oakink/annotate/triangulate.hpp"

#include <Eigen/SVD>
#include <limits>

#include "oakink/core/errors.hpp"

namespace oakink::annotate {

Vec3 triangulate_point(const std::vector<Eigen::Matrix<double, 3, 4>>& P, const std::vector<Vec2>& uv,
                       const std::vector<double>& w) {
  const int n = int(P.size());
  Eigen::MatrixXd A(2 * n, 4);
  for (int i = 0; i < n; ++i) {
    A.row(2 * i) = w[i] * (uv[i].x() * P[i].row(2) - P[i].row(0));
    A.row(2 * i + 1) = w[i] * (uv[i].y() * P[i].row(2) - P[i].row(1));
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  return h.head<3>() / h(3);
}

TriangulatedHand triangulate_hand(const std::vector<CaptureCamera>& cameras, const std::vector<HandKeypoints>& views,
                                  const TriangulateOptions& options) {
  require(views.size() == cameras.size(), "triangulate_hand: one keypoint set per camera");
  const int C = int(cameras.size());
  std::vector<Eigen::Matrix<double, 3, 4>> Pall(C);
  for (int c = 0; c < C; ++c) Pall[c] = cameras[c].projection();
  TriangulatedHand out;
  for (int j = 0; j < 21; ++j) {
    std::vector<int> used;
    for (int c = 0; c < C; ++c) {
      const double conf = views[c].uvc(j, 2);
      if (conf >= options.min_conf && conf > 0 && views[c].uvc.row(j).allFinite()) used.push_back(c);
    }
    // Consensus first (3 or more views, MSAC): of the points triangulated from each pair of
    // views, the one with the smallest truncated cost sum min(e, t)^2 over the views (t =
    // consensus_px) picks the views to keep (those within t). Two outliers among four views
    // cannot then outvote two inliers through the joint DLT.
    if (used.size() >= 3 && options.consensus_px > 0) {
      std::vector<int> best;
      double best_cost = std::numeric_limits<double>::infinity();
      const double t = options.consensus_px;
      for (std::size_t a = 0; a < used.size(); ++a)
        for (std::size_t b = a + 1; b < used.size(); ++b) {
          const int ca = used[a], cb = used[b];
          const Vec3 X = triangulate_point(
              {Pall[ca], Pall[cb]},
              {cameras[ca].undistort(views[ca].uvc.row(j).head<2>().transpose()),
               cameras[cb].undistort(views[cb].uvc.row(j).head<2>().transpose())},
              {views[ca].uvc(j, 2), views[cb].uvc(j, 2)});
          std::vector<int> in;
          double cost = 0;
          for (int c : used) {
            const Vec3 Xc = cameras[c].to_camera(X);
            const double e = Xc.z() > 1e-6
                                 ? (cameras[c].project_camera(Xc) - views[c].uvc.row(j).head<2>().transpose()).norm()
                                 : std::numeric_limits<double>::infinity();
            cost += std::min(e, t) * std::min(e, t);
            if (e <= t) in.push_back(c);
          }
          if (cost < best_cost) best = in, best_cost = cost;
        }
      if (best.size() >= 2) {
        out.dropped += int(used.size() - best.size());
        used = best;
      }
    }
    while (int(used.size()) >= std::max(2, options.min_views)) {
      std::vector<Eigen::Matrix<double, 3, 4>> P;
      std::vector<Vec2> uv;
      std::vector<double> w;
      for (int c : used) {
        P.push_back(Pall[c]);
        uv.push_back(cameras[c].undistort(views[c].uvc.row(j).head<2>().transpose()));
        w.push_back(views[c].uvc(j, 2));
      }
      const Vec3 X = triangulate_point(P, uv, w);
      // Reprojection errors (distorted pixels); points behind a camera count as outliers.
      int worst = -1;
      double worst_err = 0, sum_err = 0;
      for (std::size_t k = 0; k < used.size(); ++k) {
        const CaptureCamera& cam = cameras[used[k]];
        const Vec3 Xc = cam.to_camera(X);
        const double err = Xc.z() > 1e-6 ? (cam.project_camera(Xc) - views[used[k]].uvc.row(j).head<2>().transpose()).norm()
                                         : 1e9;
        sum_err += err;
        if (err > worst_err) worst_err = err, worst = int(k);
      }
      if (worst_err > options.max_reproj_px && int(used.size()) > std::max(2, options.min_views)) {
        used.erase(used.begin() + worst);
        ++out.dropped;
        continue;
      }
      if (worst_err > options.max_reproj_px) break;  // two views that disagree: no joint
      out.X.row(j) = X.transpose();
      double conf = 0;
      for (double x : w) conf += x;
      out.conf(j) = conf / double(w.size());
      out.reproj_px(j) = sum_err / double(used.size());
      out.views(j) = int(used.size());
      break;
    }
  }
  return out;
}

}  // namespace oakink::annotate
