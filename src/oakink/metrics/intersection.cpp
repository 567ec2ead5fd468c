#include "oakink/metrics/intersection.hpp"

#include <algorithm>
#include <cmath>

#include "oakink/core/errors.hpp"

namespace oakink::metrics {

namespace {

struct P2 {
  double x, y;
};

bool lex_less(const P2& a, const P2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// orient(u, w, p) evaluated with the endpoints in a canonical order so that the value for
// the edge w -> u is exactly the negation of the value for u -> w: the two triangles sharing
// an edge then agree bit for bit on which side of it a column lies.
double edge_function(const P2& u, const P2& w, const P2& p) {
  if (lex_less(w, u)) return -edge_function(w, u, p);
  return (w.x - u.x) * (p.y - u.y) - (w.y - u.y) * (p.x - u.x);
}

// Half-open ownership of points lying exactly on an edge of a counter-clockwise triangle:
// directions with angle in (0, 180] degrees own them. Of d and -d exactly one is owned, so a
// point on a shared edge belongs to one of the two triangles, and a point on a vertex to one
// triangle of the fan around it.
bool owns(const P2& u, const P2& w) {
  const double dx = w.x - u.x, dy = w.y - u.y;
  return dy > 0 || (dy == 0 && dx < 0);
}

bool covers(double e, const P2& u, const P2& w) { return e > 0 || (e == 0 && owns(u, w)); }

struct Crossing {
  std::int64_t column;
  double z;
  int sign;  // +1 where the surface faces up (the ray leaves the solid), -1 where it faces down
  bool operator<(const Crossing& o) const {
    if (column != o.column) return column < o.column;
    if (z != o.z) return z < o.z;
    return sign < o.sign;
  }
};

// Index range of grid centres origin + pitch * i within [lo, hi], widened by one on each side
// (the exact tests decide) and clamped to [0, n - 1]; empty when hi < lo.
void index_range(double lo, double hi, double origin, double pitch, int n, int& first, int& last) {
  first = std::max(0, int(std::floor((lo - origin) / pitch)) - 1);
  last = std::min(n - 1, int(std::ceil((hi - origin) / pitch)) + 1);
}

}  // namespace

std::vector<ColumnRun> inside_runs(const geom::Mesh& surface, const geom::Vec3& origin, double pitch,
                                   int nx, int ny, int nz) {
  require(pitch > 0 && nx >= 0 && ny >= 0 && nz >= 0, "inside_runs: the grid needs a positive pitch.");
  std::vector<Crossing> crossings;
  crossings.reserve(std::size_t(surface.num_faces()) * 4);
  const int nv = surface.num_vertices();
  for (int f = 0; f < surface.num_faces(); ++f) {
    const int ia = surface.F(f, 0), ib = surface.F(f, 1), ic = surface.F(f, 2);
    if (ia < 0 || ib < 0 || ic < 0 || ia >= nv || ib >= nv || ic >= nv)
      throw InvalidInputError("inside_runs: face " + std::to_string(f) + " has a vertex index out of range.");
    P2 a{surface.V(ia, 0), surface.V(ia, 1)}, b{surface.V(ib, 0), surface.V(ib, 1)},
        c{surface.V(ic, 0), surface.V(ic, 1)};
    double za = surface.V(ia, 2), zb = surface.V(ib, 2), zc = surface.V(ic, 2);
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (!(area != 0) || !std::isfinite(area)) continue;  // seen edge-on from z: no crossing
    const int sign = area > 0 ? 1 : -1;
    if (area < 0) {  // make it counter-clockwise seen from +z
      std::swap(b, c);
      std::swap(zb, zc);
    }
    int i0, i1, j0, j1;
    index_range(std::min({a.x, b.x, c.x}), std::max({a.x, b.x, c.x}), origin.x(), pitch, nx, i0, i1);
    index_range(std::min({a.y, b.y, c.y}), std::max({a.y, b.y, c.y}), origin.y(), pitch, ny, j0, j1);
    for (int j = j0; j <= j1; ++j) {
      const double y = origin.y() + pitch * j;
      for (int i = i0; i <= i1; ++i) {
        const P2 p{origin.x() + pitch * i, y};
        const double eab = edge_function(a, b, p);
        if (!covers(eab, a, b)) continue;
        const double ebc = edge_function(b, c, p);
        if (!covers(ebc, b, c)) continue;
        const double eca = edge_function(c, a, p);
        if (!covers(eca, c, a)) continue;
        const double sum = eab + ebc + eca;
        const double z = sum > 0 ? (ebc * za + eca * zb + eab * zc) / sum : (za + zb + zc) / 3.0;
        crossings.push_back({std::int64_t(i) + std::int64_t(nx) * j, z, sign});
      }
    }
  }
  std::sort(crossings.begin(), crossings.end());

  std::vector<ColumnRun> runs;
  // k index of the first voxel centre at or above z (clamped to [0, nz]).
  auto first_at_or_above = [&](double z) {
    double t = std::ceil((z - origin.z()) / pitch);
    if (!(t > 0)) return 0;
    if (t > nz) return nz;
    int k = int(t);
    while (k > 0 && origin.z() + pitch * (k - 1) >= z) --k;
    while (k < nz && origin.z() + pitch * k < z) ++k;
    return k;
  };
  for (std::size_t b = 0; b < crossings.size();) {
    std::size_t e = b;
    int winding = 0;  // winding number below every crossing of the column: sum of all signs
    while (e < crossings.size() && crossings[e].column == crossings[b].column) winding += crossings[e++].sign;
    const int i = int(crossings[b].column % nx), j = int(crossings[b].column / nx);
    for (std::size_t c = b; c < e; ++c) {
      winding -= crossings[c].sign;  // passing the crossing upwards
      if (winding == 0 || c + 1 == e) continue;
      const int k0 = first_at_or_above(crossings[c].z), k1 = first_at_or_above(crossings[c + 1].z);
      if (k1 <= k0) continue;
      if (!runs.empty() && runs.back().i == i && runs.back().j == j && runs.back().k_end == k0)
        runs.back().k_end = k1;
      else
        runs.push_back({i, j, k0, k1});
    }
    b = e;
  }
  return runs;
}

SolidIntersection::SolidIntersection(const geom::Mesh& closed_object, const IntersectionOptions& options) {
  require(!closed_object.empty(), "SolidIntersection: the object mesh has no faces.");
  require(options.pitch_m > 0 || options.resolution > 0,
          "SolidIntersection: set a positive resolution or pitch_m.");
  voxels_ = options.pitch_m > 0 ? geom::voxelize_solid(closed_object, options.pitch_m)
                                : geom::voxelize_solid_resolution(closed_object, options.resolution);
}

SolidIntersection::SolidIntersection(geom::VoxelGrid object_voxels) : voxels_(std::move(object_voxels)) {
  require(voxels_.pitch > 0 && voxels_.occupied.size() == std::size_t(voxels_.nx) * voxels_.ny * voxels_.nz,
          "SolidIntersection: the voxel grid's size does not match its occupancy array.");
}

double SolidIntersection::volume_cm3(const geom::Mesh& closed_hand, std::int64_t* voxel_count) const {
  const auto& g = voxels_;
  std::int64_t count = 0;
  if (!closed_hand.empty() && !g.occupied.empty()) {
    const std::size_t slice = std::size_t(g.nx) * g.ny;
    for (const auto& run : inside_runs(closed_hand, g.origin, g.pitch, g.nx, g.ny, g.nz)) {
      std::size_t idx = std::size_t(run.i) + std::size_t(g.nx) * run.j + slice * run.k_begin;
      for (int k = run.k_begin; k < run.k_end; ++k, idx += slice) count += g.occupied[idx] != 0;
    }
  }
  if (voxel_count) *voxel_count = count;
  const double pitch_cm = 100.0 * g.pitch;
  return double(count) * pitch_cm * pitch_cm * pitch_cm;
}

double intersection_volume_cm3(const geom::Mesh& closed_hand, const geom::Mesh& closed_object,
                               const IntersectionOptions& options) {
  return SolidIntersection(closed_object, options).volume_cm3(closed_hand);
}

}  // namespace oakink::metrics
