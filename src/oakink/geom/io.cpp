// File access and format dispatch for mesh I/O; the parsers live in io_obj.cpp / io_ply.cpp.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/geom/io.hpp"

namespace oakink::geom {

namespace {

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

std::string read_bytes(const std::string& path) { return read_file(path, "mesh file"); }

void write_bytes(const std::string& path, const std::string& bytes) {
  File f(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!f) throw IOError("cannot create mesh file '" + path + "': " + std::strerror(errno) + ".");
  if (std::fwrite(bytes.data(), 1, bytes.size(), f.get()) != bytes.size())
    throw IOError("error while writing mesh file '" + path + "' (disk full?).");
  if (std::fclose(f.release()) != 0) throw IOError("error while closing mesh file '" + path + "' (disk full?).");
}

std::string extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace

Mesh read_obj(const std::string& path, const ReadOptions& options) { return parse_obj(read_bytes(path), path, options); }

Mesh read_ply(const std::string& path, const ReadOptions& options) { return parse_ply(read_bytes(path), path, options); }

Mesh read_mesh(const std::string& path, const ReadOptions& options) {
  const std::string ext = extension(path);
  if (ext == ".obj") return read_obj(path, options);
  if (ext == ".ply") return read_ply(path, options);
  throw IOError("cannot read mesh '" + path + "': unknown extension '" + ext + "' (expected .obj or .ply).");
}

void write_obj(const std::string& path, const Mesh& mesh) { write_bytes(path, format_obj(mesh)); }

void write_ply(const std::string& path, const Mesh& mesh, PlyFormat format) { write_bytes(path, format_ply(mesh, format)); }

void write_mesh(const std::string& path, const Mesh& mesh) {
  const std::string ext = extension(path);
  if (ext == ".obj") return write_obj(path, mesh);
  if (ext == ".ply") return write_ply(path, mesh);
  throw IOError("cannot write mesh '" + path + "': unknown extension '" + ext + "' (expected .obj or .ply).");
}

}  // namespace oakink::geom
