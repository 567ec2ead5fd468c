#include "oakink/oak/object.hpp"

#include <algorithm>

#include "oakink/core/errors.hpp"
#include "oakink/oak/taxonomy.hpp"

namespace oakink::oak {

std::string to_string(Source s) {
  switch (s) {
    case Source::SelfCollected: return "self-collected";
    case Source::ShapeNet: return "shapenet";
    case Source::YCB: return "ycb";
    case Source::ContactDB: return "contactdb";
    case Source::Procedural: return "procedural";
    case Source::User: return "user";
  }
  return "user";
}

Source parse_source(const std::string& s) {
  std::string n = normalize_name(s);
  if (n == "self collected" || n == "selfcollected" || n == "vendor") return Source::SelfCollected;
  if (n == "shapenet") return Source::ShapeNet;
  if (n == "ycb") return Source::YCB;
  if (n == "contactdb") return Source::ContactDB;
  if (n == "procedural") return Source::Procedural;
  if (n == "user") return Source::User;
  throw InvalidInputError("unknown object source '" + s +
                          "': expected self-collected, shapenet, ycb, contactdb, procedural or user");
}

std::vector<std::string> attribute_set(const Object& object) {
  std::vector<std::string> out;
  for (const auto& p : object.parts) out.insert(out.end(), p.phrases.begin(), p.phrases.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

int find_part(const Object& object, const std::string& name) {
  for (std::size_t i = 0; i < object.parts.size(); ++i)
    if (object.parts[i].name == name) return int(i);
  return -1;
}

std::vector<int> labels_from_parts(const std::vector<Part>& parts, int num_vertices) {
  std::vector<int> labels(std::size_t(num_vertices), -1);
  for (std::size_t i = 0; i < parts.size(); ++i)
    for (int v : parts[i].vertices) {
      require(v >= 0 && v < num_vertices, "part '" + parts[i].name + "' names vertex " + std::to_string(v) +
                                              " but the mesh has " + std::to_string(num_vertices));
      require(labels[std::size_t(v)] < 0, "vertex " + std::to_string(v) + " belongs to two parts");
      labels[std::size_t(v)] = int(i);
    }
  return labels;
}

void parts_from_labels(std::vector<Part>& parts, const std::vector<int>& labels) {
  for (auto& p : parts) p.vertices.clear();
  for (std::size_t v = 0; v < labels.size(); ++v) {
    int l = labels[v];
    if (l >= 0 && l < int(parts.size())) parts[std::size_t(l)].vertices.push_back(int(v));
  }
  for (auto& p : parts) p.vertex_count = int(p.vertices.size());
}

void sync_counts(Object& object) {
  if (object.mesh.num_vertices() == 0) return;
  object.num_vertices = object.mesh.num_vertices();
  object.num_faces = object.mesh.num_faces();
  for (auto& p : object.parts) {
    std::sort(p.vertices.begin(), p.vertices.end());
    p.vertices.erase(std::unique(p.vertices.begin(), p.vertices.end()), p.vertices.end());
    p.vertex_count = int(p.vertices.size());
  }
  object.mesh.labels = labels_from_parts(object.parts, object.num_vertices);
}

geom::Vec3 center_on_bounding_box(geom::Mesh& mesh) {
  if (mesh.num_vertices() == 0) return geom::Vec3::Zero();
  geom::Vec3 lo = mesh.V.colwise().minCoeff().transpose();
  geom::Vec3 hi = mesh.V.colwise().maxCoeff().transpose();
  geom::Vec3 t = -0.5 * (lo + hi);
  mesh.V.rowwise() += t.transpose();
  return t;
}

}  // namespace oakink::oak
