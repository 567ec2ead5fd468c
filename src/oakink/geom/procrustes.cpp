#include "oakink/geom/procrustes.hpp"

#include <Eigen/SVD>

#include "oakink/core/errors.hpp"

namespace oakink::geom {

MatX3d align_similarity(const MatX3d& pred, const MatX3d& gt) {
  require(pred.rows() == gt.rows() && pred.rows() >= 1, "align_similarity: pred and gt need the same rows (>= 1).");
  const Eigen::RowVector3d t1 = gt.colwise().mean(), t2 = pred.colwise().mean();
  MatX3d a = gt.rowwise() - t1, b = pred.rowwise() - t2;
  const double s1 = a.norm() + 1e-8, s2 = b.norm() + 1e-8;
  a /= s1;
  b /= s2;
  // scipy.linalg.orthogonal_procrustes(a, b): u, w, vt = svd(a^T b); R = u vt; scale = sum(w).
  const Eigen::Matrix3d M = a.transpose() * b;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  const double scale = svd.singularValues().sum();
  MatX3d out = (b * R.transpose()) * (scale * s1);
  out.rowwise() += t1;
  return out;
}

}  // namespace oakink::geom
