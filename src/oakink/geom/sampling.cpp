// Surface sampling (uniform, Poisson-disk by sample elimination), a nanoflann k-d tree and
// rigid ICP (point-to-point and point-to-plane).
#include "oakink/geom/sampling.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "oakink/core/errors.hpp"

namespace oakink::geom {

// ---------------------------------------------------------------------------------------
// Sampling

SurfaceSamples sample_uniform(const Mesh& mesh, int count, std::uint64_t seed) {
  require(count >= 0, "sample_uniform: count must be non-negative, got " + std::to_string(count) + ".");
  require(!mesh.empty(), "sample_uniform: the mesh has no faces.");
  validate(mesh, "sample_uniform mesh");
  const MatX3d normals = face_normals(mesh);
  std::vector<double> cdf(mesh.num_faces());
  double total = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    total += 0.5 * (b - a).cross(c - a).norm();
    cdf[f] = total;
  }
  require(total > 0, "sample_uniform: the mesh has zero surface area.");

  SurfaceSamples s;
  s.points.resize(count, 3);
  s.normals.resize(count, 3);
  s.barycentric.resize(count, 3);
  s.faces.resize(count);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    // upper_bound never lands on a zero-area face (its cdf step is empty).
    const double x = u01(rng) * total;
    const int f = std::min(int(std::upper_bound(cdf.begin(), cdf.end(), x) - cdf.begin()),
                           mesh.num_faces() - 1);
    // Uniform on the triangle: sqrt warp of the first coordinate (Osada et al. 2002).
    const double r1 = std::sqrt(u01(rng)), r2 = u01(rng);
    const Vec3 w(1 - r1, r1 * (1 - r2), r1 * r2);
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    s.points.row(i) = (w[0] * a + w[1] * b + w[2] * c).transpose();
    s.normals.row(i) = normals.row(f);
    s.barycentric.row(i) = w.transpose();
    s.faces[i] = f;
  }
  return s;
}

namespace {

// Max-heap of weights with decrease-key, for sample elimination.
class WeightHeap {
 public:
  explicit WeightHeap(const std::vector<double>& w) : key_(w), heap_(w.size()), pos_(w.size()) {
    for (std::size_t i = 0; i < w.size(); ++i) heap_[i] = int(i), pos_[i] = int(i);
    for (int i = int(heap_.size()) / 2 - 1; i >= 0; --i) down(i);
  }
  bool empty() const { return heap_.empty(); }
  int pop() {
    const int top = heap_[0];
    swap_at(0, int(heap_.size()) - 1);
    heap_.pop_back();
    pos_[top] = -1;
    if (!heap_.empty()) down(0);
    return top;
  }
  bool contains(int item) const { return pos_[item] >= 0; }
  void decrease(int item, double amount) {
    key_[item] -= amount;
    down(pos_[item]);
  }

 private:
  // Larger weight first; ties broken by the smaller index so results are deterministic.
  bool before(int a, int b) const { return key_[a] > key_[b] || (key_[a] == key_[b] && a < b); }
  void swap_at(int i, int j) {
    std::swap(heap_[i], heap_[j]);
    pos_[heap_[i]] = i;
    pos_[heap_[j]] = j;
  }
  void down(int i) {
    const int n = int(heap_.size());
    for (;;) {
      int best = i;
      const int l = 2 * i + 1, r = l + 1;
      if (l < n && before(heap_[l], heap_[best])) best = l;
      if (r < n && before(heap_[r], heap_[best])) best = r;
      if (best == i) return;
      swap_at(i, best);
      i = best;
    }
  }
  std::vector<double> key_;
  std::vector<int> heap_, pos_;
};

}  // namespace

SurfaceSamples sample_poisson_disk(const Mesh& mesh, int count, std::uint64_t seed) {
  require(count >= 0, "sample_poisson_disk: count must be non-negative, got " + std::to_string(count) + ".");
  constexpr int kOversampling = 5;
  const SurfaceSamples candidates = sample_uniform(mesh, kOversampling * count, seed);
  if (count == 0) return candidates;
  const int m = int(candidates.points.rows());
  double area = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  // Yuksel 2015, eq. 5 (2-D domain): the largest disk radius for `count` points is
  // r_max = sqrt(A / (2 sqrt(3) N)); neighbours interact within d_max = 2 r_max, with the
  // weight (1 - d / d_max)^8 (eq. 1) and d clamped below by d_min (eq. 6, beta 0.65, gamma 1.5).
  const double d_max = 2 * std::sqrt(area / (2 * std::sqrt(3.0) * count));
  const double d_min = d_max * (1 - std::pow(double(count) / m, 1.5)) * 0.65;
  const KdTree tree(candidates.points);
  std::vector<int> offsets(m + 1, 0), neighbours;
  std::vector<double> pair_weight, weight(m, 0.0);
  std::vector<int> found;
  for (int i = 0; i < m; ++i) {
    tree.radius(candidates.points.row(i).transpose(), d_max, found);
    for (int j : found) {
      if (j == i) continue;
      const double d = std::max(d_min, (candidates.points.row(i) - candidates.points.row(j)).norm());
      double w = 1 - d / d_max;
      w *= w, w *= w, w *= w;  // ^8
      neighbours.push_back(j);
      pair_weight.push_back(w);
      weight[i] += w;
    }
    offsets[i + 1] = int(neighbours.size());
  }
  WeightHeap heap(weight);
  for (int removed = 0; removed < m - count; ++removed) {
    const int i = heap.pop();
    for (int e = offsets[i]; e < offsets[i + 1]; ++e)
      if (heap.contains(neighbours[e])) heap.decrease(neighbours[e], pair_weight[e]);
  }
  std::vector<int> keep;
  keep.reserve(count);
  for (int i = 0; i < m; ++i)
    if (heap.contains(i)) keep.push_back(i);
  SurfaceSamples s;
  s.points.resize(count, 3);
  s.normals.resize(count, 3);
  s.barycentric.resize(count, 3);
  s.faces.resize(count);
  for (int r = 0; r < count; ++r) {
    s.points.row(r) = candidates.points.row(keep[r]);
    s.normals.row(r) = candidates.normals.row(keep[r]);
    s.barycentric.row(r) = candidates.barycentric.row(keep[r]);
    s.faces[r] = candidates.faces[keep[r]];
  }
  return s;
}

// ---------------------------------------------------------------------------------------
// KdTree

namespace {
struct PointCloudAdaptor {
  const MatX3d* points;
  std::size_t kdtree_get_point_count() const { return std::size_t(points->rows()); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)(Eigen::Index(i), Eigen::Index(dim)); }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using NanoTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>,
                                                     PointCloudAdaptor, 3, std::uint32_t>;
}  // namespace

struct KdTree::Impl {
  MatX3d points;
  PointCloudAdaptor adaptor;
  std::unique_ptr<NanoTree> tree;
};

KdTree::KdTree(const MatX3d& points) : impl_(std::make_unique<Impl>()) {
  require(points.allFinite(), "KdTree: the points must have finite coordinates.");
  impl_->points = points;
  impl_->adaptor.points = &impl_->points;
  impl_->tree = std::make_unique<NanoTree>(3, impl_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

int KdTree::nearest(const Vec3& q, double* squared_distance) const {
  std::uint32_t index = 0;
  double d2 = std::numeric_limits<double>::infinity();
  if (impl_->points.rows() == 0 || impl_->tree->knnSearch(q.data(), 1, &index, &d2) == 0) {
    if (squared_distance) *squared_distance = std::numeric_limits<double>::infinity();
    return -1;
  }
  if (squared_distance) *squared_distance = d2;
  return int(index);
}

void KdTree::knn(const Vec3& q, int k, std::vector<int>& indices, std::vector<double>& squared_distances) const {
  indices.clear();
  squared_distances.clear();
  const std::size_t n = std::min<std::size_t>(std::size_t(std::max(k, 0)), std::size_t(impl_->points.rows()));
  if (n == 0) return;
  std::vector<std::uint32_t> idx(n);
  squared_distances.resize(n);
  const std::size_t got = impl_->tree->knnSearch(q.data(), n, idx.data(), squared_distances.data());
  squared_distances.resize(got);
  indices.assign(idx.begin(), idx.begin() + std::ptrdiff_t(got));
}

void KdTree::radius(const Vec3& q, double radius_m, std::vector<int>& indices) const {
  indices.clear();
  if (impl_->points.rows() == 0 || !(radius_m > 0)) return;
  std::vector<std::pair<std::uint32_t, double>> hits;
  nanoflann::SearchParams params;
  params.sorted = false;
  impl_->tree->radiusSearch(q.data(), radius_m * radius_m, hits, params);
  indices.reserve(hits.size());
  for (const auto& h : hits) indices.push_back(int(h.first));
}

const MatX3d& KdTree::points() const { return impl_->points; }

// ---------------------------------------------------------------------------------------
// ICP

namespace {

// Least-squares rigid transform with R * p + t ~ q (Kabsch 1976 / Umeyama 1991 without scale).
void kabsch(const std::vector<Vec3>& p, const std::vector<Vec3>& q, Eigen::Matrix3d& R, Vec3& t) {
  Vec3 pc = Vec3::Zero(), qc = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) pc += p[i], qc += q[i];
  pc /= double(p.size());
  qc /= double(q.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) H += (p[i] - pc) * (q[i] - qc).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  R = svd.matrixV() * D * svd.matrixU().transpose();
  t = qc - R * pc;
}

Eigen::Matrix3d rotation_from_vector(const Vec3& w) {
  const double angle = w.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

}  // namespace

IcpResult icp(const MatX3d& source, const MatX3d& target, const IcpOptions& options,
              const MatX3d* target_normals) {
  require(source.rows() >= 3, "icp: the source needs at least 3 points, got " + std::to_string(source.rows()) + ".");
  require(target.rows() >= 1, "icp: the target point set is empty.");
  require(source.allFinite() && target.allFinite(), "icp: the point coordinates must be finite.");
  require(options.max_iterations >= 0, "icp: max_iterations must be non-negative.");
  const bool plane = options.method == IcpMethod::PointToPlane;
  if (plane) {
    require(target_normals != nullptr && target_normals->rows() == target.rows(),
            "icp: point-to-plane needs target_normals with one row per target point.");
    require(target_normals->allFinite(), "icp: the target normals must be finite.");
  }
  const KdTree tree(target);
  const double max_d2 = options.max_correspondence_m * options.max_correspondence_m;

  IcpResult result;
  std::vector<Vec3> p, q, n;
  double previous_rms = std::numeric_limits<double>::infinity();
  for (;;) {
    // Correspondences under the current transform.
    p.clear();
    q.clear();
    n.clear();
    double sum2 = 0;
    for (Eigen::Index i = 0; i < source.rows(); ++i) {
      const Vec3 x = result.R * source.row(i).transpose() + result.t;
      double d2 = 0;
      const int j = tree.nearest(x, &d2);
      if (!(d2 <= max_d2)) continue;
      p.push_back(x);
      q.push_back(target.row(j).transpose());
      if (plane) n.push_back(target_normals->row(j).transpose());
      sum2 += d2;
    }
    result.correspondences = int(p.size());
    if (p.size() < 3) {
      result.rms_m = p.empty() ? std::numeric_limits<double>::infinity() : std::sqrt(sum2 / double(p.size()));
      result.termination = "fewer than 3 source points have a target point within max_correspondence_m";
      break;
    }
    result.rms_m = std::sqrt(sum2 / double(p.size()));
    if (std::abs(previous_rms - result.rms_m) < options.tolerance || result.rms_m == 0) {
      result.converged = true;
      result.termination = "the RMS residual changed by less than the tolerance";
      break;
    }
    if (result.iterations >= options.max_iterations) {
      result.termination = "reached max_iterations";
      break;
    }
    previous_rms = result.rms_m;

    Eigen::Matrix3d dR;
    Vec3 dt;
    if (!plane) {
      kabsch(p, q, dR, dt);
    } else {
      // r_i = n_i . (p_i + w x p_i + dt - q_i), linear in (w, dt) (Chen & Medioni 1992).
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
      for (std::size_t i = 0; i < p.size(); ++i) {
        Eigen::Matrix<double, 6, 1> J;
        J << p[i].cross(n[i]), n[i];
        const double r = n[i].dot(p[i] - q[i]);
        A += J * J.transpose();
        b -= J * r;
      }
      // Minimum-norm solution: planar or symmetric targets leave directions unconstrained.
      const Eigen::Matrix<double, 6, 1> x = A.completeOrthogonalDecomposition().solve(b);
      dR = rotation_from_vector(x.head<3>());
      dt = x.tail<3>();
    }
    result.R = dR * result.R;
    result.t = dR * result.t + dt;
    ++result.iterations;
  }
  // Re-orthonormalise against drift from many compositions.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(result.R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  result.R = svd.matrixU() * svd.matrixV().transpose();
  return result;
}

std::string IcpResult::summary() const {
  const double angle_deg = std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "ICP %s after %d iterations (%s): RMS residual %.3g m over %d correspondences; "
                "rotation %.4g deg, translation %.4g m.",
                converged ? "converged" : "did not converge", iterations, termination.c_str(), rms_m,
                correspondences, angle_deg, t.norm());
  return buf;
}

}  // namespace oakink::geom
