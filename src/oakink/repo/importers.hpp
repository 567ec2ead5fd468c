#pragma once
// Importers into a repository. Each runs in one Transaction: objects stream in one by one
// (bounded memory), and any failure (a bad file at position k, an unknown phrase, an
// interruption) rolls everything back, leaving the store as it was.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "oakink/repo/store.hpp"

namespace oakink::repo {

// What an import did.
struct ImportReport {
  std::size_t added = 0;
  std::size_t already_present = 0;  // oak build: instances the repository held before, kept as they were
  std::map<std::string, std::size_t> per_category;
  std::vector<std::string> ids;
  std::vector<std::string> warnings;
  double seconds = 0;
  std::string summary() const;  // one paragraph
};

// Common options.
struct ImportOptions {
  std::string user;        // provenance; default default_user()
  bool progress = false;   // progress bar on stderr
  // Test seam, see Transaction::after_mesh_written.
  std::function<void(std::size_t)> after_mesh_written;
};

// (1) The procedural library: per_category instances of each category (all categories with a
// generator when `categories` is empty), ids "proc-<slug>-s<seed>-<index>", instance seeds
// oak::instance_seed(seed, category, index).
struct ProceduralImport : ImportOptions {
  int per_category = 10;
  std::uint64_t seed = 0;
  std::vector<std::string> categories;
};
ImportReport import_procedural(Repository& repo, const ProceduralImport& options);

// (2) User meshes: a .ply/.obj file, or every such file in a folder (sorted by name, not
// recursive), each with a JSON sidecar (default: same stem, .json):
//   {"id"?: str, "name"?: str, "category": str, "source"?: str (default "user"),
//    "scale"?: number (file units -> metres, default 1), "recenter"?: bool (default true:
//    centre on the bounding box, the OakInk canonical frame),
//    "parts": [{"name": str, "phrases": [str, ...],
//               "vertices"?: [int, ...] | "label"?: int}]}
// A part without "vertices" takes the vertices whose PLY `label` equals its "label" (default:
// its position in the list); a single part without either covers the whole mesh.
struct MeshImport : ImportOptions {
  std::string sidecar;  // for a single file: an explicit sidecar path
};
ImportReport import_meshes(Repository& repo, const std::string& path, const MeshImport& options);

// (3) The released OakBase layout:
//   OakBase/<category folder>/<instance id>/part_XX.ply (the part's points) + part_XX.json
//   {"name": str, "attr": [toolkit phrases]},
// with the object meshes found through the OakInk metadata: metadata_dir/object_id.json and
// virtual_object_id.json map id -> {"name": folder, ...}; the mesh is
// <root>/<folder>/align/*.obj|ply for root in mesh_roots (a name containing "align"
// preferred), else <root>/<id>/align/... . Without a mesh, part files that carry faces are
// concatenated. Each mesh vertex takes the part of its nearest part point; all is centred on
// the mesh's bounding box.
struct OakBaseImport : ImportOptions {
  std::string metadata_dir;             // holds object_id.json / virtual_object_id.json; "" = none
  std::vector<std::string> mesh_roots;  // e.g. OakInkObjectsV2, OakInkVirtualObjectsV2
  double max_part_distance_m = 0.01;    // median mesh-to-part distance above this: frames differ, refuse
};
ImportReport import_oakbase(Repository& repo, const std::string& oakbase_dir, const OakBaseImport& options);

// (4) Interactions in the released OakInk-Shape layout (ink::import_oakink_shape), onto
// objects already in the store (matched by object id). Grasps on objects the store lacks are
// skipped and reported per object id; grasps whose id is already stored are left alone (so a
// second import adds nothing). Handover pairs among the added grasps are stored too. All in
// one transaction: a refused grasp (category differs from the stored object's, invalid
// parameters) rolls everything back.
struct InkShapeImport {
  std::string user;  // provenance; default default_user()
};
struct InkImportReport {
  std::size_t read = 0;            // grasps found in the folder
  std::size_t added = 0;
  std::size_t already_stored = 0;
  std::size_t handover_pairs = 0;  // pairs added
  std::map<std::string, std::size_t> skipped_objects;  // object id not in the store -> grasps skipped
  std::vector<std::string> skipped_folders;            // folders without hand_param.pkl
  std::vector<std::string> ids;                        // added, in id order
  std::string summary() const;  // one paragraph naming the skipped objects
};
InkImportReport import_oakink_shape(Repository& repo, const std::string& path, const InkShapeImport& options = {});

// Reads one user mesh and its sidecar into an object (what import_meshes adds per file).
oak::Object read_user_object(const std::string& mesh_path, const std::string& sidecar_path, const oak::Vocabulary& vocabulary);
// The same from a mesh in memory and the sidecar's JSON (the Python binding's add_object):
// `where` names the sidecar and `mesh_name` the mesh in messages, `stem` gives the default name
// and id ("user-<stem>"). Validation as read_user_object; provenance.imported_from left empty.
oak::Object make_user_object(geom::Mesh mesh, const nlohmann::json& sidecar, const std::string& where,
                             const std::string& mesh_name, const std::string& stem, const oak::Vocabulary& vocabulary);

// The mesh of a released OakInk object, in the frame its OakInk-Shape grasps are in:
// <root>/<name>/align/*.obj|ply for each root of mesh_roots (OakInkObjectsV2,
// OakInkVirtualObjectsV2), with name from metadata_dir's object_id.json /
// virtual_object_id.json ("" = no metadata), else <root>/<object_id>/align/..., a file with
// "align" in its name preferred; welded and centred on its bounding box as import_oakbase does.
// Throws IOError naming the roots searched.
geom::Mesh read_released_object_mesh(const std::string& object_id, const std::vector<std::string>& mesh_roots,
                                     const std::string& metadata_dir = "");

}  // namespace oakink::repo
