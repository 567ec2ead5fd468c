#include "oakink/pipeline/scans.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/watertight.hpp"
#include "oakink/pipeline/tink_batch.hpp"
#include "oakink/repo/importers.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::pipeline {

namespace {

bool is_mesh_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".obj" || ext == ".ply";
}

json read_sidecar(const std::string& path) {
  json j = json::parse(read_file(path, "sidecar"), nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw InvalidInputError("sidecar '" + path + "' is not a JSON object");
  return j;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

}  // namespace

std::vector<ScanInput> list_scans(const std::string& dir, const std::map<std::string, std::string>& categories,
                                  const oak::Taxonomy& taxonomy) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InvalidInputError("'" + dir + "' is not a folder of scans");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && is_mesh_file(e.path())) files.push_back(e.path());
  if (ec) throw IOError("cannot list '" + dir + "': " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InvalidInputError("the folder '" + dir + "' holds no .obj or .ply mesh");

  std::vector<ScanInput> scans;
  std::vector<std::string> uncategorised, unknown;
  std::map<std::string, int> used;
  for (const fs::path& f : files) {
    ScanInput s;
    s.path = f.string();
    const std::string stem = f.stem().string();
    s.id = stem;
    const fs::path side = f.parent_path() / (stem + ".json");
    if (fs::exists(side)) {
      s.sidecar = side.string();
      const json j = read_sidecar(s.sidecar);
      if (j.contains("category") && j["category"].is_string()) s.category = j["category"].get<std::string>();
      if (j.contains("id") && j["id"].is_string()) s.id = j["id"].get<std::string>();
      s.has_parts = j.contains("parts") && j["parts"].is_array() && !j["parts"].empty();
    }
    if (const auto it = categories.find(stem); it != categories.end()) {
      used[stem]++;
      if (s.category.empty()) s.category = it->second;
    }
    if (s.category.empty()) {
      uncategorised.push_back(f.filename().string());
      continue;
    }
    const oak::Category* c = taxonomy.find(s.category);
    if (!c) {
      unknown.push_back(f.filename().string() + " ('" + s.category + "')");
      continue;
    }
    s.category = c->name;
    scans.push_back(std::move(s));
  }
  if (!uncategorised.empty())
    throw InvalidInputError("no category for " + join(uncategorised, ", ") + " in '" + dir +
                            "': give each a sidecar <stem>.json with \"category\" or map it with --scan-category "
                            "STEM=CATEGORY");
  if (!unknown.empty()) throw InvalidInputError("unknown category for " + join(unknown, ", ") + " (see oakink oak categories)");
  std::vector<std::string> stray;
  for (const auto& [stem, cat] : categories)
    if (!used.count(stem)) stray.push_back(stem);
  if (!stray.empty())
    throw InvalidInputError("--scan-category names " + join(stray, ", ") + ", which '" + dir + "' does not hold");
  std::map<std::string, std::string> ids;
  for (const auto& s : scans) {
    const auto [it, fresh] = ids.emplace(s.id, s.path);
    if (!fresh) throw InvalidInputError("two scans get the object id '" + s.id + "': " + it->second + " and " + s.path);
  }
  return scans;
}

AutoPartsResult add_with_auto_parts(repo::Repository& repo, const std::string& mesh_path, const std::string& category,
                                    const AutoPartsOptions& options) {
  require(options.label_sources >= 1, "label transfer needs at least one labelled source object");
  require(options.scale > 0, "the scan's scale must be positive");
  const learn::DeepSdf model = load_category_model(repo, category);
  repo::ObjectQuery q;
  q.category = category;
  std::vector<oak::Object> records = repo.find_objects(q);
  // objects the model was trained on first (their codes need no fitting)
  std::stable_sort(records.begin(), records.end(), [&](const oak::Object& x, const oak::Object& y) {
    return (model.find_code(x.id) >= 0) > (model.find_code(y.id) >= 0);
  });
  std::vector<tink::LabelledSource> sources;
  std::string canonical = repo.taxonomy().at(category).name;
  for (const oak::Object& rec : records) {
    if (int(sources.size()) >= options.label_sources) break;
    if (rec.parts.empty()) continue;
    const oak::Object o = repo.load_object(rec.id);
    tink::LabelledSource s = tink::labelled_source(o, latent_code(repo, model, o.id));
    if (std::none_of(s.labels.begin(), s.labels.end(), [](int l) { return l >= 0; })) continue;
    sources.push_back(std::move(s));
  }
  if (sources.empty())
    throw ConsistencyError("the repository has no object of category '" + category + "' with parts to label from");

  geom::ReadOptions ro;
  ro.weld = true;
  ro.weld_tolerance_m = 1e-6;
  geom::Mesh mesh = geom::read_mesh(mesh_path, ro);
  mesh.colors.resize(0, 3);
  mesh.N.resize(0, 3);
  mesh.labels.clear();
  if (options.scale != 1.0) mesh.V *= options.scale;
  oak::center_on_bounding_box(mesh);
  AutoPartsResult r;
  if (!geom::check_topology(mesh).watertight) {
    geom::WatertightOptions wo;
    wo.pitch_m = 0.002;
    mesh = geom::make_watertight(mesh, wo);
    r.watertight_copy = true;
  }
  r.transfer = tink::transfer_labels(model, sources, mesh, {});
  r.sources = int(sources.size());
  oak::Object& o = r.object;
  o.id = options.id.empty() ? fs::path(mesh_path).stem().string() : options.id;
  o.name = fs::path(mesh_path).stem().string();
  o.category = canonical;
  o.source = oak::Source::User;
  o.mesh = mesh;
  o.parts = tink::to_oak_parts(r.transfer);
  o.mesh.labels = r.transfer.labels;
  o.scale = options.scale;
  o.provenance.imported_from = fs::absolute(mesh_path).string();
  o.provenance.params["label_transfer_sources"] = double(sources.size());
  o.provenance.params["watertight_copy"] = r.watertight_copy ? 1.0 : 0.0;
  oak::sync_counts(o);
  r.id = repo.add_object(o);
  return r;
}

std::string add_scan(repo::Repository& repo, const ScanInput& scan, int label_sources) {
  if (scan.has_parts) {
    oak::Object o = repo::read_user_object(scan.path, scan.sidecar, repo.vocabulary());
    o.id = scan.id;
    o.category = scan.category;
    return repo.add_object(o);
  }
  AutoPartsOptions a;
  a.label_sources = label_sources;
  a.id = scan.id;
  if (!scan.sidecar.empty()) {
    const json j = read_sidecar(scan.sidecar);
    if (j.contains("scale")) {
      if (!j["scale"].is_number() || !(j["scale"].get<double>() > 0))
        throw InvalidInputError("sidecar '" + scan.sidecar + "': \"scale\" must be a positive number");
      a.scale = j["scale"].get<double>();
    }
  }
  return add_with_auto_parts(repo, scan.path, scan.category, a).id;
}

}  // namespace oakink::pipeline
