#include "oakink/metrics/convex_hull.hpp"

#include <LinearMath/btConvexHullComputer.h>

#include <cmath>
#include <vector>

namespace oakink::metrics {

namespace {

// Runs the hull computer and returns its triangles (indices into hc.vertices) and signed
// volume: positive when the triangles face outward.
double compute(const geom::MatX3d& points, btConvexHullComputer& hc, std::vector<int>* triangles) {
  if (points.rows() < 4) return 0;
  // btVector3 coordinates in btScalar: copy into that precision.
  std::vector<btScalar> xyz(std::size_t(points.rows()) * 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    for (int c = 0; c < 3; ++c) xyz[std::size_t(i) * 3 + c] = btScalar(points(i, c));
  hc.compute(xyz.data(), int(3 * sizeof(btScalar)), int(points.rows()), 0, 0);
  if (hc.vertices.size() < 4) return 0;
  btVector3 center(0, 0, 0);
  for (int v = 0; v < hc.vertices.size(); ++v) center += hc.vertices[v];
  center /= btScalar(hc.vertices.size());
  double six_volume = 0;
  for (int f = 0; f < hc.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &hc.edges[hc.faces[f]];
    const int v0 = first->getSourceVertex();
    const btConvexHullComputer::Edge* e = first->getNextEdgeOfFace();
    int v1 = e->getSourceVertex();
    for (e = e->getNextEdgeOfFace(); e != first; e = e->getNextEdgeOfFace()) {
      const int v2 = e->getSourceVertex();
      const btVector3 a = hc.vertices[v0] - center, b = hc.vertices[v1] - center, c = hc.vertices[v2] - center;
      six_volume += double(a.dot(b.cross(c)));
      if (triangles) triangles->insert(triangles->end(), {v0, v1, v2});
      v1 = v2;
    }
  }
  return six_volume / 6.0;
}

}  // namespace

HullSummary convex_hull_summary(const geom::MatX3d& points) {
  btConvexHullComputer hc;
  HullSummary s;
  s.volume_m3 = std::abs(compute(points, hc, nullptr));
  s.vertices.resize(hc.vertices.size(), 3);
  for (int v = 0; v < hc.vertices.size(); ++v)
    for (int c = 0; c < 3; ++c) s.vertices(v, c) = double(hc.vertices[v][c]);
  return s;
}

geom::Mesh convex_hull(const geom::MatX3d& points) {
  btConvexHullComputer hc;
  std::vector<int> tri;
  const double volume = compute(points, hc, &tri);
  geom::Mesh m;
  if (volume == 0) return m;
  m.V.resize(hc.vertices.size(), 3);
  for (int v = 0; v < hc.vertices.size(); ++v)
    for (int c = 0; c < 3; ++c) m.V(v, c) = double(hc.vertices[v][c]);
  m.F.resize(Eigen::Index(tri.size() / 3), 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    m.F(f, 0) = tri[3 * f];
    m.F(f, 1) = volume > 0 ? tri[3 * f + 1] : tri[3 * f + 2];
    m.F(f, 2) = volume > 0 ? tri[3 * f + 2] : tri[3 * f + 1];
  }
  return m;
}

}  // namespace oakink::metrics
