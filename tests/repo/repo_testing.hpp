#pragma once
// Helpers for the repository tests: a byte-level fingerprint of a directory tree, small
// labelled meshes and PLY point files in the released OakBase layout.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "oakink/geom/mesh.hpp"
#include "oakink/oak/object.hpp"

namespace repo_testing {

namespace fs = std::filesystem;

// Every file and folder under `dir` (relative path -> content; folders map to "/"), so two
// snapshots are equal exactly when the tree is byte-for-byte the same.
inline std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_directory()) {
      out[rel] = "/";
    } else {
      std::ifstream in(e.path(), std::ios::binary);
      std::ostringstream s;
      s << in.rdbuf();
      out[rel] = s.str();
    }
  }
  return out;
}

// The paths whose presence or bytes differ between two snapshots ("" when identical).
inline std::string differences(const std::map<std::string, std::string>& a, const std::map<std::string, std::string>& b) {
  std::string out;
  for (const auto& [k, v] : a)
    if (!b.count(k)) out += "removed " + k + "; ";
    else if (b.at(k) != v) out += "changed " + k + "; ";
  for (const auto& [k, v] : b)
    if (!a.count(k)) out += "added " + k + "; ";
  return out;
}

// A closed box [0, s]^3 (8 vertices, 12 faces, outward), labels: bottom 4 vertices 0, top 1.
inline oakink::geom::Mesh labelled_box(double s = 0.05) {
  oakink::geom::Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.F.resize(12, 3);
  for (int i = 0; i < 12; ++i) m.F.row(i) << f[i][0], f[i][1], f[i][2];
  m.labels = {0, 0, 0, 0, 1, 1, 1, 1};
  return m;
}

// A user object on labelled_box(): part "body" (contain sth, held by hand), part "lid" (cover sth).
inline oakink::oak::Object box_object(const std::string& id, const std::string& category = "box") {
  oakink::oak::Object o;
  o.id = id;
  o.name = "test " + id;
  o.category = category;
  o.source = oakink::oak::Source::User;
  o.mesh = labelled_box();
  o.parts = {{"body", {}, {"contain sth", "held_by_hand"}, 0}, {"lid", {}, {"cover_sth"}, 0}};
  return o;
}

inline void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// A PLY point cloud (vertex element only), ASCII or binary little-endian float.
inline void write_points_ply(const fs::path& p, const oakink::geom::MatX3d& P, bool binary) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment OakBase part points\n"
      << "element vertex " << P.rows() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  for (int i = 0; i < P.rows(); ++i) {
    if (binary) {
      float v[3] = {float(P(i, 0)), float(P(i, 1)), float(P(i, 2))};
      out.write(reinterpret_cast<const char*>(v), sizeof v);
      unsigned char rgb[3] = {200, 100, 50};
      out.write(reinterpret_cast<const char*>(rgb), 3);
    } else {
      out << P(i, 0) << " " << P(i, 1) << " " << P(i, 2) << " 200 100 50\n";
    }
  }
}

}  // namespace repo_testing
