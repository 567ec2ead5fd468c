#pragma once
// Approximate convex decomposition of a closed object for rigid-body simulation (in the
// spirit of V-HACD, which Debian does not ship): the solid is voxelised, then the part with
// the largest concavity is cut recursively by the axis-aligned plane that most reduces the
// summed volume of the pieces' convex hulls, pieces are split into connected components, and
// each final part becomes the convex hull of its voxels, with vertices near the surface
// snapped onto it. A mug keeps its cavity open, where a single convex hull fills it.
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::metrics {

struct ConvexDecompositionOptions {
  int resolution = 48;               // voxels along the longest side of the object's box
  int max_parts = 24;                // at most this many convex parts
  // A part is cut while its concavity (volume of the hull of its voxel centres minus its voxel
  // volume; the centres' hull keeps the staircase of a voxelised convex part below zero)
  // exceeds this fraction of the object's volume.
  double concavity_tolerance = 0.004;
  int max_hull_vertices = 64;        // per part (pybullet's V-HACD maxNumVerticesPerCH)
  bool shrinkwrap = true;            // hull vertices within one voxel of the surface snap onto it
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
