#include "oakink/geom/sdf.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_map>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/core/progress.hpp"

namespace oakink::geom {

namespace {

// Runs fn(begin, end) over [0, n) in chunks of `grain` on all hardware threads; rethrows the
// first exception a worker raised.
template <class Fn>
void parallel_for(std::size_t n, std::size_t grain, Fn&& fn) {
  const std::size_t chunks = (n + grain - 1) / grain;
  const std::size_t threads =
      std::min<std::size_t>(std::size_t(hardware_threads()), chunks);
  if (threads <= 1) {
    if (n > 0) fn(std::size_t(0), n);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    try {
      for (;;) {
        const std::size_t begin = next.fetch_add(grain);
        if (begin >= n) break;
        fn(begin, std::min(n, begin + grain));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace

// Pseudo-normals (Baerentzen & Aanaes 2005): the sign of (p - c).n at the closest point c,
// with n the face normal, the sum of the two face normals of an edge, or the angle-weighted
// sum of the face normals around a vertex, is exact for a closed, oriented manifold.
struct SignedDistance::Impl {
  Impl(const Mesh& mesh, SignMethod m) : method(m) {
    if (method == SignMethod::WindingNumber) {
      winding.emplace(mesh);
      bvh = &winding->bvh();  // one tree for both the distance and the sign
      return;
    }
    own_bvh.emplace(mesh);
    bvh = &*own_bvh;
    const int nf = mesh.num_faces();
    face_normal.resize(nf);
    edge_normal.resize(std::size_t(3) * nf);
    vertex_normal.assign(mesh.num_vertices(), Vec3::Zero());
    std::unordered_map<std::uint64_t, Vec3> edge_sum;
    edge_sum.reserve(std::size_t(3) * nf);
    auto edge_key = [](int i, int j) {
      if (i > j) std::swap(i, j);
      return (std::uint64_t(std::uint32_t(i)) << 32) | std::uint32_t(j);
    };
    for (int f = 0; f < nf; ++f) {
      Vec3 x[3];
      mesh.triangle(f, x[0], x[1], x[2]);
      Vec3 n = (x[1] - x[0]).cross(x[2] - x[0]);
      const double len = n.norm();
      n = len > 0 ? Vec3(n / len) : Vec3(Vec3::Zero());
      face_normal[f] = n;
      for (int k = 0; k < 3; ++k) {
        const Vec3 e1 = x[(k + 1) % 3] - x[k], e2 = x[(k + 2) % 3] - x[k];
        const double l1 = e1.norm(), l2 = e2.norm();
        if (l1 > 0 && l2 > 0) {
          const double angle = std::acos(std::clamp(e1.dot(e2) / (l1 * l2), -1.0, 1.0));
          vertex_normal[mesh.F(f, k)] += angle * n;
        }
        // try_emplace with an explicit zero: Eigen vectors are not zero-initialised.
        edge_sum.try_emplace(edge_key(mesh.F(f, k), mesh.F(f, (k + 1) % 3)), Vec3::Zero()).first->second += n;
      }
    }
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        edge_normal[std::size_t(3) * f + k] = edge_sum.at(edge_key(mesh.F(f, k), mesh.F(f, (k + 1) % 3)));
  }

  // Pseudo-normal of the feature of face f that holds the point with weights bary.
  Vec3 pseudo_normal(int f, const Vec3& bary) const {
    const MatX3i& F = bvh->faces();
    const int zeros = int(bary[0] == 0) + int(bary[1] == 0) + int(bary[2] == 0);
    if (zeros >= 2) {
      int k;
      bary.maxCoeff(&k);
      return vertex_normal[F(f, k)];
    }
    if (zeros == 1) {
      const int k = bary[0] == 0 ? 0 : (bary[1] == 0 ? 1 : 2);
      return edge_normal[std::size_t(3) * f + (k + 1) % 3];  // the edge opposite corner k
    }
    return face_normal[f];
  }

  double query(const Vec3& p, ClosestPoint* closest) const {
    ClosestPoint cp = bvh->closest_point(p);
    double d = cp.distance;
    if (d > 0) {
      bool inside;
      if (method == SignMethod::WindingNumber)
        inside = winding->inside(p);
      else
        inside = (p - cp.point).dot(pseudo_normal(cp.face, cp.barycentric)) < 0;
      if (inside) d = -d;
    }
    if (closest) *closest = cp;
    return d;
  }

  SignMethod method;
  std::optional<WindingNumber> winding;
  std::optional<Bvh> own_bvh;  // for SignMethod::PseudoNormal
  const Bvh* bvh = nullptr;    // winding->bvh() or own_bvh
  std::vector<Vec3> face_normal;    // #F unit normals
  std::vector<Vec3> edge_normal;    // 3 per face: edge F(f, k) -> F(f, k + 1)
  std::vector<Vec3> vertex_normal;  // #V angle-weighted sums
};

SignedDistance::SignedDistance(const Mesh& mesh, SignMethod method)
    : impl_(std::make_unique<Impl>(mesh, method)) {}
SignedDistance::~SignedDistance() = default;
SignedDistance::SignedDistance(SignedDistance&&) noexcept = default;
SignedDistance& SignedDistance::operator=(SignedDistance&&) noexcept = default;

double SignedDistance::operator()(const Vec3& p) const { return impl_->query(p, nullptr); }

double SignedDistance::query(const Vec3& p, ClosestPoint* closest) const {
  return impl_->query(p, closest);
}

Eigen::VectorXd SignedDistance::operator()(const MatX3d& points) const {
  Eigen::VectorXd out(points.rows());
  parallel_for(std::size_t(points.rows()), 256, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) out[Eigen::Index(i)] = impl_->query(points.row(Eigen::Index(i)).transpose(), nullptr);
  });
  return out;
}

const Bvh& SignedDistance::bvh() const { return *impl_->bvh; }

Eigen::VectorXd signed_distance(const Mesh& mesh, const MatX3d& points, SignMethod method) {
  return SignedDistance(mesh, method)(points);
}

SdfGrid::SdfGrid(const SignedDistance& sdf, const AABB& bounds, double pitch_m, double padding_m) {
  require(bounds.valid() && bounds.min.allFinite() && bounds.max.allFinite(),
          "SdfGrid: the bounds are empty or not finite");
  require(std::isfinite(pitch_m) && pitch_m > 0,
          "SdfGrid: pitch_m must be positive, got " + std::to_string(pitch_m));
  require(std::isfinite(padding_m) && padding_m >= 0,
          "SdfGrid: padding_m must be >= 0, got " + std::to_string(padding_m));
  const Vec3 lo = bounds.min - Vec3::Constant(padding_m);
  const Vec3 extent = bounds.max - bounds.min + Vec3::Constant(2 * padding_m);
  int n[3];
  double total = 1;
  for (int k = 0; k < 3; ++k) {
    // A node count that covers the box; the tiny slack keeps exact multiples from adding a node.
    const double cells = std::ceil(extent[k] / pitch_m * (1 - 1e-12));
    require(cells < 1 << 28, "SdfGrid: pitch " + std::to_string(pitch_m) +
                                 " m is too fine for a box of " + std::to_string(extent[k]) + " m");
    n[k] = std::max(2, int(cells) + 1);
    total *= n[k];
  }
  require(total <= double(1 << 28),
          "SdfGrid: " + std::to_string(n[0]) + " x " + std::to_string(n[1]) + " x " +
              std::to_string(n[2]) + " nodes exceed the limit of 2^28; use a coarser pitch");
  grid_.origin = lo;
  grid_.pitch = pitch_m;
  grid_.nx = n[0];
  grid_.ny = n[1];
  grid_.nz = n[2];
  grid_.values.resize(std::size_t(total));
  const std::size_t rows = std::size_t(n[1]) * n[2];  // one x-row per (j, k)
  std::optional<Progress> progress;
  if (total > 4e6) progress.emplace("sdf grid", rows);
  parallel_for(rows, 16, [&](std::size_t begin, std::size_t end) {
    for (std::size_t r = begin; r < end; ++r) {
      const int j = int(r % std::size_t(n[1])), k = int(r / std::size_t(n[1]));
      for (int i = 0; i < n[0]; ++i) grid_.values[grid_.index(i, j, k)] = sdf(grid_.point(i, j, k));
    }
    if (progress) progress->advance(end - begin);
  });
  if (progress) progress->finish();
}

SdfGrid::SdfGrid(Grid3 grid) : grid_(std::move(grid)) {
  require(grid_.nx >= 2 && grid_.ny >= 2 && grid_.nz >= 2,
          "SdfGrid: a grid needs at least 2 nodes per axis, got " + std::to_string(grid_.nx) +
              " x " + std::to_string(grid_.ny) + " x " + std::to_string(grid_.nz));
  require(std::isfinite(grid_.pitch) && grid_.pitch > 0 && grid_.origin.allFinite(),
          "SdfGrid: the grid pitch must be positive and the origin finite");
  require(grid_.values.size() == std::size_t(grid_.nx) * grid_.ny * grid_.nz,
          "SdfGrid: " + std::to_string(grid_.values.size()) + " values for " +
              std::to_string(grid_.nx) + " x " + std::to_string(grid_.ny) + " x " +
              std::to_string(grid_.nz) + " nodes");
  for (std::size_t i = 0; i < grid_.values.size(); ++i)
    require(std::isfinite(grid_.values[i]), "SdfGrid: value " + std::to_string(i) + " is not finite");
}

namespace {

// Trilinear interpolation of g at p clamped into the grid, plus the distance to the box;
// writes the gradient of that extension when `gradient` is set.
double evaluate(const Grid3& g, const Vec3& p, Vec3* gradient) {
  // Not require(): that would build the message string on every lookup.
  if (g.nx < 2) throw InvalidInputError("SdfGrid: the grid is empty (default-constructed)");
  return interpolate_grid(g.nx, g.ny, g.nz, g.origin, g.pitch, [&g](int i, int j, int k) { return g.at(i, j, k); }, p,
                          gradient);
}

}  // namespace

double SdfGrid::value(const Vec3& p) const { return evaluate(grid_, p, nullptr); }

double SdfGrid::value_and_gradient(const Vec3& p, Vec3* gradient) const {
  return evaluate(grid_, p, gradient);
}

}  // namespace oakink::geom
