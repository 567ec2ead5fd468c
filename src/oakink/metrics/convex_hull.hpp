#pragma once
// Convex hulls of point sets (Bullet's exact-arithmetic hull computer, kept private).
#include "oakink/geom/mesh.hpp"

namespace oakink::metrics {

struct HullSummary {
  geom::MatX3d vertices;  // #H by 3 hull vertices (a subset of the input points, m)
  double volume_m3 = 0;   // 0 for coplanar or fewer than four points
};

// Hull vertices and volume of #P by 3 points.
HullSummary convex_hull_summary(const geom::MatX3d& points);

// The hull as a closed, outward-oriented triangle mesh (polygonal faces fan-triangulated).
// Empty when the points span no volume (fewer than four, or coplanar).
geom::Mesh convex_hull(const geom::MatX3d& points);

}  // namespace oakink::metrics
