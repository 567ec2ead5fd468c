#pragma once
// Iso-surface extraction from a grid of values.
#include "oakink/geom/mesh.hpp"
#include "oakink/geom/sdf.hpp"

namespace oakink::geom {

// Extracts the surface {value = iso}. Convention: values < iso are inside. The output is
// watertight where the inside region does not touch the grid border (pad the grid with
// outside values to guarantee it), free of duplicate vertices, and oriented outward
// (counter-clockwise seen from outside, positive signed volume). Vertices are shared
// between neighbouring cells. Ambiguous cases are resolved consistently so the output is
// always a closed 2-manifold.
Mesh marching_cubes(const Grid3& grid, double iso = 0.0);

}  // namespace oakink::geom
