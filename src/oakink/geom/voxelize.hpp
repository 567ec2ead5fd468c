#pragma once
// Solid voxelisation: the voxels whose centres lie inside a closed mesh.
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

// Voxel centres inside `mesh` (parity of ray crossings along +z per column, exact for
// watertight meshes; use make_watertight first for scans). Grid covers the mesh's box.
VoxelGrid voxelize_solid(const Mesh& mesh, double pitch_m);
// Same with `resolution` voxels along the longest side of the bounding cube (OakInk: 128).
VoxelGrid voxelize_solid_resolution(const Mesh& mesh, int resolution);

}  // namespace oakink::geom
