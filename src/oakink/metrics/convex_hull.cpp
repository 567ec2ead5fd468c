#include "oakink/metrics/convex_hull.hpp"

#include <LinearMath/btConvexHullComputer.h>

#include <algorithm>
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

// Akl-Toussaint filter: the hull of the points extreme along a few dozen directions is inside
// the hull of all points, so points strictly inside it cannot be hull vertices. Exact, and it
// drops most points of large sets cheaply (Bullet's hull costs several microseconds a point).
geom::MatX3d prefilter(const geom::MatX3d& points) {
  if (points.rows() < 512) return points;
  std::vector<Eigen::Index> extreme;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        if (dx == 0 && dy == 0 && dz == 0) continue;
        Eigen::Index best = 0;
        (points * geom::Vec3(dx, dy, dz)).maxCoeff(&best);
        extreme.push_back(best);
      }
  std::sort(extreme.begin(), extreme.end());
  extreme.erase(std::unique(extreme.begin(), extreme.end()), extreme.end());
  geom::MatX3d core(Eigen::Index(extreme.size()), 3);
  for (std::size_t i = 0; i < extreme.size(); ++i) core.row(Eigen::Index(i)) = points.row(extreme[i]);
  btConvexHullComputer hc;
  std::vector<int> tri;
  if (compute(core, hc, &tri) == 0) return points;
  // Outward planes n.x <= d of the core hull, shrunk by a relative margin so rounding never
  // drops a point on the boundary.
  const double scale = (points.colwise().maxCoeff() - points.colwise().minCoeff()).norm();
  std::vector<std::pair<geom::Vec3, double>> planes;
  double sign = 0;
  for (std::size_t t = 0; t + 2 < tri.size(); t += 3) {
    const btVector3& a = hc.vertices[tri[t]];
    const btVector3& b = hc.vertices[tri[t + 1]];
    const btVector3& c = hc.vertices[tri[t + 2]];
    const geom::Vec3 A(a.x(), a.y(), a.z()), B(b.x(), b.y(), b.z()), C(c.x(), c.y(), c.z());
    const geom::Vec3 n = (B - A).cross(C - A);
    if (n.norm() == 0) continue;
    planes.emplace_back(n.normalized(), n.normalized().dot(A));
    sign += n.dot(A - geom::Vec3(core.colwise().mean().transpose()));
  }
  if (sign < 0)
    for (auto& pl : planes) pl = {-pl.first, -pl.second};
  const double margin = 1e-9 * scale;
  std::vector<double> kept;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const geom::Vec3 p = points.row(i).transpose();
    bool inside = true;
    for (const auto& pl : planes)
      if (pl.first.dot(p) > pl.second - margin) {
        inside = false;
        break;
      }
    if (!inside) kept.insert(kept.end(), {p.x(), p.y(), p.z()});
  }
  return Eigen::Map<geom::MatX3d>(kept.data(), Eigen::Index(kept.size() / 3), 3);
}

}  // namespace

HullSummary convex_hull_summary(const geom::MatX3d& points) {
  btConvexHullComputer hc;
  HullSummary s;
  s.volume_m3 = std::abs(compute(prefilter(points), hc, nullptr));
  s.vertices.resize(hc.vertices.size(), 3);
  for (int v = 0; v < hc.vertices.size(); ++v)
    for (int c = 0; c < 3; ++c) s.vertices(v, c) = double(hc.vertices[v][c]);
  return s;
}

geom::Mesh convex_hull(const geom::MatX3d& points) {
  btConvexHullComputer hc;
  std::vector<int> tri;
  const double volume = compute(prefilter(points), hc, &tri);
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
