// Topology report and integral properties (area, volume, centre of mass) of triangle meshes.
#include "oakink/geom/checks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include "oakink/core/errors.hpp"

namespace oakink::geom {

namespace {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int find(int x) {
    while (parent_[std::size_t(x)] != x) {
      parent_[std::size_t(x)] = parent_[std::size_t(parent_[std::size_t(x)])];
      x = parent_[std::size_t(x)];
    }
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::size_t(std::max(a, b))] = std::min(a, b);
  }

 private:
  std::vector<int> parent_;
};

// One directed edge of a face: corner k to corner k+1.
struct HalfEdge {
  std::uint64_t key;  // (min vertex, max vertex)
  int face;
  int corner;    // k: the edge runs from F(face, k) to F(face, (k+1) % 3)
  bool forward;  // F(face, k) < F(face, (k+1) % 3)
};

std::string count(int n, const char* one, const char* many) { return std::to_string(n) + " " + (n == 1 ? one : many); }
std::string plural(int n, const std::string& word) { return count(n, word.c_str(), (word + "s").c_str()); }

}  // namespace

TopologyReport check_topology(const Mesh& mesh) {
  validate(mesh, "mesh to check");
  TopologyReport r;
  const int nv = mesh.num_vertices(), nf = mesh.num_faces();
  r.vertices = nv;
  r.faces = nf;

  std::vector<char> used(std::size_t(nv), 0), skip(std::size_t(nf), 0);
  std::vector<std::array<int, 4>> sorted_faces;  // sorted vertex triple + face, for duplicates
  sorted_faces.reserve(std::size_t(nf));
  for (int f = 0; f < nf; ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    used[std::size_t(a)] = used[std::size_t(b)] = used[std::size_t(c)] = 1;
    if (a == b || b == c || a == c) {
      skip[std::size_t(f)] = 1;
      ++r.degenerate_faces;
      continue;
    }
    Vec3 pa, pb, pc;
    mesh.triangle(f, pa, pb, pc);
    const double longest2 = std::max({(pb - pa).squaredNorm(), (pc - pb).squaredNorm(), (pa - pc).squaredNorm()});
    if (0.5 * (pb - pa).cross(pc - pa).norm() <= 1e-12 * longest2) ++r.degenerate_faces;
    std::array<int, 4> t{a, b, c, f};
    std::sort(t.begin(), t.begin() + 3);
    sorted_faces.push_back(t);
  }
  r.unreferenced_vertices = int(std::count(used.begin(), used.end(), 0));
  std::sort(sorted_faces.begin(), sorted_faces.end());
  for (std::size_t i = 1; i < sorted_faces.size(); ++i)
    if (std::equal(sorted_faces[i].begin(), sorted_faces[i].begin() + 3, sorted_faces[i - 1].begin())) ++r.duplicate_faces;

  std::vector<HalfEdge> he;
  he.reserve(3 * std::size_t(nf));
  for (int f = 0; f < nf; ++f) {
    if (skip[std::size_t(f)]) continue;
    for (int k = 0; k < 3; ++k) {
      const auto u = std::uint32_t(mesh.F(f, k)), v = std::uint32_t(mesh.F(f, (k + 1) % 3));
      const std::uint64_t key = (std::uint64_t(std::min(u, v)) << 32) | std::max(u, v);
      he.push_back({key, f, k, u < v});
    }
  }
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) { return x.key < y.key || (x.key == y.key && x.face < y.face); });

  UnionFind faces(std::size_t(nf) > 0 ? std::size_t(nf) : 1);
  UnionFind corners(3 * std::size_t(nf) + 1);  // corners around a vertex joined through manifold edges
  UnionFind boundary(std::size_t(nv) + 1);
  std::vector<char> on_boundary(std::size_t(nv), 0);
  auto corner_of = [&](int f, int vertex) {
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) == vertex) return 3 * f + k;
    return 3 * f;  // unreachable: the vertex is an endpoint of one of f's edges
  };
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    const std::size_t n = j - i;
    const int u = int(he[i].key >> 32), v = int(he[i].key & 0xffffffffu);
    ++r.edges;
    if (n == 1) {
      ++r.boundary_edges;
      boundary.unite(u, v);
      on_boundary[std::size_t(u)] = on_boundary[std::size_t(v)] = 1;
    } else if (n == 2) {
      if (he[i].forward == he[i + 1].forward) ++r.inconsistent_edges;
      const int f = he[i].face, g = he[i + 1].face;
      faces.unite(f, g);
      corners.unite(corner_of(f, u), corner_of(g, u));
      corners.unite(corner_of(f, v), corner_of(g, v));
    } else {
      ++r.nonmanifold_edges;
      for (std::size_t k = i + 1; k < j; ++k) faces.unite(he[i].face, he[k].face);
    }
    i = j;
  }

  std::vector<int> fan(std::size_t(nv), -1);
  std::vector<char> nonmanifold(std::size_t(nv), 0);
  for (int f = 0; f < nf; ++f) {
    if (skip[std::size_t(f)]) continue;
    for (int k = 0; k < 3; ++k) {
      const auto vtx = std::size_t(mesh.F(f, k));
      const int root = corners.find(3 * f + k);
      if (fan[vtx] < 0) fan[vtx] = root;
      else if (fan[vtx] != root) nonmanifold[vtx] = 1;
    }
  }
  r.nonmanifold_vertices = int(std::count(nonmanifold.begin(), nonmanifold.end(), 1));
  for (int f = 0; f < nf; ++f)
    if (!skip[std::size_t(f)] && faces.find(f) == f) ++r.components;
  for (int vtx = 0; vtx < nv; ++vtx)
    if (on_boundary[std::size_t(vtx)] && boundary.find(vtx) == vtx) ++r.boundary_loops;

  r.watertight = r.edges > 0 && r.boundary_edges == 0 && r.nonmanifold_edges == 0;
  r.manifold = r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0;
  r.oriented = r.inconsistent_edges == 0;
  r.outward = r.watertight && r.oriented && signed_volume(mesh) > 0;
  return r;
}

std::string TopologyReport::summary() const {
  std::string s = count(vertices, "vertex", "vertices");
  if (unreferenced_vertices) s += " (" + std::to_string(unreferenced_vertices) + " unreferenced)";
  s += ", " + plural(faces, "face") + ", " + plural(edges, "edge") + ", " + plural(components, "component") + ". ";
  if (watertight) s += "Watertight";
  else s += "Not watertight: " + plural(boundary_edges, "boundary edge") + " in " + plural(boundary_loops, "loop");
  if (manifold) s += "; manifold";
  else s += "; not manifold (" + plural(nonmanifold_edges, "non-manifold edge") + ", " +
            count(nonmanifold_vertices, "non-manifold vertex", "non-manifold vertices") + ")";
  if (oriented) s += "; consistently oriented";
  else s += "; inconsistently oriented (" + plural(inconsistent_edges, "edge") + " disagree)";
  if (watertight && oriented) s += outward ? ", facing outward" : ", facing inward";
  s += ". " + plural(degenerate_faces, "degenerate face") + ", " + plural(duplicate_faces, "duplicate face") + ".";
  return s;
}

double surface_area(const Mesh& mesh) {
  validate(mesh, "mesh for surface_area");
  double area = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

double signed_volume(const Mesh& mesh) {
  validate(mesh, "mesh for signed_volume");
  double six_v = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

Vec3 center_of_mass(const Mesh& mesh) {
  validate(mesh, "mesh for center_of_mass");
  // Tetrahedra to the box centre rather than the origin: same answer for a closed mesh,
  // less cancellation for a mesh far from the origin.
  const AABB box = bounding_box(mesh);
  const Vec3 o = box.valid() ? box.center() : Vec3::Zero();
  double six_v = 0;
  Vec3 moment = Vec3::Zero();
  for (int f = 0; f < mesh.num_faces(); ++f) {
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    a -= o;
    b -= o;
    c -= o;
    const double w = a.dot(b.cross(c));
    six_v += w;
    moment += w * (a + b + c);  // tetra (0, a, b, c): centroid (a + b + c) / 4
  }
  const double scale = box.valid() ? box.extent().maxCoeff() : 0.0;
  require(std::abs(six_v) > 6e-12 * scale * scale * scale && six_v != 0,
          "center_of_mass: the mesh encloses no volume (" + std::to_string(mesh.num_faces()) +
              " faces); it needs a closed surface");
  return o + moment / (4.0 * six_v);
}

AABB bounding_box(const MatX3d& points) {
  AABB box;
  for (Eigen::Index i = 0; i < points.rows(); ++i) box.extend(Vec3(points.row(i).transpose()));
  return box;
}

AABB bounding_box(const Mesh& mesh) { return bounding_box(mesh.V); }

}  // namespace oakink::geom
