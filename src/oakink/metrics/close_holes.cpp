#include "oakink/metrics/close_holes.hpp"

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <unordered_set>

namespace oakink::metrics {

namespace {

std::uint64_t edge_key(int a, int b) {
  const auto lo = std::uint32_t(std::min(a, b));
  const auto hi = std::uint32_t(std::max(a, b));
  return (std::uint64_t(hi) << 32) | lo;
}

std::uint64_t directed_key(int u, int v) {
  return (std::uint64_t(std::uint32_t(u)) << 32) | std::uint32_t(v);
}

}  // namespace

std::vector<std::vector<int>> boundary_loops(const geom::Mesh& mesh) {
  // Undirected edge use counts; a boundary edge keeps the direction of its only face.
  std::unordered_map<std::uint64_t, int> uses;
  uses.reserve(std::size_t(mesh.num_faces()) * 3);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) ++uses[edge_key(mesh.F(f, e), mesh.F(f, (e + 1) % 3))];

  // Boundary half-edges u -> v grouped by their source vertex, in face order (deterministic).
  std::vector<std::pair<int, int>> half_edges;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) {
      const int u = mesh.F(f, e), v = mesh.F(f, (e + 1) % 3);
      if (u != v && uses[edge_key(u, v)] == 1) half_edges.emplace_back(u, v);
    }
  std::unordered_multimap<int, int> from;  // source vertex -> half-edge index
  for (int h = 0; h < int(half_edges.size()); ++h) from.emplace(half_edges[h].first, h);

  std::vector<char> used(half_edges.size(), 0);
  std::vector<std::vector<int>> loops;
  for (int start = 0; start < int(half_edges.size()); ++start) {
    if (used[start]) continue;
    std::vector<int> loop;
    int h = start;
    while (h >= 0 && !used[h]) {
      used[h] = 1;
      loop.push_back(half_edges[h].first);
      const int v = half_edges[h].second;
      if (v == half_edges[start].first) break;
      // Next unused half-edge leaving v; the smallest index keeps the walk deterministic.
      int next = -1;
      auto range = from.equal_range(v);
      for (auto it = range.first; it != range.second; ++it)
        if (!used[it->second] && (next < 0 || it->second < next)) next = it->second;
      if (next < 0) loop.push_back(v);  // open chain: keep its last vertex
      h = next;
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

geom::Mesh close_holes_fan(const geom::Mesh& mesh) {
  const auto loops = boundary_loops(mesh);
  if (loops.empty()) return mesh;
  std::unordered_map<std::uint64_t, int> uses;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) ++uses[edge_key(mesh.F(f, e), mesh.F(f, (e + 1) % 3))];
  std::unordered_set<std::uint64_t> boundary;
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) {
      const int u = mesh.F(f, e), v = mesh.F(f, (e + 1) % 3);
      if (u != v && uses[edge_key(u, v)] == 1) boundary.insert(directed_key(u, v));
    }
  geom::Mesh out = mesh;
  const int nv0 = mesh.num_vertices();
  int new_faces = 0;
  for (const auto& loop : loops) new_faces += int(loop.size());
  const int nl = int(loops.size());
  out.V.conservativeResize(nv0 + nl, 3);
  out.F.conservativeResize(mesh.num_faces() + new_faces, 3);
  const bool has_n = mesh.N.rows() == nv0;
  const bool has_c = mesh.colors.rows() == nv0;
  const bool has_l = int(mesh.labels.size()) == nv0;
  if (has_n) out.N.conservativeResize(nv0 + nl, 3);
  if (has_c) out.colors.conservativeResize(nv0 + nl, 3);
  if (has_l) out.labels.resize(std::size_t(nv0 + nl), -1);

  int f = mesh.num_faces();
  for (int l = 0; l < nl; ++l) {
    const auto& loop = loops[l];
    const int c = nv0 + l;
    geom::Vec3 centroid = geom::Vec3::Zero();
    geom::Vec3 color = geom::Vec3::Zero();
    for (int v : loop) {
      centroid += mesh.vertex(v);
      if (has_c) color += mesh.colors.row(v).transpose();
    }
    centroid /= double(loop.size());
    out.V.row(c) = centroid.transpose();
    geom::Vec3 normal = geom::Vec3::Zero();
    const int n = int(loop.size());
    // Each boundary half-edge u -> v of the loop gets the hole face (v, u, c), which runs the
    // edge the other way round, as a neighbouring face of a consistently oriented surface does.
    // The closing pair of an open chain is not a boundary edge and gets no face.
    for (int i = 0; i < n; ++i) {
      const int u = loop[i], v = loop[(i + 1) % n];
      if (!boundary.count(directed_key(u, v))) continue;
      out.F.row(f++) << v, u, c;
      normal += (mesh.vertex(u) - mesh.vertex(v)).cross(centroid - mesh.vertex(v));
    }
    if (has_n) out.N.row(c) = (normal.norm() > 0 ? geom::Vec3(normal.normalized()) : normal).transpose();
    if (has_c) out.colors.row(c) = (color / double(n)).transpose();
  }
  out.F.conservativeResize(f, 3);
  return out;
}

}  // namespace oakink::metrics
