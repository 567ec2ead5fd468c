#pragma once
// Mesh checks: topology report and integral properties.
#include <string>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

struct TopologyReport {
  int vertices = 0;
  int faces = 0;
  int boundary_edges = 0;       // edges used by exactly one face
  int nonmanifold_edges = 0;    // edges used by three or more faces
  int nonmanifold_vertices = 0; // vertices whose face fan is not one disc/half-disc
  int inconsistent_edges = 0;   // interior edges whose two faces disagree on orientation
  int degenerate_faces = 0;     // zero area or repeated indices
  int duplicate_faces = 0;      // same vertex set as another face
  int components = 0;           // connected components (through shared edges)
  bool watertight = false;      // closed 2-manifold: no boundary and no non-manifold edges
  bool manifold = false;        // no non-manifold edge or vertex
  bool oriented = false;        // consistently oriented (no inconsistent edge)
  bool outward = false;         // watertight and signed volume > 0
  std::string summary() const;  // one readable paragraph
};

TopologyReport check_topology(const Mesh& mesh);

// Surface area (m^2).
double surface_area(const Mesh& mesh);
// Signed volume by the divergence theorem (m^3); positive for outward-oriented closed meshes.
double signed_volume(const Mesh& mesh);
// Centre of mass of the solid of uniform density (m), from signed tetrahedra.
// \pre signed_volume(mesh) != 0
Vec3 center_of_mass(const Mesh& mesh);
// Bounding box of the vertices.
AABB bounding_box(const Mesh& mesh);
// Bounding box of arbitrary points (#P by 3).
AABB bounding_box(const MatX3d& points);

}  // namespace oakink::geom
