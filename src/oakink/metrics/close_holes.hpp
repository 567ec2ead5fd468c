#pragma once
// Closing the holes of an open surface, e.g. the wrist opening of the MANO hand, so that
// inside tests (winding numbers, ray crossings) are meaningful.
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::metrics {

// Boundary loops: each loop lists vertex ids in the direction of the faces' boundary edges
// (an edge used by exactly one face). A chain that does not close (inconsistent orientation,
// non-manifold boundary) is returned as it was walked.
std::vector<std::vector<int>> boundary_loops(const geom::Mesh& mesh);

// A copy of `mesh` in which every boundary loop is closed by a fan of triangles around a new
// vertex at the loop's centroid, oriented like the faces next to the hole (an outward-oriented
// open hand becomes an outward-oriented closed one). The MANO hand (778 vertices, 1538 faces,
// one wrist loop of 16 edges) gains 1 vertex and 16 faces. Per-vertex attributes stay aligned:
// new normals are the fan's normal, new labels -1, new colours the loop's mean colour.
// A mesh without boundary is returned unchanged.
geom::Mesh close_holes_fan(const geom::Mesh& mesh);

}  // namespace oakink::metrics
