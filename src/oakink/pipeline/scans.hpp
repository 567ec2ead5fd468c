#pragma once
// A user's folder of scans through the pipeline (issue 18, part 4): the meshes of a folder,
// each with its category, added to a repository with their parts: the sidecar's when it names
// parts, else parts carried over by label transfer (tink::transfer_labels) from the category's
// labelled objects along the category's shape model. `oakink oak add --parts auto` adds one
// scan this way; `oakink build-repo --objects-from DIR` adds a folder and runs every stage on
// it (its objects get synthesised grasps and the transfers of the category's source grasps).
#include <map>
#include <string>
#include <vector>

#include "oakink/learn/deepsdf.hpp"
#include "oakink/oak/object.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/tink/label_transfer.hpp"

namespace oakink::pipeline {

struct ScanInput {
  std::string path;      // a .obj / .ply mesh (metres, z-up, unless the sidecar says "scale")
  std::string sidecar;   // <stem>.json beside it (the format `oakink oak add` reads); "" when none
  std::string category;  // the sidecar's "category", else the mapping's
  std::string id;        // object id: the sidecar's "id", else the file stem
  bool has_parts = false;  // the sidecar names parts: they are used as given
};

// The meshes of `dir` (.obj and .ply, sorted by name, not recursive). A mesh's category is its
// sidecar's "category", else `categories[stem]`. Throws InvalidInputError for a folder without
// meshes and, naming every one of them, for meshes without a category or with one the taxonomy
// does not know; `categories` naming a stem the folder lacks is refused too (a typo).
std::vector<ScanInput> list_scans(const std::string& dir, const std::map<std::string, std::string>& categories,
                                  const oak::Taxonomy& taxonomy);

struct AutoPartsOptions {
  int label_sources = 5;  // labelled objects of the category voting (trained codes first)
  std::string id;         // "" : the file stem
  double scale = 1.0;     // file units -> metres
};

struct AutoPartsResult {
  std::string id;
  oak::Object object;                 // as stored (mesh, parts, labels)
  tink::LabelTransferResult transfer;
  int sources = 0;                    // labelled objects that voted
  bool watertight_copy = false;       // the scan was open: its closed copy was labelled and stored
};

// Reads a scan, centres it on its bounding box (the OakInk canonical frame), closes it when it is
// open (geom::make_watertight, 2 mm), labels it from up to `label_sources` labelled objects of
// `category` with the category's model (`load_category_model`), names its parts with their
// phrases, and adds it as a user object. Throws ConsistencyError when the category has no
// trained model or no labelled object.
AutoPartsResult add_with_auto_parts(repo::Repository& repo, const std::string& mesh_path, const std::string& category,
                                    const AutoPartsOptions& options = {});

// Adds one scan of list_scans: with its sidecar's parts when it names any, else
// add_with_auto_parts. Returns the object id.
std::string add_scan(repo::Repository& repo, const ScanInput& scan, int label_sources = 5);

}  // namespace oakink::pipeline
