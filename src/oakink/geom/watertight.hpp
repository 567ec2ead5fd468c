#pragma once
// A watertight copy of a scan that may have holes, seams or inner faces.
#include <string>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

struct WatertightOptions {
  double pitch_m = 0.002;   // grid pitch (m)
  // Closing radius h (m), at least one pitch (0 = one pitch): holes narrower than ~2 h are
  // capped, concave features narrower than h are filled.
  double offset_m = 0.0;
  int max_grid_cells = 256; // the pitch grows if the longest side would need more nodes
};

struct WatertightReport {
  double pitch_m = 0;       // pitch actually used (m)
  double offset_m = 0;      // closing radius h actually used (m)
  int nx = 0, ny = 0, nz = 0;  // grid nodes
  int interior_nodes = 0;   // nodes enclosed beyond the offset shell (0 for a leaked sheet)
  int vertices = 0, faces = 0;
  double volume_m3 = 0;         // volume of the result
  double input_volume_m3 = 0;   // signed volume of the input (meaningful if nearly closed)
  std::string summary() const;
};

// Morphological closing of the scan on a grid: unsigned distance (Bvh), flood fill of the
// outside from the padded grid border, iso-surface of the outside region at distance h
// (dilation), then the iso-surface at depth h below it (erosion). Output: closed, manifold,
// outward oriented (marching tetrahedra). A hole wider than ~2 h lets the flood fill in;
// the scan is then a sheet without inside and InvalidInputError is thrown.
// \pre mesh non-empty with a non-zero bounding box, pitch_m > 0, offset_m >= 0
Mesh make_watertight(const Mesh& mesh, const WatertightOptions& options = {},
                     WatertightReport* report = nullptr);

}  // namespace oakink::geom
