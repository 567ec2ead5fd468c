// Writing a stored object out as a mesh file with its parts beside it.
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;

namespace oakink::repo {

// ---------------------------------------------------------------- export

std::string export_object(const Repository& repo, const std::string& id, const std::string& out_ply) {
  oak::Object o = repo.load_object(id);
  fs::path out(out_ply);
  std::string ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  require(ext == ".ply", "export writes a PLY file (with a per-vertex label); '" + out_ply + "' does not end in .ply");
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  geom::write_ply(out.string(), o.mesh);
  nlohmann::json j;
  j["id"] = o.id;
  j["name"] = o.name;
  j["category"] = o.category;
  j["top_class"] = oak::to_string(repo.taxonomy().at(o.category).top_class);
  j["source"] = oak::to_string(o.source);
  j["scale"] = 1.0;  // the exported mesh is in metres
  j["recenter"] = false;
  j["units"] = "m";
  j["parts"] = nlohmann::json::array();
  for (std::size_t i = 0; i < o.parts.size(); ++i)
    j["parts"].push_back({{"name", o.parts[i].name}, {"label", int(i)}, {"phrases", o.parts[i].phrases},
                          {"num_vertices", o.parts[i].vertex_count}});
  nlohmann::json prov;
  prov["generator"] = o.provenance.generator;
  if (!o.provenance.generator.empty()) prov["seed"] = o.provenance.seed;
  prov["params"] = o.provenance.params;
  prov["imported_from"] = o.provenance.imported_from;
  prov["user"] = o.provenance.user;
  prov["created_at"] = o.provenance.created_at;
  j["provenance"] = prov;
  fs::path sidecar = out;
  sidecar.replace_extension(".json");
  std::FILE* f = std::fopen(sidecar.c_str(), "wb");
  if (!f) throw IOError("cannot write '" + sidecar.string() + "'");
  std::string text = j.dump(2) + "\n";
  bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  ok = std::fclose(f) == 0 && ok;
  if (!ok) throw IOError("cannot write '" + sidecar.string() + "'");
  return sidecar.string();
}

}  // namespace oakink::repo
