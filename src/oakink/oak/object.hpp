#pragma once
// An Oak object: a mesh in the OakInk canonical frame (metres, centred on its bounding box)
// split into parts, each part carrying attribute phrases.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::oak {

// Where the object's geometry came from (paper Sec. 3.1 lists the first four).
enum class Source { SelfCollected, ShapeNet, YCB, ContactDB, Procedural, User };
std::string to_string(Source s);  // "self-collected", "shapenet", "ycb", "contactdb", "procedural", "user"
Source parse_source(const std::string& s);

struct Part {
  std::string name;                  // "blade", "handle", ...
  std::vector<int> vertices;         // indices into the object's mesh, sorted, unique
  std::vector<std::string> phrases;  // canonical attribute phrases (>= 1)
  int vertex_count = 0;              // == vertices.size(); kept when vertex sets are not loaded
};

// How a row came to be (stored per object).
struct Provenance {
  std::string generator;               // e.g. "oakink.procedural.mug/1"; empty for imports
  std::uint64_t seed = 0;              // generator seed
  std::map<std::string, double> params;  // generator shape parameters (m, rad) or import settings
  std::string imported_from;           // source path of an imported file
  std::string user;                    // who added it
  std::string created_at;              // ISO 8601 UTC
};

struct Object {
  std::string id;        // unique in a knowledge base / repository
  std::string name;      // human-readable
  std::string category;  // canonical category name
  Source source = Source::User;
  geom::Mesh mesh;       // metres, canonical frame; mesh.labels[v] = index of v's part or -1
  double scale = 1.0;    // factor applied to the file's coordinates to get metres (0.001 for mm)
  std::vector<Part> parts;
  Provenance provenance;
  int num_vertices = 0;  // == mesh.num_vertices(); kept when the mesh is not loaded
  int num_faces = 0;
};

// Canonical phrases of all parts, sorted, unique (the attribute set used for similarity).
std::vector<std::string> attribute_set(const Object& object);
// The part's index by name, or -1.
int find_part(const Object& object, const std::string& name);
// Per-vertex labels (part index, -1 for a vertex in no part) from the parts' vertex sets.
// \pre part vertex sets are disjoint and in [0, num_vertices)
std::vector<int> labels_from_parts(const std::vector<Part>& parts, int num_vertices);
// Fills each part's vertex set (and count) from per-vertex labels (label = part index).
void parts_from_labels(std::vector<Part>& parts, const std::vector<int>& labels);
// Sets num_vertices/num_faces from the mesh, part counts from vertex sets and mesh.labels from
// the parts (when the mesh is present).
void sync_counts(Object& object);
// Translates the mesh so its bounding-box centre is the origin (OakInk canonical frame);
// returns the translation applied (m).
geom::Vec3 center_on_bounding_box(geom::Mesh& mesh);

}  // namespace oakink::oak
