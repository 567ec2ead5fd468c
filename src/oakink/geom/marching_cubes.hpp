#pragma once
// Iso-surface extraction from a grid of values.
#include "oakink/geom/mesh.hpp"
#include "oakink/geom/sdf.hpp"

namespace oakink::geom {

// Extracts the surface {value = iso}. Convention: values < iso are inside. The output is
// watertight where the inside region does not touch the grid border (pad the grid with
// outside values to guarantee it), free of duplicate vertices, and oriented outward
// (counter-clockwise seen from outside, positive signed volume). Vertices are shared
// between neighbouring cells (one per crossed grid edge). Method: marching tetrahedra on
// the Kuhn split of every cube into 6 tetrahedra, the zero set of a continuous piecewise-
// linear interpolant, so there are no ambiguous cases and the output is always a closed
// 2-manifold (about 2x the triangles of classic marching cubes). Vertices stay at least
// 1e-4 pitch from grid nodes so samples equal to iso give no zero-area triangles.
// Uses all cores (z-slabs); the result does not depend on the number of threads.
// \pre nx, ny, nz >= 2, values.size() == nx * ny * nz, no NaN, pitch > 0
Mesh marching_cubes(const Grid3& grid, double iso = 0.0);

}  // namespace oakink::geom
