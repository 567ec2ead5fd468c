#include "oakink/metrics/convex_decomposition.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <cstdint>
#include <limits>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <unordered_map>

#include "oakink/core/errors.hpp"
#include "oakink/geom/voxelize.hpp"
#include "oakink/metrics/convex_hull.hpp"

namespace oakink::metrics {

namespace {

using Voxel = std::array<int, 3>;

struct Part {
  std::vector<Voxel> voxels;
  std::array<int, 3> lo{}, hi{};  // inclusive voxel bounds
  double concavity = 0;           // m^3: hull volume minus solid volume
  bool final = false;
};

void update_bounds(Part& p) {
  p.lo = {INT_MAX, INT_MAX, INT_MAX};
  p.hi = {INT_MIN, INT_MIN, INT_MIN};
  for (const auto& v : p.voxels)
    for (int c = 0; c < 3; ++c) {
      p.lo[c] = std::min(p.lo[c], v[c]);
      p.hi[c] = std::max(p.hi[c], v[c]);
    }
}

// Per row along x (fixed y, z) of the part: the smallest and largest x. Hull candidates of
// the voxel set come only from these two ends of each row.
template <class Emit>
void for_each_row_end(const Part& p, Emit&& emit) {
  const int ny = p.hi[1] - p.lo[1] + 1, nz = p.hi[2] - p.lo[2] + 1;
  std::vector<int> lo(std::size_t(ny) * nz, INT_MAX), hi(std::size_t(ny) * nz, INT_MIN);
  for (const auto& v : p.voxels) {
    const std::size_t r = std::size_t(v[1] - p.lo[1]) + std::size_t(ny) * (v[2] - p.lo[2]);
    lo[r] = std::min(lo[r], v[0]);
    hi[r] = std::max(hi[r], v[0]);
  }
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const std::size_t r = std::size_t(y) + std::size_t(ny) * z;
      if (lo[r] == INT_MAX) continue;
      emit(lo[r], hi[r], y + p.lo[1], z + p.lo[2]);
    }
}

// Corners of the part's voxel cubes that can be vertices of their hull (voxel units).
geom::MatX3d corner_candidates(const Part& p) {
  std::vector<double> pts;
  for_each_row_end(p, [&](int x0, int x1, int y, int z) {
    for (double x : {x0 - 0.5, x1 + 0.5})
      for (double dy : {-0.5, 0.5})
        for (double dz : {-0.5, 0.5}) pts.insert(pts.end(), {x, y + dy, z + dz});
  });
  return Eigen::Map<geom::MatX3d>(pts.data(), Eigen::Index(pts.size() / 3), 3);
}

// 2-D convex hull (Andrew's monotone chain) of points, counter-clockwise, no collinear points.
std::vector<std::array<double, 2>> hull_2d(std::vector<std::array<double, 2>> pts) {
  std::sort(pts.begin(), pts.end());
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  auto cross = [](const std::array<double, 2>& o, const std::array<double, 2>& a, const std::array<double, 2>& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  std::vector<std::array<double, 2>> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  return h;
}

struct Cut {
  int axis = -1;
  int plane = 0;  // voxels with coordinate <= plane go left
  double cost = std::numeric_limits<double>::infinity();
};

// The axis-aligned cut of `p` minimising the summed hull volumes of both sides. Each side's
// hull is built incrementally slab by slab from the exact 2-D hulls of the slabs' cross
// sections, so a sweep over all planes of an axis costs two hulls per plane of a few hundred
// points.
constexpr int kMaxPlanes = 16;

Cut best_cut(const Part& p) {
  Cut best;
  const double n = double(p.voxels.size());
  for (int a = 0; a < 3; ++a) {
    const int u = a == 0 ? 1 : 0, v = a == 2 ? 1 : 2;
    const int na = p.hi[a] - p.lo[a] + 1, nv = p.hi[v] - p.lo[v] + 1;
    if (na < 2) continue;
    std::vector<int> umin(std::size_t(na) * nv, INT_MAX), umax(std::size_t(na) * nv, INT_MIN);
    std::vector<int> slab_count(na, 0);
    for (const auto& vox : p.voxels) {
      const std::size_t r = std::size_t(vox[a] - p.lo[a]) * nv + std::size_t(vox[v] - p.lo[v]);
      umin[r] = std::min(umin[r], vox[u]);
      umax[r] = std::max(umax[r], vox[u]);
      ++slab_count[vox[a] - p.lo[a]];
    }
    // 3-D points of slab s: its cross-section hull at both faces of the slab.
    std::vector<std::vector<double>> slab_pts(na);
    for (int s = 0; s < na; ++s) {
      std::vector<std::array<double, 2>> pts;
      for (int r = 0; r < nv; ++r) {
        const std::size_t idx = std::size_t(s) * nv + r;
        if (umin[idx] == INT_MAX) continue;
        const double vv = r + p.lo[v];
        for (double dv : {-0.5, 0.5}) {
          pts.push_back({umin[idx] - 0.5, vv + dv});
          pts.push_back({umax[idx] + 0.5, vv + dv});
        }
      }
      for (const auto& q : hull_2d(std::move(pts)))
        for (double da : {-0.5, 0.5}) {
          double xyz[3];
          xyz[a] = s + p.lo[a] + da;
          xyz[u] = q[0];
          xyz[v] = q[1];
          slab_pts[s].insert(slab_pts[s].end(), xyz, xyz + 3);
        }
    }
    // Coarse candidates: after every stride-th slab (at most kMaxPlanes per axis, like V-HACD's
    // plane downsampling); then every plane next to the best coarse one. A sweep adds slabs to
    // the hull of the previous ones and computes a hull where a volume is needed (or when the
    // gathered points grow large), keeping the hull's vertices for the refinement.
    const int stride = (na - 1 + kMaxPlanes - 1) / kMaxPlanes;
    std::vector<char> need_left(na, 0), need_right(na, 0);
    for (int c = stride - 1; c + 1 < na; c += stride) need_left[c] = need_right[c + 1] = 1;
    std::vector<double> left(na, -1), right(na, -1);
    std::vector<std::vector<double>> left_pts(na), right_pts(na);
    auto sweep = [&](std::vector<double> acc, int first, int last, int step, const std::vector<char>* need,
                     std::vector<double>& volume, std::vector<std::vector<double>>& saved) {
      for (int s = first; s != last + step; s += step) {
        acc.insert(acc.end(), slab_pts[s].begin(), slab_pts[s].end());
        if (need && !(*need)[s] && acc.size() < 3 * 4096) continue;
        auto h = convex_hull_summary(Eigen::Map<const geom::MatX3d>(acc.data(), Eigen::Index(acc.size() / 3), 3));
        acc.assign(h.vertices.data(), h.vertices.data() + h.vertices.size());
        volume[s] = h.volume_m3;
        if (need && (*need)[s]) saved[s] = acc;
      }
    };
    sweep({}, 0, na - 1, 1, &need_left, left, left_pts);
    sweep({}, na - 1, 0, -1, &need_right, right, right_pts);
    std::vector<int> count_left(na, 0);  // voxels in slabs 0..s
    for (int s = 0, c = 0; s < na; ++s) count_left[s] = c += slab_count[s];
    auto cost = [&](int s) {
      // A tiny balance term breaks ties towards cuts near the middle.
      return left[s] + right[s + 1] + 1e-6 * std::abs(2.0 * count_left[s] - n);
    };
    auto valid = [&](int s) { return s >= 0 && s + 1 < na && count_left[s] > 0 && count_left[s] < int(n); };
    int coarse = -1;
    for (int s = 0; s + 1 < na; ++s)
      if (need_left[s] && valid(s) && (coarse < 0 || cost(s) < cost(coarse))) coarse = s;
    if (coarse < 0) continue;
    if (stride > 1) {
      const int lo = std::max(0, coarse - stride + 1), hi = std::min(na - 2, coarse + stride - 1);
      const bool have_left = lo - 1 >= 0 && need_left[lo - 1];
      sweep(have_left ? left_pts[lo - 1] : std::vector<double>{}, have_left ? lo : 0, hi, 1, nullptr, left, left_pts);
      const bool have_right = hi + 2 < na && need_right[hi + 2];
      sweep(have_right ? right_pts[hi + 2] : std::vector<double>{}, have_right ? hi + 1 : na - 1, lo + 1, -1, nullptr,
            right, right_pts);
      for (int s = lo; s <= hi; ++s)
        if (valid(s) && cost(s) < cost(coarse)) coarse = s;
    }
    if (cost(coarse) < best.cost) best = {a, coarse + p.lo[a], cost(coarse)};
  }
  return best;
}

// 6-connected components of a voxel set, largest first.
std::vector<Part> components(std::vector<Voxel> voxels) {
  Part all;
  all.voxels = std::move(voxels);
  update_bounds(all);
  const int nx = all.hi[0] - all.lo[0] + 1, ny = all.hi[1] - all.lo[1] + 1, nz = all.hi[2] - all.lo[2] + 1;
  auto index = [&](const Voxel& v) {
    return std::size_t(v[0] - all.lo[0]) + std::size_t(nx) * (std::size_t(v[1] - all.lo[1]) + std::size_t(ny) * (v[2] - all.lo[2]));
  };
  std::vector<int> label(std::size_t(nx) * ny * nz, -2);  // -2 empty, -1 unvisited
  for (const auto& v : all.voxels) label[index(v)] = -1;
  std::vector<Part> out;
  std::vector<Voxel> stack;
  for (const auto& seed : all.voxels) {
    if (label[index(seed)] != -1) continue;
    Part comp;
    const int id = int(out.size());
    label[index(seed)] = id;
    stack.push_back(seed);
    while (!stack.empty()) {
      const Voxel v = stack.back();
      stack.pop_back();
      comp.voxels.push_back(v);
      for (int c = 0; c < 3; ++c)
        for (int d : {-1, 1}) {
          Voxel w = v;
          w[c] += d;
          if (w[c] < all.lo[c] || w[c] > all.hi[c]) continue;
          int& l = label[index(w)];
          if (l != -1) continue;
          l = id;
          stack.push_back(w);
        }
    }
    out.push_back(std::move(comp));
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Part& x, const Part& y) { return x.voxels.size() > y.voxels.size(); });
  for (auto& c : out) {
    std::sort(c.voxels.begin(), c.voxels.end());
    update_bounds(c);
  }
  return out;
}

// Keeps at most `budget` parts: the smallest components are merged into the largest.
void limit_parts(std::vector<Part>& parts, int budget) {
  budget = std::max(budget, 1);
  while (int(parts.size()) > budget) {
    Part small = std::move(parts.back());
    parts.pop_back();
    parts.front().voxels.insert(parts.front().voxels.end(), small.voxels.begin(), small.voxels.end());
    update_bounds(parts.front());
  }
}

// Hull vertices reduced to at most max_vertices: the extreme vertex along each of
// max_vertices directions spread evenly over the sphere (in the part's box-normalised
// coordinates, so long thin parts keep their ends and sides), then farthest-point sampling
// for any budget left. The extremes keep the hull's volume far better than sampling alone.
geom::MatX3d limit_vertices(const geom::MatX3d& hull_vertices, int max_vertices) {
  const Eigen::Index n = hull_vertices.rows();
  if (max_vertices <= 0 || n <= max_vertices) return hull_vertices;
  const geom::Vec3 lo = hull_vertices.colwise().minCoeff().transpose(), hi = hull_vertices.colwise().maxCoeff().transpose();
  const geom::Vec3 centre = 0.5 * (lo + hi);
  const geom::Vec3 half = (0.5 * (hi - lo)).cwiseMax(geom::Vec3::Constant(1e-12));
  const geom::MatX3d q = (hull_vertices.rowwise() - centre.transpose()).array().rowwise() / half.transpose().array();
  std::vector<char> taken(std::size_t(n), 0);
  std::vector<Eigen::Index> chosen;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < max_vertices; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / max_vertices, r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const geom::Vec3 d(r * std::cos(golden * i), r * std::sin(golden * i), z);
    Eigen::Index best = 0;
    (q * d).maxCoeff(&best);
    if (!taken[best]) {
      taken[best] = 1;
      chosen.push_back(best);
    }
  }
  Eigen::VectorXd dist = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  for (Eigen::Index c : chosen) dist = dist.cwiseMin((hull_vertices.rowwise() - hull_vertices.row(c)).rowwise().squaredNorm());
  while (int(chosen.size()) < max_vertices) {
    Eigen::Index next = 0;
    dist.maxCoeff(&next);
    chosen.push_back(next);
    dist = dist.cwiseMin((hull_vertices.rowwise() - hull_vertices.row(next)).rowwise().squaredNorm());
  }
  std::sort(chosen.begin(), chosen.end());
  geom::MatX3d out(Eigen::Index(chosen.size()), 3);
  for (std::size_t i = 0; i < chosen.size(); ++i) out.row(Eigen::Index(i)) = hull_vertices.row(chosen[i]);
  return out;
}

// The voxelised object with, per voxel, the object's surface vertices nearest to it.
struct Solid {
  geom::VoxelGrid grid;
  std::vector<Voxel> voxels;
  geom::MatX3d V;                       // the object's vertices
  std::vector<int> vertex_start;        // CSR over voxel linear index -> vertex ids
  std::vector<int> vertex_ids;

  std::size_t index(int i, int j, int k) const {
    return std::size_t(i) + std::size_t(grid.nx) * (std::size_t(j) + std::size_t(grid.ny) * k);
  }
  bool solid(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < grid.nx && j < grid.ny && k < grid.nz && grid.occupied[index(i, j, k)];
  }
  geom::Vec3 centre(const Voxel& v) const { return grid.origin + grid.pitch * geom::Vec3(v[0], v[1], v[2]); }

  // Points whose hull is the part: the object's vertices assigned to its voxels and, where the
  // solid is at least two voxels thick, the corners of its voxels all of whose eight voxels
  // are solid (they lie inside the object and span the faces cut through it). Only the two
  // ends of each x-row of such corners can be hull vertices. With `labels` (part id per voxel)
  // also the centres of the voxel faces shared with other parts, which close the cut faces
  // of thin walls up to half a voxel from the surface.
  geom::MatX3d part_points(const Part& p, const std::vector<int>* labels = nullptr, int label = -1) const {
    std::vector<double> pts;
    if (labels)
      for (const auto& v : p.voxels)
        for (int c = 0; c < 3; ++c)
          for (int d : {-1, 1}) {
            Voxel w = v;
            w[c] += d;
            if (!solid(w[0], w[1], w[2]) || (*labels)[index(w[0], w[1], w[2])] == label) continue;
            geom::Vec3 q = centre(v);
            q[c] += 0.5 * d * grid.pitch;
            pts.insert(pts.end(), {q.x(), q.y(), q.z()});
          }
    for (const auto& v : p.voxels) {
      const std::size_t idx = index(v[0], v[1], v[2]);
      for (int t = vertex_start[idx]; t < vertex_start[idx + 1]; ++t) {
        const int id = vertex_ids[t];
        pts.insert(pts.end(), {V(id, 0), V(id, 1), V(id, 2)});
      }
    }
    const int ny = p.hi[1] - p.lo[1] + 2, nz = p.hi[2] - p.lo[2] + 2;
    std::vector<int> lo(std::size_t(ny) * nz, INT_MAX), hi(std::size_t(ny) * nz, INT_MIN);
    for (const auto& v : p.voxels)
      for (int c = 0; c < 8; ++c) {
        const int cx = v[0] + (c & 1), cy = v[1] + ((c >> 1) & 1), cz = v[2] + ((c >> 2) & 1);
        bool deep = true;
        for (int n = 0; n < 8 && deep; ++n) deep = solid(cx - (n & 1), cy - ((n >> 1) & 1), cz - ((n >> 2) & 1));
        if (!deep) continue;
        const std::size_t r = std::size_t(cy - p.lo[1]) + std::size_t(ny) * (cz - p.lo[2]);
        lo[r] = std::min(lo[r], cx);
        hi[r] = std::max(hi[r], cx);
      }
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y) {
        const std::size_t r = std::size_t(y) + std::size_t(ny) * z;
        if (lo[r] == INT_MAX) continue;
        for (int cx : {lo[r], hi[r]}) {
          const geom::Vec3 q = grid.origin + grid.pitch * geom::Vec3(cx - 0.5, y + p.lo[1] - 0.5, z + p.lo[2] - 0.5);
          pts.insert(pts.end(), {q.x(), q.y(), q.z()});
        }
      }
    return Eigen::Map<geom::MatX3d>(pts.data(), Eigen::Index(pts.size() / 3), 3);
  }

  // Hull of the part; falls back to the hull of its voxel cubes when the points span nothing.
  HullSummary part_hull(const Part& p, const std::vector<int>* labels = nullptr, int label = -1) const {
    HullSummary h = convex_hull_summary(part_points(p, labels, label));
    if (h.volume_m3 > 0) return h;
    geom::MatX3d world = (corner_candidates(p) * grid.pitch).rowwise() + grid.origin.transpose();
    return convex_hull_summary(world);
  }
  double concavity(const Part& p) const {
    return part_hull(p).volume_m3 - double(p.voxels.size()) * std::pow(grid.pitch, 3);
  }
};

// The object's vertices, thinned when there are many (Bullet's hull costs microseconds a
// point): one per cell of a grid and per dominant normal direction (so the two sides of a thin
// wall both stay), the one farthest from the cell's centre (corners and rims survive). The hull of samples a pitch or two apart deviates
// from the surface's by a fraction of a millimetre on smooth objects.
constexpr Eigen::Index kMaxSurfacePoints = 8192;

geom::MatX3d surface_samples(const geom::Mesh& mesh, const geom::VoxelGrid& g) {
  const geom::MatX3d& V = mesh.V;
  if (V.rows() <= kMaxSurfacePoints) return V;
  const geom::MatX3d N = geom::vertex_normals(mesh);
  const double cell = g.pitch * std::max(1.0, std::sqrt(double(V.rows()) / double(kMaxSurfacePoints)));
  const geom::Vec3 lo = V.colwise().minCoeff().transpose();
  std::unordered_map<std::uint64_t, std::pair<Eigen::Index, double>> best;
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const geom::Vec3 q = (V.row(v).transpose() - lo) / cell;
    const auto i = std::uint64_t(q.x()), j = std::uint64_t(q.y()), k = std::uint64_t(q.z());
    Eigen::Index axis = 0;
    N.row(v).cwiseAbs().maxCoeff(&axis);
    const std::uint64_t side = std::uint64_t(2 * axis + (N(v, axis) < 0));
    const std::uint64_t key = (i & 0xFFFFF) | ((j & 0xFFFFF) << 20) | ((k & 0xFFFFF) << 40) | (side << 60);
    const double d = (q - geom::Vec3(double(i) + 0.5, double(j) + 0.5, double(k) + 0.5)).squaredNorm();
    auto [it, fresh] = best.try_emplace(key, v, d);
    if (!fresh && (d > it->second.second || (d == it->second.second && v < it->second.first))) it->second = {v, d};
  }
  std::vector<Eigen::Index> keep;
  keep.reserve(best.size());
  for (const auto& kv : best) keep.push_back(kv.second.first);
  std::sort(keep.begin(), keep.end());  // deterministic order, whatever the hash map's
  geom::MatX3d out(Eigen::Index(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) out.row(Eigen::Index(i)) = V.row(keep[i]);
  return out;
}

Solid voxelise(const geom::Mesh& closed_object, const ConvexDecompositionOptions& options) {
  require(!closed_object.empty(), "convex_decomposition: the object mesh has no faces.");
  require(options.resolution >= 2, "convex_decomposition: resolution must be at least 2.");
  geom::validate(closed_object, "object mesh");
  Solid s;
  s.grid = geom::voxelize_solid_resolution(closed_object, options.resolution);
  const auto& g = s.grid;
  s.V = surface_samples(closed_object, g);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i)
        if (g.occupied[s.index(i, j, k)]) s.voxels.push_back({i, j, k});
  if (s.voxels.empty())
    throw InvalidInputError("convex_decomposition: the object encloses no voxel centre at resolution " +
                            std::to_string(options.resolution) + "; is it closed?");
  // Each surface vertex goes to the nearest solid voxel centre among the 5 x 5 x 5 voxels
  // around it (vertices of features thinner than that stay unassigned).
  std::vector<std::size_t> owner(std::size_t(s.V.rows()), SIZE_MAX);
  std::vector<int> count(g.occupied.size() + 1, 0);
  for (Eigen::Index v = 0; v < s.V.rows(); ++v) {
    const geom::Vec3 q = (s.V.row(v).transpose() - g.origin) / g.pitch;
    const int i0 = int(std::lround(q.x())), j0 = int(std::lround(q.y())), k0 = int(std::lround(q.z()));
    double best = std::numeric_limits<double>::infinity();
    for (int dk = -2; dk <= 2; ++dk)
      for (int dj = -2; dj <= 2; ++dj)
        for (int di = -2; di <= 2; ++di) {
          const int i = i0 + di, j = j0 + dj, k = k0 + dk;
          if (!s.solid(i, j, k)) continue;
          const double d = (q - geom::Vec3(i, j, k)).squaredNorm();
          if (d < best) {
            best = d;
            owner[v] = s.index(i, j, k);
          }
        }
    if (owner[v] != SIZE_MAX) ++count[owner[v] + 1];
  }
  s.vertex_start.resize(count.size());
  std::partial_sum(count.begin(), count.end(), s.vertex_start.begin());
  s.vertex_ids.resize(std::size_t(s.vertex_start.back()));
  std::vector<int> fill(s.vertex_start.begin(), s.vertex_start.end() - 1);
  for (Eigen::Index v = 0; v < s.V.rows(); ++v)
    if (owner[v] != SIZE_MAX) s.vertex_ids[std::size_t(fill[owner[v]]++)] = int(v);
  return s;
}

void mass_properties(const Solid& s, ConvexDecomposition& out) {
  geom::Vec3 sum = geom::Vec3::Zero();
  for (const auto& v : s.voxels) sum += s.centre(v);
  const double n = double(s.voxels.size());
  out.center_of_mass = sum / n;
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (const auto& v : s.voxels) {
    const geom::Vec3 r = s.centre(v) - out.center_of_mass;
    I += r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose();
  }
  // Each voxel is a cube of side `pitch`, not a point: its own inertia is pitch^2 / 6 per kg.
  out.inertia_per_kg = I / n + (s.grid.pitch * s.grid.pitch / 6.0) * Eigen::Matrix3d::Identity();
}

double parts_volume(const std::vector<geom::Mesh>& parts) {
  double v = 0;
  for (const auto& m : parts) {
    for (int f = 0; f < m.num_faces(); ++f) {
      geom::Vec3 a, b, c;
      m.triangle(f, a, b, c);
      v += a.dot(b.cross(c)) / 6.0;
    }
  }
  return v;
}

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string ConvexDecompositionReport::summary() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%d convex parts from %d voxels (pitch %.2f mm) after %d cuts; object %.2f cm^3, "
                "parts %.2f cm^3, single hull %.2f cm^3; largest concavity left %.3f cm^3; "
                "stopped: %s; %.0f ms.",
                parts, voxels, pitch_m * 1e3, cuts, object_volume_m3 * 1e6, parts_volume_m3 * 1e6,
                single_hull_volume_m3 * 1e6, max_concavity_m3 * 1e6, stop_reason.c_str(), time_ms);
  return buf;
}

ConvexDecomposition convex_decomposition(const geom::Mesh& closed_object, const ConvexDecompositionOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  require(options.max_parts >= 1, "convex_decomposition: max_parts must be at least 1.");
  const Solid solid = voxelise(closed_object, options);
  const double n_total = double(solid.voxels.size());
  const double voxel_m3 = std::pow(solid.grid.pitch, 3);
  const double tolerance = options.concavity_tolerance * n_total * voxel_m3;

  std::vector<Part> parts = components(solid.voxels);
  limit_parts(parts, options.max_parts);
  for (auto& p : parts) p.concavity = solid.concavity(p);

  ConvexDecomposition out;
  auto& rep = out.report;
  rep.stop_reason = "every part within the concavity tolerance";
  while (true) {
    int worst = -1;
    for (int i = 0; i < int(parts.size()); ++i)
      if (!parts[i].final && parts[i].concavity > tolerance && (worst < 0 || parts[i].concavity > parts[worst].concavity))
        worst = i;
    if (worst < 0) break;
    if (int(parts.size()) >= options.max_parts) {
      rep.stop_reason = "max_parts reached";
      break;
    }
    const Cut cut = best_cut(parts[worst]);
    if (cut.axis < 0) {
      parts[worst].final = true;
      continue;
    }
    std::vector<Voxel> left, right;
    for (const auto& v : parts[worst].voxels) (v[cut.axis] <= cut.plane ? left : right).push_back(v);
    std::vector<Part> pieces = components(std::move(left));
    for (auto& c : components(std::move(right))) pieces.push_back(std::move(c));
    std::stable_sort(pieces.begin(), pieces.end(),
                     [](const Part& x, const Part& y) { return x.voxels.size() > y.voxels.size(); });
    limit_parts(pieces, options.max_parts - int(parts.size()) + 1);
    if (pieces.size() < 2) {
      parts[worst].final = true;
      continue;
    }
    ++rep.cuts;
    for (auto& piece : pieces) piece.concavity = solid.concavity(piece);
    parts[worst] = std::move(pieces[0]);
    for (std::size_t i = 1; i < pieces.size(); ++i) parts.push_back(std::move(pieces[i]));
  }

  std::vector<int> labels(solid.grid.occupied.size(), -1);
  for (int i = 0; i < int(parts.size()); ++i)
    for (const auto& v : parts[i].voxels) labels[solid.index(v[0], v[1], v[2])] = i;
  for (int i = 0; i < int(parts.size()); ++i) {
    const auto& p = parts[i];
    const geom::MatX3d hull = solid.part_hull(p, &labels, i).vertices;
    geom::Mesh m = convex_hull(limit_vertices(hull, options.max_hull_vertices));
    if (m.empty()) m = convex_hull(hull);
    out.parts.push_back(std::move(m));
    rep.max_concavity_m3 = std::max(rep.max_concavity_m3, p.concavity);
  }
  mass_properties(solid, out);
  rep.parts = int(out.parts.size());
  rep.voxels = int(solid.voxels.size());
  rep.pitch_m = solid.grid.pitch;
  rep.object_volume_m3 = n_total * voxel_m3;
  rep.parts_volume_m3 = parts_volume(out.parts);
  rep.single_hull_volume_m3 = convex_hull_summary(solid.V).volume_m3;
  rep.time_ms = elapsed_ms(t0);
  return out;
}

ConvexDecomposition single_convex_hull(const geom::Mesh& closed_object, const ConvexDecompositionOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const Solid solid = voxelise(closed_object, options);
  ConvexDecomposition out;
  const auto hull = convex_hull_summary(solid.V);
  out.parts.push_back(convex_hull(limit_vertices(hull.vertices, options.max_hull_vertices)));
  mass_properties(solid, out);
  auto& rep = out.report;
  rep.parts = 1;
  rep.voxels = int(solid.voxels.size());
  rep.pitch_m = solid.grid.pitch;
  rep.object_volume_m3 = double(solid.voxels.size()) * std::pow(solid.grid.pitch, 3);
  rep.parts_volume_m3 = parts_volume(out.parts);
  rep.single_hull_volume_m3 = hull.volume_m3;
  rep.max_concavity_m3 = hull.volume_m3 - rep.object_volume_m3;
  rep.stop_reason = "single convex hull requested";
  rep.time_ms = elapsed_ms(t0);
  return out;
}

}  // namespace oakink::metrics
