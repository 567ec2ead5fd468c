#pragma once
// Reading and writing OBJ and PLY meshes. Every error is an oakink::IOError whose message
// names the file, the line (OBJ, ASCII PLY) or element index (binary PLY), and the problem.
#include <string>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

struct ReadOptions {
  // Merge vertices that share a position (OBJ files split vertices at texture seams).
  bool weld = false;
  double weld_tolerance_m = 1e-7;
  // Keep vertex normals from the file when present (vn / nx,ny,nz).
  bool read_normals = true;
};

enum class PlyFormat { Ascii, BinaryLittleEndian };

// Reads .obj or .ply (chosen by extension, case-insensitive).
// \pre the file holds at least one face; coordinates finite; indices in range.
Mesh read_mesh(const std::string& path, const ReadOptions& options = {});
// Parses OBJ text; `name` is used in error messages.
// Handles v/vt/vn face records, polygons (fan-triangulated), negative (relative) indices,
// comments, mtllib/usemtl/o/g/s lines (ignored), CRLF line ends.
Mesh parse_obj(const std::string& text, const std::string& name, const ReadOptions& options = {});
Mesh read_obj(const std::string& path, const ReadOptions& options = {});
// PLY: ascii and binary_little_endian; vertex x,y,z (float/double), optional nx,ny,nz,
// red,green,blue (uchar or float), label (any integer type); face vertex_indices / vertex_index
// lists (polygons fan-triangulated).
Mesh read_ply(const std::string& path, const ReadOptions& options = {});

// Writes .obj or .ply by extension (PLY binary little-endian by default).
void write_mesh(const std::string& path, const Mesh& mesh);
void write_obj(const std::string& path, const Mesh& mesh);
// Writes normals, colors (uchar red/green/blue) and labels (int `label`) when present.
void write_ply(const std::string& path, const Mesh& mesh, PlyFormat format = PlyFormat::BinaryLittleEndian);

}  // namespace oakink::geom
