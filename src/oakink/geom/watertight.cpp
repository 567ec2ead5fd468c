// A watertight copy of a scan by a morphological closing on a grid:
//   1. unsigned distance U to the scan (Bvh) at the grid nodes near the surface;
//   2. flood fill of the outside from the grid border through nodes with U >= h, where h is
//      the offset (>= one pitch, so that no grid edge can cross the scan between two
//      reached nodes: the fill cannot leak through the surface, only through holes wider
//      than about 2 h);
//   3. the boundary of the flooded region, extracted by marching cubes: S_h, the outer
//      offset surface at distance h (the dilation);
//   4. signed distance D to S_h (Bvh over S_h), positive in the flooded region, and a second
//      marching cubes at D = -h (the erosion): the closing of the scan. Where the scan is
//      closed and its concave features are wider than h the result follows the scan; holes
//      narrower than ~2 h are capped, cavities not connected to the outside are filled.
// Both extractions are the marching-tetrahedra surface of marching_cubes.cpp, so the output
// is a closed, manifold, outward-oriented mesh by construction.
#include "oakink/geom/watertight.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <string>
#include <thread>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/geom/marching_cubes.hpp"

namespace oakink::geom {
namespace {

// Runs body(k) for k in [0, n) on all cores (contiguous blocks of k per thread).
template <class Body>
void parallel_for(int n, const Body& body) {
  const int threads = worker_count(0, n);
  if (threads == 1) {
    for (int k = 0; k < n; ++k) body(k);
    return;
  }
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t)
    workers.emplace_back([&, t] {
      for (int k = t; k < n; k += threads) body(k);  // interleaved: balances dense slabs
    });
  for (auto& w : workers) w.join();
}

// Marks the grid nodes within `band` of some triangle's bounding box.
std::vector<std::uint8_t> mark_band(const Mesh& mesh, const Grid3& g, double band) {
  std::vector<std::uint8_t> mark(g.values.size(), 0);
  const int n[3] = {g.nx, g.ny, g.nz};
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    const Vec3 lo = a.cwiseMin(b).cwiseMin(c).array() - band, hi = a.cwiseMax(b).cwiseMax(c).array() + band;
    int r0[3], r1[3];
    for (int d = 0; d < 3; ++d) {
      r0[d] = std::max(0, int(std::ceil((lo[d] - g.origin[d]) / g.pitch)));
      r1[d] = std::min(n[d] - 1, int(std::floor((hi[d] - g.origin[d]) / g.pitch)));
    }
    for (int k = r0[2]; k <= r1[2]; ++k)
      for (int j = r0[1]; j <= r1[1]; ++j)
        for (int i = r0[0]; i <= r1[0]; ++i) mark[g.index(i, j, k)] = 1;
  }
  return mark;
}

// Unsigned distance to `bvh` at the marked nodes, capped at `band`; `band` elsewhere.
// Nodes where skip(index) holds are left at `band` without a query.
template <class Skip>
std::vector<double> distance_band(const Bvh& bvh, const Mesh& mesh, const Grid3& g, double band, const Skip& skip) {
  std::vector<std::uint8_t> mark = mark_band(mesh, g, band);
  for (std::size_t n = 0; n < mark.size(); ++n)
    if (mark[n] && skip(n)) mark[n] = 0;
  std::vector<double> dist(g.values.size(), band);
  parallel_for(g.nz, [&](int k) {
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t idx = g.index(i, j, k);
        if (!mark[idx]) continue;
        const ClosestPoint cp = bvh.closest_point(g.point(i, j, k), band);
        if (cp.face >= 0) dist[idx] = std::min(cp.distance, band);
      }
  });
  return dist;
}

// The 14 neighbours along the edges of the Kuhn split that marching_cubes uses: flooding
// along exactly these edges keeps every surface crossing between a flooded node and a
// node of the shell {U < h}, never an enclosed cavity node.
constexpr int kNeighbours[14][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}, {0, 0, 1},
                                    {0, 0, -1}, {1, 1, 0},  {-1, -1, 0}, {1, 0, 1}, {-1, 0, -1},
                                    {0, 1, 1},  {0, -1, -1}, {1, 1, 1},  {-1, -1, -1}};

std::vector<std::uint8_t> flood_outside(const Grid3& g, const std::vector<double>& U, double h) {
  std::vector<std::uint8_t> outside(U.size(), 0);
  std::vector<std::size_t> queue;
  queue.reserve(U.size() / 4);
  auto push = [&](int i, int j, int k) {
    const std::size_t idx = g.index(i, j, k);
    if (!outside[idx] && U[idx] >= h) {
      outside[idx] = 1;
      queue.push_back(idx);
    }
  };
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i)
        if (i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1) push(i, j, k);
  const std::size_t nxy = std::size_t(g.nx) * g.ny;
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::size_t idx = queue[head];
    const int k = int(idx / nxy), j = int((idx % nxy) / g.nx), i = int(idx % g.nx);
    for (const auto& d : kNeighbours) {
      const int a = i + d[0], b = j + d[1], c = k + d[2];
      if (a >= 0 && b >= 0 && c >= 0 && a < g.nx && b < g.ny && c < g.nz) push(a, b, c);
    }
  }
  return outside;
}

}  // namespace

std::string WatertightReport::summary() const {
  char buf[400];
  std::snprintf(buf, sizeof(buf),
                "make_watertight: pitch %.3g mm on a %d x %d x %d grid, offset %.3g mm; %d enclosed "
                "interior nodes; result %d vertices, %d faces, volume %.6g cm^3 (input signed "
                "volume %.6g cm^3).",
                pitch_m * 1e3, nx, ny, nz, offset_m * 1e3, interior_nodes, vertices, faces,
                volume_m3 * 1e6, input_volume_m3 * 1e6);
  return buf;
}

Mesh make_watertight(const Mesh& mesh, const WatertightOptions& options, WatertightReport* report) {
  require(!mesh.empty(), "make_watertight: the mesh has no faces.");
  validate(mesh, "make_watertight mesh");
  require(options.pitch_m > 0 && std::isfinite(options.pitch_m),
          "make_watertight: pitch_m must be positive, got " + std::to_string(options.pitch_m) + ".");
  require(options.offset_m >= 0 && std::isfinite(options.offset_m),
          "make_watertight: offset_m must be >= 0 (0 = one pitch), got " + std::to_string(options.offset_m) + ".");
  require(options.max_grid_cells >= 16,
          "make_watertight: max_grid_cells must be at least 16, got " + std::to_string(options.max_grid_cells) + ".");

  AABB box;
  for (int v = 0; v < mesh.num_vertices(); ++v) box.extend(mesh.vertex(v));
  const double longest = box.extent().maxCoeff();
  require(longest > 0, "make_watertight: the mesh's bounding box has zero size.");

  // Grid pitch, offset and padding; the pitch grows until the grid fits max_grid_cells.
  double pitch = options.pitch_m, h = 0;
  int pad = 0;
  for (int attempt = 0;; ++attempt) {
    h = std::max(options.offset_m, pitch);
    pad = int(std::ceil(h / pitch)) + 3;  // border nodes stay farther than the distance band
    const double cells = std::ceil(longest / pitch) + 1 + 2 * pad;
    if (cells <= options.max_grid_cells) break;
    require(attempt < 64, "make_watertight: could not fit the grid into max_grid_cells.");
    pitch *= cells / (options.max_grid_cells - 0.5);
  }
  Grid3 g;
  g.pitch = pitch;
  g.origin = box.min - Vec3::Constant(pad * pitch);
  g.nx = int(std::ceil(box.extent().x() / pitch)) + 1 + 2 * pad;
  g.ny = int(std::ceil(box.extent().y() / pitch)) + 1 + 2 * pad;
  g.nz = int(std::ceil(box.extent().z() / pitch)) + 1 + 2 * pad;
  g.values.assign(std::size_t(g.nx) * g.ny * g.nz, 0.0);

  // 1-3: dilation by h. Any grid edge crossing S_h has an end with U < h, so distances up
  // to h + sqrt(3) pitch matter; the band is a little wider.
  const double band = h + 2 * pitch;
  const Bvh scan(mesh);
  const std::vector<double> U = distance_band(scan, mesh, g, band, [](std::size_t) { return false; });
  const std::vector<std::uint8_t> outside = flood_outside(g, U, h);
  int interior = 0;
  for (std::size_t n = 0; n < U.size(); ++n) {
    // Enclosed nodes (not flooded, U >= h) never share an edge with flooded ones; any
    // negative value does.
    g.values[n] = outside[n] ? U[n] - h : (U[n] < h ? U[n] - h : -pitch);
    interior += !outside[n] && U[n] >= h;
  }
  const Mesh dilated = marching_cubes(g, 0.0);
  require(dilated.num_faces() > 0, "make_watertight: the offset surface is empty (internal error).");

  // 4: erosion by h: the nodes at depth h below S_h. A flooded node matters only next to a
  // node deeper than h, i.e. within sqrt(3) pitch - h of S_h, where U < h + pitch; the other
  // flooded nodes keep the positive cap without a query.
  const Bvh offset_surface(dilated);
  const std::vector<double> D = distance_band(offset_surface, dilated, g, band, [&](std::size_t n) {
    return outside[n] && U[n] >= h + pitch;
  });
  for (std::size_t n = 0; n < D.size(); ++n) g.values[n] = (outside[n] ? D[n] : -D[n]) + h;
  Mesh result = marching_cubes(g, 0.0);

  double volume = 0, input_volume = 0;
  for (int f = 0; f < result.num_faces(); ++f) {
    Vec3 a, b, c;
    result.triangle(f, a, b, c);
    volume += a.dot(b.cross(c)) / 6.0;
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    input_volume += a.dot(b.cross(c)) / 6.0;
  }
  if (report) {
    report->pitch_m = pitch;
    report->offset_m = h;
    report->nx = g.nx, report->ny = g.ny, report->nz = g.nz;
    report->interior_nodes = interior;
    report->vertices = result.num_vertices();
    report->faces = result.num_faces();
    report->volume_m3 = volume;
    report->input_volume_m3 = input_volume;
  }
  if (result.num_faces() == 0)
    throw InvalidInputError(
        "make_watertight: the closing is empty: the outside flooded the whole scan through a "
        "hole wider than about 2 * offset (" + std::to_string(2 * h * 1e3) +
        " mm), so the scan is a sheet with no inside; raise offset_m (or pitch_m) above half the "
        "hole's width.");
  return result;
}

}  // namespace oakink::geom
