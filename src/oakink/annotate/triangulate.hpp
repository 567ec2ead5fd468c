#pragma once
// Multi-view triangulation of the 21 hand keypoints (the fit's initialisation): a
// confidence-weighted linear DLT on undistorted pixels (EasyMocap's batch_triangulate, each
// row c (u P_2 - P_0), c (v P_2 - P_1)), then outlier rejection by reprojection: while a
// joint's worst view reprojects further than max_reproj_px and more than min_views remain,
// that view is dropped and the joint triangulated again (EasyMocap drops every view beyond
// 50 px once; dropping the worst one at a time also removes an outlier that drags the
// first solution towards itself). With 3 or more views a consensus step comes first: the
// pair of views whose point the other views agree with best (truncated reprojection cost)
// picks the views to keep (EasyMocap's iterative triangulator tries subsets of views too).
#include <Eigen/Dense>
#include <vector>

#include "oakink/annotate/camera.hpp"
#include "oakink/annotate/io.hpp"

namespace oakink::annotate {

struct TriangulateOptions {
  double min_conf = 0.3;        // confidences below are treated as 0 (EasyMocap's --thres2d)
  int min_views = 2;            // a joint needs this many views
  double max_reproj_px = 20;    // views reprojecting further are dropped, worst first (px)
  double consensus_px = 15;     // inlier threshold of the consensus step (px; 0: no consensus)
};

struct TriangulatedHand {
  Eigen::Matrix<double, 21, 3> X = Eigen::Matrix<double, 21, 3>::Zero();  // world (m)
  Eigen::Matrix<double, 21, 1> conf = Eigen::Matrix<double, 21, 1>::Zero();  // mean 2D conf of the views used; 0 = none
  Eigen::Matrix<double, 21, 1> reproj_px = Eigen::Matrix<double, 21, 1>::Zero();  // mean reprojection error of the views used
  Eigen::Matrix<int, 21, 1> views = Eigen::Matrix<int, 21, 1>::Zero();  // views used per joint
  int dropped = 0;  // (joint, view) observations rejected as outliers
  int joints() const { return int((conf.array() > 0).count()); }
};

// \pre views.size() == cameras.size()
TriangulatedHand triangulate_hand(const std::vector<CaptureCamera>& cameras, const std::vector<HandKeypoints>& views,
                                  const TriangulateOptions& options = {});

// One point from >= 2 (undistorted pixel, projection, weight) observations (DLT, SVD).
Vec3 triangulate_point(const std::vector<Eigen::Matrix<double, 3, 4>>& P, const std::vector<Vec2>& uv,
                       const std::vector<double>& w);

}  // namespace oakink::annotate
