#include "oakink/geom/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "oakink/core/errors.hpp"

namespace oakink::geom {

void validate(const Mesh& mesh, const std::string& what) {
  for (int i = 0; i < mesh.num_vertices(); ++i)
    if (!mesh.V.row(i).allFinite())
      throw InvalidInputError(what + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) < 0 || mesh.F(f, k) >= mesh.num_vertices())
        throw InvalidInputError(what + ": face " + std::to_string(f) + " references vertex " +
                                std::to_string(mesh.F(f, k)) + " but there are " +
                                std::to_string(mesh.num_vertices()) + " vertices");
  if (!mesh.labels.empty() && int(mesh.labels.size()) != mesh.num_vertices())
    throw InvalidInputError(what + ": " + std::to_string(mesh.labels.size()) + " labels for " +
                            std::to_string(mesh.num_vertices()) + " vertices");
}

MatX3d face_normals(const Mesh& mesh) {
  MatX3d N(mesh.num_faces(), 3);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    Vec3 n = (b - a).cross(c - a);
    double len = n.norm();
    N.row(f) = (len > 0 ? Vec3(n / len) : Vec3(Vec3::Zero())).transpose();
  }
  return N;
}

MatX3d vertex_normals(const Mesh& mesh) {
  MatX3d N = MatX3d::Zero(mesh.num_vertices(), 3);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    Vec3 n = (b - a).cross(c - a);  // length = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) N.row(mesh.F(f, k)) += n.transpose();
  }
  for (int i = 0; i < N.rows(); ++i) {
    double len = N.row(i).norm();
    if (len > 0) N.row(i) /= len;
  }
  return N;
}

void compute_normals(Mesh& mesh) { mesh.N = vertex_normals(mesh); }

void transform(Mesh& mesh, const Eigen::Matrix3d& R, const Vec3& t) {
  for (int i = 0; i < mesh.num_vertices(); ++i) mesh.V.row(i) = (R * mesh.vertex(i) + t).transpose();
  for (int i = 0; i < mesh.N.rows(); ++i) mesh.N.row(i) = (R * mesh.N.row(i).transpose()).transpose();
}

void scale(Mesh& mesh, double s) { mesh.V *= s; }

Mesh concatenate(const std::vector<const Mesh*>& meshes) {
  Mesh out;
  int nv = 0, nf = 0;
  bool labels = true, colors = true, normals = true;
  for (const Mesh* m : meshes) {
    nv += m->num_vertices();
    nf += m->num_faces();
    labels = labels && int(m->labels.size()) == m->num_vertices();
    colors = colors && m->colors.rows() == m->num_vertices();
    normals = normals && m->N.rows() == m->num_vertices();
  }
  out.V.resize(nv, 3);
  out.F.resize(nf, 3);
  if (colors) out.colors.resize(nv, 3);
  if (normals) out.N.resize(nv, 3);
  int ov = 0, of = 0;
  for (const Mesh* m : meshes) {
    out.V.middleRows(ov, m->num_vertices()) = m->V;
    out.F.middleRows(of, m->num_faces()) = m->F.array() + ov;
    if (colors) out.colors.middleRows(ov, m->num_vertices()) = m->colors;
    if (normals) out.N.middleRows(ov, m->num_vertices()) = m->N;
    if (labels) out.labels.insert(out.labels.end(), m->labels.begin(), m->labels.end());
    ov += m->num_vertices();
    of += m->num_faces();
  }
  return out;
}

namespace {
// Keeps rows `keep` (old index per new index) of per-vertex attributes.
void reindex_attributes(Mesh& mesh, const std::vector<int>& keep) {
  auto take = [&](MatX3d& M) {
    if (M.rows() != mesh.num_vertices()) return;
    MatX3d out(keep.size(), 3);
    for (std::size_t i = 0; i < keep.size(); ++i) out.row(i) = M.row(keep[i]);
    M = std::move(out);
  };
  take(mesh.N);
  take(mesh.colors);
  if (int(mesh.labels.size()) == mesh.num_vertices()) {
    std::vector<int> out(keep.size());
    for (std::size_t i = 0; i < keep.size(); ++i) out[i] = mesh.labels[keep[i]];
    mesh.labels = std::move(out);
  }
  take(mesh.V);
}
}  // namespace

int weld_vertices(Mesh& mesh, double tol_m) {
  const int n = mesh.num_vertices();
  if (n == 0) return 0;
  // Hash grid with cell = tol; compare against the 27 neighbouring cells.
  const double cell = std::max(tol_m, 1e-12);
  auto key = [&](long x, long y, long z) {
    return (std::uint64_t(x) * 73856093ULL) ^ (std::uint64_t(y) * 19349663ULL) ^ (std::uint64_t(z) * 83492791ULL);
  };
  // A coordinate's cell, clamped so that the conversion and the neighbour offsets stay defined
  // for every value (found by fuzzing: a vertex at 5.6e18 m over the 1e-12 m cell of a zero
  // tolerance overflowed the conversion to long).
  auto cell_index = [&](double v) {
    constexpr double kMax = 4.0e18;  // below 2^62, so that +-1 cannot overflow
    const double c = std::floor(v / cell);
    return c >= kMax ? long(kMax) : c <= -kMax ? long(-kMax) : c == c ? long(c) : 0L;
  };
  std::unordered_multimap<std::uint64_t, int> grid;
  grid.reserve(std::size_t(n) * 2);
  std::vector<int> rep(n, -1);
  std::vector<int> keep;
  std::vector<int> new_index(n);
  const double tol2 = tol_m * tol_m;
  for (int i = 0; i < n; ++i) {
    Vec3 p = mesh.vertex(i);
    const long cx = cell_index(p.x()), cy = cell_index(p.y()), cz = cell_index(p.z());
    int found = -1;
    for (long dx = -1; dx <= 1 && found < 0; ++dx)
      for (long dy = -1; dy <= 1 && found < 0; ++dy)
        for (long dz = -1; dz <= 1 && found < 0; ++dz) {
          auto range = grid.equal_range(key(cx + dx, cy + dy, cz + dz));
          for (auto it = range.first; it != range.second; ++it)
            if ((mesh.vertex(it->second) - p).squaredNorm() <= tol2) {
              found = it->second;
              break;
            }
        }
    if (found >= 0) {
      new_index[i] = new_index[found];
    } else {
      new_index[i] = int(keep.size());
      keep.push_back(i);
      grid.emplace(key(cx, cy, cz), i);
    }
  }
  int removed = n - int(keep.size());
  if (removed == 0) return 0;
  std::vector<int> faces;
  faces.reserve(std::size_t(mesh.num_faces()) * 3);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    int a = new_index[mesh.F(f, 0)], b = new_index[mesh.F(f, 1)], c = new_index[mesh.F(f, 2)];
    if (a == b || b == c || a == c) continue;
    faces.insert(faces.end(), {a, b, c});
  }
  reindex_attributes(mesh, keep);
  mesh.F = Eigen::Map<MatX3i>(faces.data(), Eigen::Index(faces.size() / 3), 3);
  return removed;
}

int remove_unreferenced_vertices(Mesh& mesh) {
  std::vector<int> new_index(mesh.num_vertices(), -1);
  std::vector<int> keep;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int v = mesh.F(f, k);
      if (new_index[v] < 0) {
        new_index[v] = 0;
      }
    }
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (new_index[v] == 0) {
      new_index[v] = int(keep.size());
      keep.push_back(v);
    }
  int removed = mesh.num_vertices() - int(keep.size());
  if (removed == 0) return 0;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) mesh.F(f, k) = new_index[mesh.F(f, k)];
  reindex_attributes(mesh, keep);
  return removed;
}

void flip_faces(Mesh& mesh) { mesh.F.col(1).swap(mesh.F.col(2)); }

}  // namespace oakink::geom
