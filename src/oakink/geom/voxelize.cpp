// Solid voxelisation by scan conversion: every triangle is rasterised onto the (x, y)
// columns of voxel centres, giving the heights where each column's +z ray crosses the
// surface; a voxel centre is inside when the crossings above it say so.
//
// Robustness without jitter: a column centre may lie exactly on a projected edge or vertex
// (aligned boxes, the diagonal of a triangulated face). The point-in-triangle test evaluates
// each edge's 2-D orientation with the edge's endpoints in a canonical (lexicographic) order,
// so two triangles sharing an edge see bit-identical values, and breaks exact zeros by a
// symbolic perturbation of the column centre by (eps, eps^2) (Edelsbrunner & Muecke's
// simulation of simplicity). Each column therefore crosses a closed surface a consistent
// number of times: exactly one of the triangles around a shared edge or vertex claims it.
#include "oakink/geom/voxelize.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "oakink/core/errors.hpp"

namespace oakink::geom {

std::size_t VoxelGrid::count() const {
  return std::size_t(std::count(occupied.begin(), occupied.end(), std::uint8_t(1)));
}

MatX3d VoxelGrid::centers() const {
  MatX3d C(Eigen::Index(count()), 3);
  Eigen::Index row = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (occupied[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)])
          C.row(row++) = (origin + pitch * Vec3(i, j, k)).transpose();
  return C;
}

namespace {

struct Crossing {
  double z;
  int sign;  // +1 where the surface faces +z (the ray leaves the solid), -1 where it enters
};

bool lex_less(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
}

// Side of p relative to the directed edge u -> v, never 0 unless the edge is a point:
// +1 left, -1 right, with exact ties resolved by perturbing p to p + (eps, eps^2).
int edge_side(const Eigen::Vector2d& u, const Eigen::Vector2d& v, const Eigen::Vector2d& p, double* value) {
  const bool forward = lex_less(u, v);
  const Eigen::Vector2d& a = forward ? u : v;
  const Eigen::Vector2d& b = forward ? v : u;
  const double e = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
  int s;
  if (e != 0) s = e > 0 ? 1 : -1;
  else if (b.y() != a.y()) s = b.y() > a.y() ? -1 : 1;  // d e / d eps = -(b.y - a.y)
  else if (b.x() != a.x()) s = b.x() > a.x() ? 1 : -1;  // d e / d eps^2 = b.x - a.x
  else s = 0;
  *value = forward ? e : -e;
  return forward ? s : -s;
}

void check_size(int nx, int ny, int nz, const char* what) {
  const double cells = double(nx) * ny * nz;
  require(cells <= 2.0e9, std::string(what) + ": the voxel grid would have " + std::to_string(nx) + " x " +
                              std::to_string(ny) + " x " + std::to_string(nz) +
                              " cells; use a larger pitch or smaller resolution.");
}

VoxelGrid voxelize_on_grid(const Mesh& mesh, VoxelGrid grid, FillRule rule) {
  const int nx = grid.nx, ny = grid.ny, nz = grid.nz;
  const double pitch = grid.pitch;
  const Vec3 origin = grid.origin;
  // Crossings of every column, gathered per triangle then bucketed by column.
  std::vector<std::pair<std::size_t, Crossing>> hits;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 P[3];
    mesh.triangle(f, P[0], P[1], P[2]);
    Eigen::Vector2d q[3];
    for (int c = 0; c < 3; ++c) q[c] = P[c].head<2>();
    const double xmin = std::min({q[0].x(), q[1].x(), q[2].x()}), xmax = std::max({q[0].x(), q[1].x(), q[2].x()});
    const double ymin = std::min({q[0].y(), q[1].y(), q[2].y()}), ymax = std::max({q[0].y(), q[1].y(), q[2].y()});
    // Columns whose centre is within the projected box (one extra on each side for ties).
    const int i0 = std::max(0, int(std::floor((xmin - origin.x()) / pitch))), i1 = std::min(nx - 1, int(std::ceil((xmax - origin.x()) / pitch)));
    const int j0 = std::max(0, int(std::floor((ymin - origin.y()) / pitch))), j1 = std::min(ny - 1, int(std::ceil((ymax - origin.y()) / pitch)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p(origin.x() + pitch * i, origin.y() + pitch * j);
        double e[3];
        const int s0 = edge_side(q[1], q[2], p, &e[0]);  // opposite vertex 0
        const int s1 = edge_side(q[2], q[0], p, &e[1]);
        const int s2 = edge_side(q[0], q[1], p, &e[2]);
        if (s0 == 0 || s0 != s1 || s1 != s2) continue;
        const double sum = e[0] + e[1] + e[2];
        // Barycentric height; the plain average covers sum == 0 (p on a vertex of a sliver).
        const double z = sum != 0 ? (e[0] * P[0].z() + e[1] * P[1].z() + e[2] * P[2].z()) / sum
                                  : (P[0].z() + P[1].z() + P[2].z()) / 3;
        hits.push_back({std::size_t(i) + std::size_t(nx) * j, Crossing{z, s0}});
      }
    }
  }
  std::sort(hits.begin(), hits.end(), [](const auto& a, const auto& b) {
    return a.first < b.first || (a.first == b.first && a.second.z < b.second.z);
  });
  grid.occupied.assign(std::size_t(nx) * ny * nz, 0);
  const std::size_t nxy = std::size_t(nx) * ny;
  for (std::size_t h = 0; h < hits.size();) {
    std::size_t end = h;
    while (end < hits.size() && hits[end].first == hits[h].first) ++end;
    const std::size_t column = hits[h].first;
    // Walk the centres from the top: crossings above a centre decide it (ray to +z).
    std::size_t next = end;  // hits[next - 1] is the lowest crossing not yet passed
    int parity = 0, winding = 0;
    for (int k = nz - 1; k >= 0; --k) {
      const double zc = origin.z() + pitch * k;
      while (next > h && hits[next - 1].second.z > zc) {
        --next;
        parity ^= 1;
        winding += hits[next].second.sign;
      }
      const bool in = rule == FillRule::Parity ? parity == 1 : winding != 0;
      if (in) grid.occupied[column + nxy * std::size_t(k)] = 1;
    }
    h = end;
  }
  return grid;
}

void check_mesh(const Mesh& mesh, const char* what) {
  require(!mesh.empty(), std::string(what) + ": the mesh has no faces.");
  validate(mesh, std::string(what) + " mesh");
}

}  // namespace

VoxelGrid voxelize_solid(const Mesh& mesh, double pitch_m, FillRule rule) {
  check_mesh(mesh, "voxelize_solid");
  require(pitch_m > 0 && std::isfinite(pitch_m),
          "voxelize_solid: pitch_m must be positive and finite, got " + std::to_string(pitch_m) + ".");
  AABB box;
  for (int v = 0; v < mesh.num_vertices(); ++v) box.extend(mesh.vertex(v));
  VoxelGrid grid;
  grid.pitch = pitch_m;
  int n[3];
  for (int c = 0; c < 3; ++c) {
    // Extents that are whole multiples of the pitch (up to rounding) give exactly that many
    // cells, so voxel centres of aligned boxes sit half a pitch inside the faces.
    const double cells = std::ceil(box.extent()[c] / pitch_m - 1e-6);
    require(cells < 1.0e6, "voxelize_solid: pitch_m " + std::to_string(pitch_m) + " is too small for the mesh.");
    n[c] = std::max(1, int(cells));
  }
  grid.nx = n[0], grid.ny = n[1], grid.nz = n[2];
  check_size(grid.nx, grid.ny, grid.nz, "voxelize_solid");
  grid.origin = box.center() - 0.5 * pitch_m * Vec3(n[0] - 1, n[1] - 1, n[2] - 1);
  return voxelize_on_grid(mesh, grid, rule);
}

VoxelGrid voxelize_solid_resolution(const Mesh& mesh, int resolution, FillRule rule) {
  check_mesh(mesh, "voxelize_solid_resolution");
  require(resolution >= 1 && resolution <= 2048,
          "voxelize_solid_resolution: resolution must be in [1, 2048], got " + std::to_string(resolution) + ".");
  AABB box;
  for (int v = 0; v < mesh.num_vertices(); ++v) box.extend(mesh.vertex(v));
  const double side = box.extent().maxCoeff();
  require(side > 0, "voxelize_solid_resolution: the mesh's bounding box has zero size.");
  VoxelGrid grid;
  grid.pitch = side / resolution;
  grid.nx = grid.ny = grid.nz = resolution;
  grid.origin = box.center() - Vec3::Constant(0.5 * grid.pitch * (resolution - 1));
  return voxelize_on_grid(mesh, grid, rule);
}

}  // namespace oakink::geom
