#pragma once
// Solid intersection volume of a hand and an object: the object's solid voxels whose centres
// lie inside the closed hand, times the voxel volume. Unlike ObMan's released code (which
// voxelised only the object's surface), the object is filled.
#include <cstdint>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/geom/voxelize.hpp"

namespace oakink::metrics {

struct IntersectionOptions {
  // Voxels along the longest side of the object's bounding box (OakInk: 128).
  int resolution = 128;
  // When > 0, a fixed voxel pitch instead (m; ObMan: 0.005).
  double pitch_m = 0;
};

// A run of voxels [k_begin, k_end) of grid column (i, j).
struct ColumnRun {
  int i = 0, j = 0, k_begin = 0, k_end = 0;
};

// The voxels of a regular grid whose centres have a nonzero winding number with respect to a
// closed surface, as runs along z. Computed from the signed crossings of each column's ray
// (x, y fixed) with the triangles: exact for closed meshes, self-intersecting ones included
// (e.g. touching fingers), with a consistent tie rule so that a column through a shared edge
// or vertex counts it once. The grid: centre of voxel (0, 0, 0) `origin`, `pitch` (m),
// nx by ny by nz voxels. Runs are sorted by (j, i, k_begin).
std::vector<ColumnRun> inside_runs(const geom::Mesh& closed_surface, const geom::Vec3& origin,
                                   double pitch, int nx, int ny, int nz);

// The object's solid voxels, built once; volume queries for many hands are const and
// thread-safe.
class SolidIntersection {
 public:
  // Voxelises a closed (watertight) object, see geom::voxelize_solid.
  // \pre closed_object is closed; resolution > 0 or pitch_m > 0
  explicit SolidIntersection(const geom::Mesh& closed_object, const IntersectionOptions& options = {});
  explicit SolidIntersection(geom::VoxelGrid object_voxels);
  // Volume (cm^3) of the object's voxels inside `closed_hand` (nonzero winding number, so the
  // hand's orientation does not matter); optionally the number of those voxels.
  // \pre closed_hand is closed (see close_holes_fan) for the volume to be meaningful
  double volume_cm3(const geom::Mesh& closed_hand, std::int64_t* voxel_count = nullptr) const;
  const geom::VoxelGrid& voxels() const { return voxels_; }

 private:
  geom::VoxelGrid voxels_;
};

// One-off: solid intersection volume (cm^3) of a closed hand and a closed object.
double intersection_volume_cm3(const geom::Mesh& closed_hand, const geom::Mesh& closed_object,
                               const IntersectionOptions& options = {});

}  // namespace oakink::metrics
