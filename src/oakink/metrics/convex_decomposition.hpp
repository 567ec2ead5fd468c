#pragma once
// Approximate convex decomposition of a closed object for rigid-body simulation (in the
// spirit of V-HACD, which Debian does not ship): the solid is voxelised, then the part with
// the largest concavity is cut recursively by the axis-aligned plane that most reduces the
// summed volume of the pieces' convex hulls, and pieces are split into connected components.
// Each part is the convex hull of the object's own surface vertices that fall in its voxels
// plus the voxel corners deep inside the solid (which span the cut faces), so parts follow the
// real surface rather than the voxel staircase. A mug keeps its cavity open, where a single
// convex hull fills it.
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::metrics {

struct ConvexDecompositionOptions {
  int resolution = 48;               // voxels along the longest side of the object's box
  int max_parts = 32;                // at most this many convex parts
  // A part is cut while its concavity (volume of its convex hull minus its solid volume)
  // exceeds this fraction of the object's volume.
  double concavity_tolerance = 0.01;
  // Vertices per part. pybullet's V-HACD setting (maxNumVerticesPerCH) is 64; 32 extreme
  // vertices keep ~99% of a part's volume and halve the simulation's cost (Bullet's support
  // function is linear in the vertices).
  int max_hull_vertices = 32;
};

struct ConvexDecompositionReport {
  int parts = 0;
  int voxels = 0;                    // solid voxels of the object
  double pitch_m = 0;
  int cuts = 0;                      // planes cut
  double object_volume_m3 = 0;       // solid voxels times the voxel volume
  double parts_volume_m3 = 0;        // sum of the parts' volumes (overlaps counted twice)
  double single_hull_volume_m3 = 0;  // the object's own convex hull, for comparison
  double max_concavity_m3 = 0;       // largest concavity left in a part
  std::string stop_reason;           // why cutting stopped
  double time_ms = 0;
  std::string summary() const;
};

struct ConvexDecomposition {
  std::vector<geom::Mesh> parts;  // closed, outward-oriented convex meshes (m)
  // The solid of uniform density, from the voxels: centre of mass (m) and inertia tensor
  // about it per kilogram (m^2).
  geom::Vec3 center_of_mass = geom::Vec3::Zero();
  Eigen::Matrix3d inertia_per_kg = Eigen::Matrix3d::Zero();
  ConvexDecompositionReport report;
};

// \pre closed_object is closed (geom::make_watertight for scans) and spans a volume
ConvexDecomposition convex_decomposition(const geom::Mesh& closed_object,
                                         const ConvexDecompositionOptions& options = {});

// The object as its single convex hull (the representation a naive simulation uses), with
// the same mass properties as convex_decomposition; for comparisons.
ConvexDecomposition single_convex_hull(const geom::Mesh& closed_object,
                                       const ConvexDecompositionOptions& options = {});

}  // namespace oakink::metrics
