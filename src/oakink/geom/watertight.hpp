#pragma once
// A watertight copy of a scan that may have holes, seams or inner faces.
#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

struct WatertightOptions {
  double pitch_m = 0.002;   // grid pitch; holes narrower than ~2 pitches are closed
  double offset_m = 0.0;    // iso level of the unsigned distance (0 = half a pitch)
  int max_grid_cells = 256; // the pitch grows if the longest side would need more cells
};

struct WatertightReport {
  double pitch_m = 0;
  int nx = 0, ny = 0, nz = 0;
  double volume_m3 = 0;
  std::string summary() const;
};

// Unsigned distance grid + flood fill from the outside + iso-surface at a small offset,
// then shrinks back by the offset. Output: closed, manifold, outward oriented.
// \pre mesh non-empty
Mesh make_watertight(const Mesh& mesh, const WatertightOptions& options = {},
                     WatertightReport* report = nullptr);

}  // namespace oakink::geom
