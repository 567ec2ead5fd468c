// `oakink oak ...`: the Oak knowledge base and its repository store: build the procedural
// library, list categories / phrases / objects / parts, similarity and clusters, intents, add
// and import objects, export and render them.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/oak/knowledge.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/pipeline/scans.hpp"
#include "oakink/render/render.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

std::string default_repo() { return repo::default_repository_dir(); }

struct OakArgs {
  std::string repo = default_repo();
  bool json = false;
  // build
  int per_category = 10;
  std::uint64_t seed = 0;
  std::vector<std::string> categories;
  bool no_progress = false;
  // objects
  std::string category, attribute, top_class, source;
  std::size_t limit = 0;
  // per object
  std::string id;
  std::size_t top = 5;
  double threshold = 0.5;
  // add / import / export / render
  std::string path, sidecar, meta, output;
  // add --parts auto: parts by label transfer from the category's objects (trained model)
  std::string parts_mode, add_id;
  int label_sources = 5;
  std::vector<std::string> objects_roots;
  int size = 480;
  int views = 1;
  // gallery
  int gallery_per_category = 3;
  int gallery_size = 220;
  bool legend = false;
  // extensions
  std::string name, kind = "function", synset, definition;
  std::vector<std::string> aliases;
};

repo::Repository open_repo(const OakArgs& a, repo::OpenMode mode) { return repo::Repository::open(a.repo, mode); }

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

json object_json(const oak::Object& o, const oak::Taxonomy& t) {
  json parts = json::array();
  for (const auto& p : o.parts) parts.push_back({{"name", p.name}, {"phrases", p.phrases}, {"num_vertices", p.vertex_count}});
  json j = {{"id", o.id},
            {"name", o.name},
            {"category", o.category},
            {"top_class", oak::to_string(t.at(o.category).top_class)},
            {"source", oak::to_string(o.source)},
            {"num_vertices", o.num_vertices},
            {"num_faces", o.num_faces},
            {"attributes", oak::attribute_set(o)},
            {"parts", parts}};
  if (!o.provenance.generator.empty()) j["provenance"] = {{"generator", o.provenance.generator}, {"seed", o.provenance.seed}};
  if (!o.provenance.imported_from.empty()) j["provenance"]["imported_from"] = o.provenance.imported_from;
  return j;
}

json intents_json(const std::vector<oak::IntentSupport>& v) {
  json out = json::array();
  for (const auto& s : v)
    out.push_back({{"intent", oak::to_string(s.intent)},
                   {"action_id", oak::released_action_id(s.intent)},
                   {"supported", s.supported},
                   {"part", s.part},
                   {"reason", s.reason}});
  return out;
}

// ---------------------------------------------------------------- pictures

// A picture of one labelled mesh coloured by part, from a view that suits its shape: flat
// objects (thinnest along z) from above, long thin ones from their side; `turn_deg` turns the
// camera about the vertical from there (the other views of `oak render --views N`).
render::Image object_picture(const geom::Mesh& mesh, int size, double turn_deg = 0) {
  render::Scene scene;
  scene.add(mesh, mesh.labels.empty() ? render::Coloring::Uniform : render::Coloring::Label);
  render::Sphere sphere = render::bounding_sphere(scene.meshes());
  geom::Vec3 ext = mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff();
  int thin = 0;
  ext.minCoeff(&thin);
  double elevation = 20, azimuth_deg = 30;
  if (thin == 2) elevation = 55;
  if (thin == 1) azimuth_deg = -15;
  if (thin == 0) azimuth_deg = 75;
  azimuth_deg += turn_deg;
  render::RenderOptions options;
  options.supersample = 2;
  render::Camera cam = render::orbit_camera(render::intrinsics_from_fov(size, size, 30), sphere, azimuth_deg, elevation);
  return render::render(scene, cam, options);
}

// A legend strip: one coloured swatch + part name (and phrases) per part.
render::Image with_legend(const render::Image& picture, const oak::Object& o, bool phrases) {
  const int scale = picture.width >= 400 ? 2 : 1;
  const int line = render::kLineAdvance * scale + 4;
  render::Image out = render::Image::filled(picture.width, picture.height + line * int(o.parts.size() + 1) + 6, render::Color(1, 1, 1));
  render::paste(out, picture, 0, 0);
  int y = picture.height + 4;
  render::draw_text(out, 6, y, o.category + "  " + o.id, render::Color(0, 0, 0), scale);
  y += line;
  for (std::size_t i = 0; i < o.parts.size(); ++i) {
    render::fill_rect(out, 6, y, 10 * scale, 7 * scale, render::palette_color(int(i)));
    std::string text = o.parts[i].name;
    if (phrases) text += ": " + join(o.parts[i].phrases);
    int max_chars = std::max(4, (picture.width - 24 * scale) / (render::kGlyphAdvance * scale));
    if (int(text.size()) > max_chars) text = text.substr(0, std::size_t(max_chars - 3)) + "...";
    render::draw_text(out, 12 + 10 * scale, y, text, render::Color(0.1f, 0.1f, 0.1f), scale);
    y += line;
  }
  return out;
}

// ---------------------------------------------------------------- commands

void run_build(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::Create);
  repo::ProceduralImport p;
  p.per_category = a.per_category;
  p.seed = a.seed;
  p.categories = a.categories;
  p.progress = !a.no_progress && !a.json;
  auto report = repo::import_procedural(r, p);
  if (a.json) {
    print_line(json{{"repo", r.root()}, {"added", report.added}, {"already_present", report.already_present}, {"per_category", report.per_category}, {"seconds", report.seconds},
                    {"objects_in_repo", r.count_objects()}}
                   .dump());
  } else {
    print_line(report.summary() + " into " + r.root() + " (" + std::to_string(r.count_objects()) + " objects in all)");
  }
}

void run_categories(const OakArgs& a) {
  std::optional<repo::Repository> r;
  if (fs::exists(fs::path(a.repo) / repo::kDatabaseFile) || a.repo != default_repo())
    r = open_repo(a, repo::OpenMode::ReadOnly);
  const oak::Taxonomy t = r ? r->taxonomy() : oak::Taxonomy::builtin();
  std::map<std::string, std::size_t> counts;
  if (r)
    for (const auto& o : r->find_objects()) counts[o.category]++;
  json out = json::array();
  std::ostringstream text;
  for (const auto& c : t.categories()) {
    out.push_back({{"name", c.name},
                   {"top_class", oak::to_string(c.top_class)},
                   {"synset", c.synset},
                   {"definition", c.definition},
                   {"aliases", c.aliases},
                   {"origin", oak::to_string(c.origin)},
                   {"generator", oak::has_generator(c.name)},
                   {"objects", counts[c.name]}});
    text << std::left << std::setw(17) << c.name << std::setw(10) << oak::to_string(c.top_class) << std::setw(24) << c.synset
         << (oak::has_generator(c.name) ? "gen " : "    ") << std::setw(6) << (r ? std::to_string(counts[c.name]) : "") << c.definition
         << (c.origin == oak::Origin::Paper ? "" : " [" + oak::to_string(c.origin) + "]") << "\n";
  }
  if (a.json)
    print_line(out.dump());
  else
    std::cout << text.str() << t.categories().size() << " categories" << (r ? " (object counts from " + r->root() + ")" : "") << "\n";
}

void run_phrases(const OakArgs& a) {
  std::optional<repo::Repository> r;
  if (fs::exists(fs::path(a.repo) / repo::kDatabaseFile) || a.repo != default_repo())
    r = open_repo(a, repo::OpenMode::ReadOnly);
  const oak::Vocabulary v = r ? r->vocabulary() : oak::Vocabulary::builtin();
  json out = json::array();
  for (const auto& p : v.phrases()) {
    out.push_back({{"name", p.name}, {"kind", oak::to_string(p.kind)}, {"origin", oak::to_string(p.origin)}, {"toolkit", p.toolkit}, {"aliases", p.aliases}});
    if (!a.json)
      std::cout << std::left << std::setw(18) << p.name << std::setw(13) << oak::to_string(p.kind) << std::setw(9) << oak::to_string(p.origin)
                << p.toolkit << "\n";
  }
  if (a.json) print_line(out.dump());
}

void run_objects(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadOnly);
  auto objs = r.find_objects({a.category, a.top_class, a.attribute, a.source, a.limit});
  if (a.json) {
    json out = json::array();
    for (const auto& o : objs) out.push_back(object_json(o, r.taxonomy()));
    print_line(out.dump());
    return;
  }
  std::size_t w = 4;
  for (const auto& o : objs) w = std::max(w, o.id.size() + 2);
  for (const auto& o : objs)
    std::cout << std::left << std::setw(int(w)) << o.id << std::setw(17) << o.category << std::setw(10)
              << oak::to_string(r.taxonomy().at(o.category).top_class) << std::setw(12) << oak::to_string(o.source)
              << join(oak::attribute_set(o)) << "\n";
  std::cout << objs.size() << (objs.size() == 1 ? " object" : " objects") << "\n";
}

void run_parts(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadOnly);
  auto o = r.find_object(a.id);
  if (!o) throw ConsistencyError("unknown object id '" + a.id + "' in repository '" + r.root() + "'");
  auto intents = oak::intents_of(*o, r.vocabulary());
  if (a.json) {
    json j = object_json(*o, r.taxonomy());
    j["intents"] = intents_json(intents);
    print_line(j.dump());
    return;
  }
  std::cout << o->id << " (" << o->category << ", " << oak::to_string(r.taxonomy().at(o->category).top_class) << "): "
            << o->num_vertices << " vertices\n";
  for (std::size_t i = 0; i < o->parts.size(); ++i)
    std::cout << "  part " << i << " " << std::left << std::setw(14) << o->parts[i].name << std::setw(7) << o->parts[i].vertex_count
              << join(o->parts[i].phrases) << "\n";
  for (const auto& s : intents)
    std::cout << "  " << std::left << std::setw(9) << oak::to_string(s.intent) << (s.supported ? "-> " + s.part : "not supported")
              << "  (" << s.reason << ")\n";
}

void run_intents(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadOnly);
  auto o = r.find_object(a.id);
  if (!o) throw ConsistencyError("unknown object id '" + a.id + "' in repository '" + r.root() + "'");
  auto intents = oak::intents_of(*o, r.vocabulary());
  if (a.json) {
    print_line(intents_json(intents).dump());
    return;
  }
  for (const auto& s : intents)
    std::cout << std::left << std::setw(9) << oak::to_string(s.intent) << std::setw(6) << oak::released_action_id(s.intent)
              << (s.supported ? s.part : "-") << "  " << s.reason << "\n";
}

void run_similar(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadOnly);
  auto sims = r.similar(a.id, a.top);
  if (a.json) {
    json out = json::array();
    for (const auto& s : sims) out.push_back({{"id", s.id}, {"category", s.category}, {"similarity", s.similarity}});
    print_line(out.dump());
    return;
  }
  std::size_t w = 4;
  for (const auto& s : sims) w = std::max(w, s.id.size() + 2);
  for (const auto& s : sims)
    std::cout << std::fixed << std::setprecision(3) << s.similarity << "  " << std::left << std::setw(int(w)) << s.id << s.category << "\n";
}

void run_clusters(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadOnly);
  oak::KnowledgeBase kb = r.knowledge();
  auto clusters = kb.clusters(a.threshold);
  if (a.json) {
    json out = json::array();
    for (const auto& c : clusters)
      out.push_back({{"size", c.ids.size()}, {"shared_attributes", c.shared_attributes}, {"categories", c.categories}, {"ids", c.ids}});
    print_line(out.dump());
    return;
  }
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    const auto& c = clusters[i];
    std::vector<std::string> cats;
    for (const auto& [name, n] : c.categories) cats.push_back(name + " " + std::to_string(n));
    std::cout << "cluster " << i << ": " << c.ids.size() << " objects (" << join(cats) << "); shared: "
              << (c.shared_attributes.empty() ? "-" : join(c.shared_attributes)) << "\n";
  }
}

// `oak add MESH --category C --parts auto`: a mesh without parts (a scan, metres, z-up) labelled
// by label transfer from the category's objects in the repository (pipeline::add_with_auto_parts).
void run_add_auto_parts(const OakArgs& a) {
  if (a.category.empty()) throw InvalidInputError("oak add --parts auto needs --category");
  if (fs::is_directory(a.path)) throw InvalidInputError("oak add --parts auto takes one mesh file, not a folder");
  auto r = open_repo(a, repo::OpenMode::ReadWrite);
  pipeline::AutoPartsOptions opt;
  opt.label_sources = a.label_sources;
  opt.id = a.add_id;
  const pipeline::AutoPartsResult res = pipeline::add_with_auto_parts(r, a.path, a.category, opt);
  const oak::Object& o = res.object;
  if (a.json) {
    json parts = json::array();
    for (const auto& p : o.parts) parts.push_back({{"name", p.name}, {"phrases", p.phrases}, {"num_vertices", p.vertex_count}});
    json src = json::array();
    for (const auto& s : res.transfer.report.sources)
      src.push_back({{"id", s.id}, {"weight", s.weight}, {"agreement", s.agreement}});
    print_line(json{{"added", 1}, {"ids", {res.id}}, {"parts", parts}, {"sources", src},
                    {"watertight_copy", res.watertight_copy}, {"seconds", res.transfer.report.seconds}}
                   .dump());
    return;
  }
  std::cerr << res.transfer.report.summary() << "\n";
  std::string parts;
  for (const auto& p : o.parts) parts += (parts.empty() ? "" : ", ") + p.name + " (" + std::to_string(p.vertex_count) + ")";
  print_line("added " + res.id + " (" + o.category + ") with parts by label transfer from " + std::to_string(res.sources) +
             " objects: " + parts + (res.watertight_copy ? "; stored its watertight copy" : ""));
}

void run_add(const OakArgs& a) {
  if (!a.parts_mode.empty()) {
    if (a.parts_mode != "auto") throw InvalidInputError("--parts takes 'auto'");
    run_add_auto_parts(a);
    return;
  }
  auto r = open_repo(a, repo::OpenMode::ReadWrite);
  repo::MeshImport m;
  m.sidecar = a.sidecar;
  m.progress = !a.json && !a.no_progress;
  auto report = repo::import_meshes(r, a.path, m);
  if (a.json)
    print_line(json{{"added", report.added}, {"ids", report.ids}}.dump());
  else
    print_line(report.summary() + ": " + join(report.ids));
}

void run_import_oakbase(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::Create);
  repo::OakBaseImport o;
  o.metadata_dir = a.meta;
  o.mesh_roots = a.objects_roots;
  o.progress = !a.json && !a.no_progress;
  auto report = repo::import_oakbase(r, a.path, o);
  for (const auto& w : report.warnings) std::cerr << "oakink: warning: " << w << "\n";
  if (a.json)
    print_line(json{{"added", report.added}, {"already_present", report.already_present}, {"per_category", report.per_category}, {"warnings", report.warnings}}.dump());
  else
    print_line(report.summary());
}

void run_add_category(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadWrite);
  r.add_category({a.name, oak::parse_top_class(a.top_class), a.synset, a.definition, a.aliases, oak::Origin::User});
  print_line("added category '" + oak::normalize_name(a.name) + "' to " + r.root());
}

void run_add_phrase(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadWrite);
  r.add_phrase({a.name, oak::parse_phrase_kind(a.kind), oak::Origin::User, "", a.aliases});
  print_line("added phrase '" + oak::normalize_name(a.name) + "' to " + r.root());
}

void run_export(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadOnly);
  std::string sidecar = repo::export_object(r, a.id, a.output);
  print_line("wrote " + a.output + " and " + sidecar);
}

void run_render(const OakArgs& a) {
  auto r = open_repo(a, repo::OpenMode::ReadOnly);
  oak::Object o = r.load_object(a.id);
  std::vector<render::Image> views;
  for (int i = 0; i < a.views; ++i) views.push_back(object_picture(o.mesh, a.size, 360.0 * i / a.views));
  render::Image picture = with_legend(render::tile(views, 0, render::Color(1, 1, 1), 2), o, true);
  render::write_png(a.output, picture);
  print_line("wrote " + a.output + ": " + o.id + " coloured by part (" + std::to_string(o.parts.size()) + " parts)");
}

// Renders the procedural library itself (no repository): instances per category, tiled.
void run_gallery(const OakArgs& a) {
  std::vector<std::string> cats = a.categories.empty() ? oak::procedural_categories() : a.categories;
  const int n = a.gallery_per_category, size = a.gallery_size;
  std::vector<render::Image> tiles;
  for (const auto& c : cats)
    for (int i = 0; i < n; ++i) {
      oak::Object o = oak::generate_object(c, oak::instance_seed(a.seed, c, i));
      render::Image pic = object_picture(o.mesh, size);
      render::draw_text(pic, 4, 4, o.category, render::Color(0, 0, 0), size >= 300 ? 2 : 1);
      tiles.push_back(a.legend ? with_legend(pic, o, true) : pic);
    }
  int columns = n * std::max(1, 6 / std::max(1, n));
  render::write_png(a.output, render::tile(tiles, columns, render::Color(1, 1, 1), 3));
  print_line("wrote " + a.output + ": " + std::to_string(tiles.size()) + " procedural objects of " + std::to_string(cats.size()) +
             " categories");
}

void add_oak_commands(CLI::App& app) {
  static OakArgs a;
  auto* oak_cmd = app.add_subcommand("oak", "The Oak object knowledge base and its repository store (--repo DIR, default $OAKINK_REPO or ./oakink-repo)");
  oak_cmd->require_subcommand(1);
  auto repo_opt = [](CLI::App* c) {
    c->add_option("--repo", a.repo, "Repository directory (default: $OAKINK_REPO, else ./oakink-repo)");
  };
  auto json_flag = [](CLI::App* c) { c->add_flag("--json", a.json, "Print JSON instead of text"); };

  auto* build = oak_cmd->add_subcommand("build", "Build (or extend) a repository with the procedural object library; instances it holds already "
                                                      "are kept, the others added");
  build->add_option("--out,--repo", a.repo, "Repository directory (created when absent or empty)");
  build->add_option("--per-category", a.per_category, "Instances per category")->check(CLI::Range(0, 100000));
  build->add_option("--seed", a.seed, "Library seed: instance i of category c uses instance_seed(seed, c, i)");
  build->add_option("--categories", a.categories, "Only these categories (comma separated)")->delimiter(',');
  build->add_flag("--no-progress", a.no_progress, "No progress bar");
  json_flag(build);
  build->callback([] { run_build(a); });

  auto* cats = oak_cmd->add_subcommand("categories", "The taxonomy: categories with top class, WordNet synset, generator, object count");
  repo_opt(cats);
  json_flag(cats);
  cats->callback([] { run_categories(a); });

  auto* phrases = oak_cmd->add_subcommand("phrases", "The attribute phrases: kind (function / hand-action), origin, toolkit spelling");
  repo_opt(phrases);
  json_flag(phrases);
  phrases->callback([] { run_phrases(a); });

  auto* objects = oak_cmd->add_subcommand("objects", "Objects in the repository, filtered by category, top class, attribute phrase, source");
  repo_opt(objects);
  objects->add_option("--category", a.category, "Category name or alias (e.g. trigger_sprayer)");
  objects->add_option("--top-class", a.top_class, "maniptool or functool");
  objects->add_option("--attribute", a.attribute, "An attribute phrase in any accepted spelling, e.g. \"cut sth\" or cut_sth");
  objects->add_option("--source", a.source, "procedural, user, self-collected, shapenet, ycb, contactdb");
  objects->add_option("--limit", a.limit, "At most this many");
  json_flag(objects);
  objects->callback([] { run_objects(a); });

  auto* parts = oak_cmd->add_subcommand("parts", "An object's parts with their phrases, and the intents it supports");
  repo_opt(parts);
  parts->add_option("OBJECT_ID", a.id, "Object id")->required();
  json_flag(parts);
  parts->callback([] { run_parts(a); });

  auto* intents = oak_cmd->add_subcommand("intents", "Which intents (use, hold, lift-up, hand-out, receive) an object supports, on which part");
  repo_opt(intents);
  intents->add_option("OBJECT_ID", a.id, "Object id")->required();
  json_flag(intents);
  intents->callback([] { run_intents(a); });

  auto* similar = oak_cmd->add_subcommand("similar", "Objects most similar by affordance (Jaccard over attribute phrases)");
  repo_opt(similar);
  similar->add_option("OBJECT_ID", a.id, "Object id")->required();
  similar->add_option("--top", a.top, "How many")->check(CLI::Range(1, 1000000));
  json_flag(similar);
  similar->callback([] { run_similar(a); });

  auto* clusters = oak_cmd->add_subcommand("clusters", "Affordance clusters (average linkage over Jaccard similarity)");
  repo_opt(clusters);
  clusters->add_option("--threshold", a.threshold, "Stop merging below this mean similarity")->check(CLI::Range(0.0, 1.0));
  json_flag(clusters);
  clusters->callback([] { run_clusters(a); });

  auto* add = oak_cmd->add_subcommand("add", "Add a user mesh (or every mesh in a folder) with its JSON sidecar; all or nothing");
  repo_opt(add);
  add->add_option("MESH", a.path, "A .ply/.obj file or a folder of them")->required();
  add->add_option("--sidecar", a.sidecar, "Sidecar JSON of a single mesh (default: same stem, .json)");
  add->add_flag("--no-progress", a.no_progress, "No progress bar");
  add->add_option("--parts", a.parts_mode,
                  "auto: no sidecar; parts by label transfer from the category's objects (needs --category and a "
                  "trained model, `oakink tink train`)")
      ->check(CLI::IsMember({"auto"}));
  add->add_option("--category", a.category, "Category of the mesh (with --parts auto)");
  add->add_option("--id", a.add_id, "Object id (with --parts auto; default: the file's stem)");
  add->add_option("--label-sources", a.label_sources, "Labelled objects to transfer from (with --parts auto)")
      ->check(CLI::Range(1, 100));
  json_flag(add);
  add->callback([] { run_add(a); });

  auto* imp = oak_cmd->add_subcommand("import-oakbase", "Import the released OakBase layout (<category>/<id>/part_XX.ply + .json)");
  repo_opt(imp);
  imp->add_option("OAKBASE", a.path, "The OakBase folder")->required();
  imp->add_option("--meta", a.meta, "Folder with object_id.json / virtual_object_id.json");
  imp->add_option("--objects", a.objects_roots, "Object mesh roots (OakInkObjectsV2, OakInkVirtualObjectsV2)");
  imp->add_flag("--no-progress", a.no_progress, "No progress bar");
  json_flag(imp);
  imp->callback([] { run_import_oakbase(a); });

  auto* addc = oak_cmd->add_subcommand("add-category", "Extend the taxonomy of a repository");
  repo_opt(addc);
  addc->add_option("NAME", a.name, "Category name")->required();
  addc->add_option("--top-class", a.top_class, "maniptool or functool")->required();
  addc->add_option("--synset", a.synset, "WordNet synset name, e.g. spatula.n.02")->required();
  addc->add_option("--definition", a.definition, "One line")->required();
  addc->add_option("--alias", a.aliases, "Other spellings (repeatable)");
  addc->callback([] { run_add_category(a); });

  auto* addp = oak_cmd->add_subcommand("add-phrase", "Extend the attribute vocabulary of a repository");
  repo_opt(addp);
  addp->add_option("NAME", a.name, "Phrase, e.g. \"flip sth\"")->required();
  addp->add_option("--kind", a.kind, "function or hand-action")->check(CLI::IsMember({"function", "hand-action"}));
  addp->add_option("--alias", a.aliases, "Other spellings (repeatable)");
  addp->callback([] { run_add_phrase(a); });

  auto* exp = oak_cmd->add_subcommand("export", "Write an object's mesh with part labels (PLY `label`) and a JSON sidecar");
  repo_opt(exp);
  exp->add_option("OBJECT_ID", a.id, "Object id")->required();
  exp->add_option("OUT", a.output, "Output .ply (the sidecar is written next to it as .json)")->required();
  exp->callback([] { run_export(a); });

  auto* ren = oak_cmd->add_subcommand("render", "Render an object coloured by part, with a legend of parts and phrases");
  repo_opt(ren);
  ren->add_option("OBJECT_ID", a.id, "Object id")->required();
  ren->add_option("-o,--output", a.output, "Output PNG")->required();
  ren->add_option("--size", a.size, "View size in pixels")->check(CLI::Range(64, 4096));
  ren->add_option("--views", a.views, "Number of views around the object")->check(CLI::Range(1, 16));
  ren->callback([] { run_render(a); });

  auto* gal = oak_cmd->add_subcommand("gallery", "Render the procedural library (no repository): instances of each category, tiled");
  gal->add_option("-o,--output", a.output, "Output PNG")->required();
  gal->add_option("--per-category", a.gallery_per_category, "Instances per category")->check(CLI::Range(1, 20));
  gal->add_option("--seed", a.seed, "Library seed");
  gal->add_option("--categories", a.categories, "Only these categories (comma separated)")->delimiter(',');
  gal->add_option("--size", a.gallery_size, "Tile size in pixels")->check(CLI::Range(64, 2048));
  gal->add_flag("--legend", a.legend, "Write each part's name and phrases under its picture");
  gal->callback([] { run_gallery(a); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(40, add_oak_commands);

}  // namespace oakink::cli
