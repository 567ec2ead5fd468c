#pragma once
// Solid voxelisation: the voxels whose centres lie inside a closed mesh.
#include <cstdint>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/geom/sdf.hpp"

namespace oakink::geom {

struct VoxelGrid {
  Vec3 origin = Vec3::Zero();  // centre of voxel (0, 0, 0)
  double pitch = 0;            // m
  int nx = 0, ny = 0, nz = 0;
  std::vector<std::uint8_t> occupied;  // x-fastest, 1 = inside
  std::size_t count() const;
  double volume_m3() const { return double(count()) * pitch * pitch * pitch; }
  // Centres of the occupied voxels (#occupied by 3).
  MatX3d centers() const;
};

// Which centres count as inside, from the crossings of the +z ray above them.
enum class FillRule {
  Parity,   // odd number of crossings: exact for closed meshes, ignores orientation
  Nonzero,  // non-zero winding (signed crossings): union of overlapping closed outward parts
};

// Voxel centres inside `mesh` by scan conversion of its triangles onto the (x, y) columns
// (exact tie-breaking on shared edges, no jitter; exact for watertight meshes; use
// make_watertight first for scans). The grid's cells cover the mesh's bounding box, centred
// on it: ceil(extent / pitch_m) cells per axis (an extent that is a whole multiple of the
// pitch gives exactly that many, centres half a pitch inside the box).
// \pre mesh non-empty, pitch_m > 0
VoxelGrid voxelize_solid(const Mesh& mesh, double pitch_m, FillRule rule = FillRule::Parity);
// `resolution`^3 voxels over the bounding cube (side = longest box side, centred on the
// box; OakInk: 128), pitch = side / resolution.
// \pre mesh non-empty with a non-zero bounding box, 1 <= resolution <= 2048
VoxelGrid voxelize_solid_resolution(const Mesh& mesh, int resolution, FillRule rule = FillRule::Parity);

}  // namespace oakink::geom
