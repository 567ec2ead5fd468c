// Iso-surface extraction by marching tetrahedra on the Kuhn (Freudenthal) split of each
// cube into six tetrahedra.
//
// Why tetrahedra rather than the 256-case cube table: inside a tetrahedron the trilinear
// ambiguity does not exist (the interpolant on each tetrahedron is linear, so each one holds
// at most one planar triangle or quad), and because the Kuhn split is the same translated
// pattern in every cube, neighbouring cubes split their shared face along the same diagonal.
// The surface is therefore the exact zero set of a continuous piecewise-linear function,
// which is always a closed 2-manifold away from the grid border: no ambiguity holes, no
// non-manifold edges. The price is about twice as many triangles as classic marching cubes.
//
// The six tetrahedra all contain the cube diagonal (0,0,0)-(1,1,1); their edges run along the
// seven directions x, y, z, xy, xz, yz, xyz, all with non-negative steps. A surface vertex is
// keyed by (grid point at the low end, direction), so it is shared by every cell around the
// edge. Work is split into z-slabs, one per thread; a slab generates the vertices of its own
// layers in the fixed order "in-plane edges of layer k, then edges from layer k to k+1", so
// concatenating slabs (dropping the duplicated in-plane layer at each slab seam) gives the
// same mesh whatever the number of threads.
#include "oakink/geom/marching_cubes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <thread>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"

namespace oakink::geom {
namespace {

// Interpolation parameters are kept this far from the edge ends so that a grid value exactly
// equal to iso never makes several surface vertices coincide (zero-area triangles).
constexpr double kEdgeClamp = 1e-4;

// Cube corner code c = dx + 2 dy + 4 dz.
Vec3 corner_offset(int c) { return Vec3(c & 1, (c >> 1) & 1, (c >> 2) & 1); }

struct Tables {
  // Six tetrahedra as corner codes, each reordered to positive orientation.
  std::array<std::array<int, 4>, 6> tets{};
  // For each 4-bit inside mask of a positively oriented tetrahedron: polygon size (0, 3, 4)
  // and its corners as edges (pairs of local tetrahedron vertices), counter-clockwise seen
  // from the outside. Quads are stored as a cycle and split at run time.
  std::array<int, 16> count{};
  std::array<std::array<std::array<int, 2>, 4>, 16> edges{};

  Tables() {
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (int p = 0; p < 6; ++p) {
      std::array<int, 4> t{};
      t[0] = 0;
      for (int s = 0; s < 3; ++s) t[s + 1] = t[s] | (1 << perms[p][s]);
      const double det = (corner_offset(t[1]) - corner_offset(t[0]))
                             .cross(corner_offset(t[2]) - corner_offset(t[0]))
                             .dot(corner_offset(t[3]) - corner_offset(t[0]));
      if (det < 0) std::swap(t[1], t[2]);
      tets[p] = t;
    }
    // Orientation of each case, derived once on a reference positive tetrahedron with
    // mid-edge vertices, where every polygon is planar and strictly separates the inside
    // corners from the outside ones.
    const Vec3 ref[4] = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
    for (int mask = 1; mask < 15; ++mask) {
      std::vector<int> in, out;
      for (int v = 0; v < 4; ++v) ((mask >> v) & 1 ? in : out).push_back(v);
      std::vector<std::array<int, 2>> poly;
      if (in.size() == 1 || out.size() == 1) {
        const int apex = in.size() == 1 ? in[0] : out[0];
        for (int v = 0; v < 4; ++v)
          if (v != apex) poly.push_back({apex, v});
      } else {
        const int a = in[0], b = in[1], c = out[0], d = out[1];
        poly = {{a, c}, {a, d}, {b, d}, {b, c}};  // consecutive corners share a vertex
      }
      auto mid = [&](const std::array<int, 2>& e) { return 0.5 * (ref[e[0]] + ref[e[1]]); };
      Vec3 normal = Vec3::Zero();  // Newell's polygon normal
      for (std::size_t i = 0; i < poly.size(); ++i)
        normal += mid(poly[i]).cross(mid(poly[(i + 1) % poly.size()]));
      Vec3 cin = Vec3::Zero(), cout = Vec3::Zero();
      for (int v : in) cin += ref[v] / double(in.size());
      for (int v : out) cout += ref[v] / double(out.size());
      if (normal.dot(cout - cin) < 0) std::reverse(poly.begin(), poly.end());
      count[mask] = int(poly.size());
      for (std::size_t i = 0; i < poly.size(); ++i) edges[mask][i] = poly[i];
    }
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

// Surface of the cells with k in [k0, k1), with its own vertex numbering.
struct Slab {
  std::vector<double> V;  // xyz triples
  std::vector<int> F;     // index triples
  int first_layer_vertices = 0;  // vertices on in-plane edges of layer k0 (come first)
  int last_layer_begin = 0;      // range of in-plane vertices of layer k1
  int last_layer_vertices = 0;
};

class Extractor {
 public:
  Extractor(const Grid3& g, double iso) : g_(g), iso_(iso), nxy_(std::size_t(g.nx) * g.ny) {}

  void run(int k0, int k1, Slab& slab) const {
    std::vector<int> plane_a(nxy_ * 3), plane_b(nxy_ * 3), cross(nxy_ * 4);
    std::vector<int>* lower = &plane_a;
    std::vector<int>* upper = &plane_b;
    layer_edges(k0, *lower, slab);
    slab.first_layer_vertices = int(slab.V.size() / 3);
    for (int k = k0; k < k1; ++k) {
      cross_edges(k, cross, slab);
      const int before_upper = int(slab.V.size() / 3);
      layer_edges(k + 1, *upper, slab);
      if (k + 1 == k1) {
        slab.last_layer_begin = before_upper;
        slab.last_layer_vertices = int(slab.V.size() / 3) - before_upper;
      }
      cells(k, *lower, *upper, cross, slab);
      std::swap(lower, upper);
    }
  }

 private:
  bool inside(std::size_t idx) const { return g_.values[idx] < iso_; }

  // Adds the surface vertex on the edge from grid point (i,j,k) to (i,j,k) + step (if the
  // edge crosses iso) and returns its index, else -1.
  int edge_vertex(int i, int j, int k, int step, Slab& slab) const {
    const int di = step & 1, dj = (step >> 1) & 1, dk = (step >> 2) & 1;
    const double a = g_.at(i, j, k), b = g_.at(i + di, j + dj, k + dk);
    if ((a < iso_) == (b < iso_)) return -1;
    double t = (iso_ - a) / (b - a);
    t = std::isfinite(t) ? std::clamp(t, kEdgeClamp, 1.0 - kEdgeClamp) : 0.5;  // +-inf samples
    const int id = int(slab.V.size() / 3);
    slab.V.push_back(g_.origin.x() + g_.pitch * (i + t * di));
    slab.V.push_back(g_.origin.y() + g_.pitch * (j + t * dj));
    slab.V.push_back(g_.origin.z() + g_.pitch * (k + t * dk));
    return id;
  }

  // Edges x, y, xy inside layer k.
  void layer_edges(int k, std::vector<int>& ids, Slab& slab) const {
    for (int j = 0; j < g_.ny; ++j) {
      for (int i = 0; i < g_.nx; ++i) {
        int* out = &ids[(std::size_t(j) * g_.nx + i) * 3];
        const bool xi = i + 1 < g_.nx, yj = j + 1 < g_.ny;
        out[0] = xi ? edge_vertex(i, j, k, 1, slab) : -1;
        out[1] = yj ? edge_vertex(i, j, k, 2, slab) : -1;
        out[2] = xi && yj ? edge_vertex(i, j, k, 3, slab) : -1;
      }
    }
  }

  // Edges z, xz, yz, xyz from layer k to k + 1.
  void cross_edges(int k, std::vector<int>& ids, Slab& slab) const {
    for (int j = 0; j < g_.ny; ++j) {
      for (int i = 0; i < g_.nx; ++i) {
        int* out = &ids[(std::size_t(j) * g_.nx + i) * 4];
        const bool xi = i + 1 < g_.nx, yj = j + 1 < g_.ny;
        out[0] = edge_vertex(i, j, k, 4, slab);
        out[1] = xi ? edge_vertex(i, j, k, 5, slab) : -1;
        out[2] = yj ? edge_vertex(i, j, k, 6, slab) : -1;
        out[3] = xi && yj ? edge_vertex(i, j, k, 7, slab) : -1;
      }
    }
  }

  void cells(int k, const std::vector<int>& lower, const std::vector<int>& upper,
             const std::vector<int>& cross, Slab& slab) const {
    const Tables& tab = tables();
    const int nx = g_.nx;
    for (int j = 0; j + 1 < g_.ny; ++j) {
      for (int i = 0; i + 1 < nx; ++i) {
        int mask = 0;
        for (int c = 0; c < 8; ++c)
          if (inside(g_.index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)))) mask |= 1 << c;
        if (mask == 0 || mask == 255) continue;
        // Vertex on the edge between cube corners cu and cv, cu a subset of cv.
        auto vertex = [&](int cu, int cv) {
          if (cu > cv) std::swap(cu, cv);
          const int step = cu ^ cv;
          const std::size_t p = std::size_t(j + ((cu >> 1) & 1)) * nx + (i + (cu & 1));
          if (step < 4) return ((cu & 4) ? upper : lower)[p * 3 + step - 1];
          return cross[p * 4 + step - 4];
        };
        for (const auto& tet : tab.tets) {
          int tmask = 0;
          for (int v = 0; v < 4; ++v)
            if ((mask >> tet[v]) & 1) tmask |= 1 << v;
          const int n = tab.count[tmask];
          if (n == 0) continue;
          int ids[4];
          for (int q = 0; q < n; ++q)
            ids[q] = vertex(tet[tab.edges[tmask][q][0]], tet[tab.edges[tmask][q][1]]);
          if (n == 3) {
            slab.F.insert(slab.F.end(), {ids[0], ids[1], ids[2]});
          } else {
            // Split the quad along its shorter diagonal (better-shaped triangles).
            auto d2 = [&](int a, int b) {
              double s = 0;
              for (int c = 0; c < 3; ++c) {
                const double d = slab.V[3 * ids[a] + c] - slab.V[3 * ids[b] + c];
                s += d * d;
              }
              return s;
            };
            if (d2(0, 2) <= d2(1, 3))
              slab.F.insert(slab.F.end(), {ids[0], ids[1], ids[2], ids[0], ids[2], ids[3]});
            else
              slab.F.insert(slab.F.end(), {ids[1], ids[2], ids[3], ids[1], ids[3], ids[0]});
          }
        }
      }
    }
  }

  const Grid3& g_;
  double iso_;
  std::size_t nxy_;
};

}  // namespace

Mesh marching_cubes(const Grid3& grid, double iso) {
  require(grid.nx >= 2 && grid.ny >= 2 && grid.nz >= 2,
          "marching_cubes: the grid needs at least 2 samples along each axis, got " +
              std::to_string(grid.nx) + " x " + std::to_string(grid.ny) + " x " +
              std::to_string(grid.nz) + ".");
  require(grid.values.size() == std::size_t(grid.nx) * grid.ny * grid.nz,
          "marching_cubes: grid.values has " + std::to_string(grid.values.size()) +
              " entries but nx * ny * nz = " +
              std::to_string(std::size_t(grid.nx) * grid.ny * grid.nz) + ".");
  require(grid.pitch > 0 && std::isfinite(grid.pitch) && grid.origin.allFinite(),
          "marching_cubes: the grid pitch must be positive and the origin finite.");
  require(std::isfinite(iso), "marching_cubes: the iso level must be finite.");
  for (double v : grid.values)  // +-infinity is fine (far outside / inside), NaN is not
    if (std::isnan(v)) throw InvalidInputError("marching_cubes: the grid holds NaN values.");

  const int cells_z = grid.nz - 1;
  const unsigned hw = unsigned(hardware_threads());
  const int slabs = std::clamp(std::min(int(hw), cells_z / 8), 1, 16);
  std::vector<Slab> parts(slabs);
  std::vector<int> bounds(slabs + 1);
  for (int s = 0; s <= slabs; ++s) bounds[s] = int(std::int64_t(cells_z) * s / slabs);

  const Extractor extractor(grid, iso);
  if (slabs == 1) {
    extractor.run(0, cells_z, parts[0]);
  } else {
    std::vector<std::thread> workers;
    for (int s = 0; s < slabs; ++s)
      workers.emplace_back([&, s] { extractor.run(bounds[s], bounds[s + 1], parts[s]); });
    for (auto& w : workers) w.join();
  }

  // Concatenate: slab s > 0 drops its first in-plane layer, which slab s - 1 also made in
  // the same order (both enumerate every crossing edge of that layer).
  std::vector<int> offset(slabs);
  std::size_t nv = 0, nf = 0;
  for (int s = 0; s < slabs; ++s) {
    const int dropped = s == 0 ? 0 : parts[s].first_layer_vertices;
    offset[s] = int(nv) - dropped;
    nv += parts[s].V.size() / 3 - dropped;
    nf += parts[s].F.size() / 3;
  }
  Mesh mesh;
  mesh.V.resize(Eigen::Index(nv), 3);
  mesh.F.resize(Eigen::Index(nf), 3);
  std::size_t vrow = 0, frow = 0;
  for (int s = 0; s < slabs; ++s) {
    const Slab& part = parts[s];
    const int dropped = s == 0 ? 0 : part.first_layer_vertices;
    const int shared_begin = s == 0 ? 0 : parts[s - 1].last_layer_begin + offset[s - 1];
    if (s > 0 && dropped != parts[s - 1].last_layer_vertices)
      throw ConsistencyError("marching_cubes: slab seam vertex counts disagree (internal error).");
    for (std::size_t v = std::size_t(dropped); v < part.V.size() / 3; ++v, ++vrow)
      for (int c = 0; c < 3; ++c) mesh.V(Eigen::Index(vrow), c) = part.V[3 * v + c];
    for (std::size_t f = 0; f < part.F.size() / 3; ++f, ++frow) {
      for (int c = 0; c < 3; ++c) {
        const int local = part.F[3 * f + c];
        mesh.F(Eigen::Index(frow), c) = local < dropped ? shared_begin + local : offset[s] + local;
      }
    }
  }
  return mesh;
}

}  // namespace oakink::geom
