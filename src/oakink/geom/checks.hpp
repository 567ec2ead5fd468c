#pragma once
// Mesh checks: topology report and integral properties.
#include <string>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

// What check_topology found. Faces with a repeated vertex index are counted as degenerate
// and left out of every edge, vertex and component count.
struct TopologyReport {
  int vertices = 0;
  int faces = 0;
  int unreferenced_vertices = 0; // vertices no face uses
  int edges = 0;                // distinct undirected edges
  int boundary_edges = 0;       // edges used by exactly one face
  int boundary_loops = 0;       // connected curves formed by the boundary edges (holes)
  int nonmanifold_edges = 0;    // edges used by three or more faces
  int nonmanifold_vertices = 0; // vertices whose faces form several fans (joined only through the vertex or a non-manifold edge)
  int inconsistent_edges = 0;   // two-face edges whose faces disagree on orientation
  int degenerate_faces = 0;     // repeated indices, or area below 1e-12 of the squared longest edge
  int duplicate_faces = 0;      // same vertex set as an earlier face
  int components = 0;           // connected components (faces joined through shared edges)
  bool watertight = false;      // at least one face, no boundary and no non-manifold edge
  bool manifold = false;        // no non-manifold edge or vertex
  bool oriented = false;        // consistently oriented (no inconsistent edge)
  bool outward = false;         // watertight, oriented and signed volume > 0
  std::string summary() const;  // one readable paragraph
};

// \pre validate(mesh) passes (indices in range, finite coordinates); else InvalidInputError.
TopologyReport check_topology(const Mesh& mesh);

// Surface area (m^2).
double surface_area(const Mesh& mesh);
// Signed volume by the divergence theorem, tetrahedra to the origin (m^3); positive for
// outward-oriented closed meshes (for open meshes it depends on the origin).
double signed_volume(const Mesh& mesh);
// Centre of mass of the solid of uniform density (m), from signed tetrahedra.
// \pre signed_volume(mesh) != 0 (relative to the bounding box; else InvalidInputError)
Vec3 center_of_mass(const Mesh& mesh);
// Bounding box of the vertices.
AABB bounding_box(const Mesh& mesh);
// Bounding box of arbitrary points (#P by 3).
AABB bounding_box(const MatX3d& points);

}  // namespace oakink::geom
