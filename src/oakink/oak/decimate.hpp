#pragma once
// Quadric-error edge-collapse simplification (Garland & Heckbert 1997) that keeps a closed
// manifold closed and manifold: used to bring marching-tetrahedra output of the procedural
// library down to a few thousand vertices without losing thin parts.
#include <string>

#include "oakink/geom/mesh.hpp"

namespace oakink::oak {

struct DecimateOptions {
  int target_vertices = 6000;
  // Only edges whose endpoints share a label collapse, so part boundaries keep their shape.
  bool keep_label_boundaries = true;
  // A collapse is refused when it turns a face normal by more than this (degrees).
  double max_normal_change_deg = 60;
  // A collapse is refused when the merged vertex would have more neighbours than this.
  int max_valence = 16;
};

struct DecimateReport {
  int vertices_before = 0, vertices_after = 0;
  int faces_before = 0, faces_after = 0;
  double max_error_m = 0;  // sqrt of the largest quadric error accepted
  std::string summary() const;
};

// Collapses edges cheapest-first until target_vertices remain or no collapse is allowed.
// Collapses keep the link condition, create no duplicate faces and flip no face, so a closed
// oriented 2-manifold stays one. Labels, when present, follow the surviving vertex;
// normals and colours are dropped.
// \pre mesh is a closed, consistently oriented 2-manifold
geom::Mesh decimate(const geom::Mesh& mesh, const DecimateOptions& options = {}, DecimateReport* report = nullptr);

}  // namespace oakink::oak
