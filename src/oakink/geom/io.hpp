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

// Body encoding when writing PLY (reading also accepts binary_big_endian).
enum class PlyFormat { Ascii, BinaryLittleEndian };

// Reads .obj or .ply (chosen by extension, case-insensitive).
// \pre the file holds at least one face; coordinates finite; indices in range.
Mesh read_mesh(const std::string& path, const ReadOptions& options = {});

// Parses OBJ text; `name` is used in error messages.
// Handles v/vt/vn face records, polygons (fan-triangulated), negative (relative) indices,
// comments, mtllib/usemtl/o/g/s lines (ignored), CRLF line ends, a UTF-8 BOM, `v x y z [w]` and
// `v x y z r g b [a]` (colors; read as 0..255 when any component exceeds 1; alpha ignored).
// Normals are kept when every face corner names a `vn` (averaged per vertex).
Mesh parse_obj(const std::string& text, const std::string& name, const ReadOptions& options = {});
Mesh read_obj(const std::string& path, const ReadOptions& options = {});

// PLY: ascii, binary_little_endian and binary_big_endian; vertex x,y,z (any scalar type),
// optional nx,ny,nz, red,green,blue (integer types scaled by the type's maximum, float as
// is), label (integral values); face vertex_indices / vertex_index lists of any count/index
// type (polygons fan-triangulated). Other elements and properties are skipped.
// parse_ply takes the whole file's bytes; `name` is used in error messages.
Mesh parse_ply(const std::string& bytes, const std::string& name, const ReadOptions& options = {});
Mesh read_ply(const std::string& path, const ReadOptions& options = {});

// Writes .obj or .ply by extension (PLY binary little-endian by default).
void write_mesh(const std::string& path, const Mesh& mesh);
// OBJ text: `v x y z [r g b]`, `vn` when normals are present, `f` (labels are not kept).
std::string format_obj(const Mesh& mesh);
void write_obj(const std::string& path, const Mesh& mesh);
// PLY bytes: double x,y,z; float nx,ny,nz, uchar red/green/blue and int `label` when present;
// faces as `list uchar int vertex_indices`.
std::string format_ply(const Mesh& mesh, PlyFormat format = PlyFormat::BinaryLittleEndian);
void write_ply(const std::string& path, const Mesh& mesh, PlyFormat format = PlyFormat::BinaryLittleEndian);

}  // namespace oakink::geom
