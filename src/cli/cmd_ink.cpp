// `oakink ink ...`: interactions in the repository store: list them (by object, category,
// intent, provenance), compute and store an interaction's contact, import the released
// OakInk-Shape layout onto stored objects, render a hand on its object with the contact.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/render/render.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

std::string default_repo() { return repo::default_repository_dir(); }

struct InkArgs {
  std::string repo = default_repo();
  bool json = false;
  // list
  std::string object, category, intent, provenance;
  std::size_t limit = 0;
  bool pairs = false;
  // per interaction
  std::string id;
  std::string model = "open";
  std::string method = "paper";
  // import / render
  std::string path, output;
  int size = 480;
  int views = 2;
};

ink::ContactOptions contact_options(const std::string& method) {
  ink::ContactOptions o;
  if (method == "paper")
    o.method = ink::ContactMethod::Paper;
  else if (method == "tink")
    o.method = ink::ContactMethod::Tink;
  else
    throw InvalidInputError("unknown contact method '" + method + "' (paper or tink)");
  return o;
}

// The right-hand layer of --model and its mirror image for left hands.
struct Layers {
  std::unique_ptr<hand::HandLayer> right, left;
  ink::HandLayers get() const { return {right.get(), left.get()}; }
};

Layers make_layers(const std::string& spec) {
  hand::HandModel m = hand::model_from_spec(spec);
  if (m.side == hand::Side::Left) m = hand::mirror_model(m);
  Layers l;
  l.left = std::make_unique<hand::HandLayer>(hand::mirror_model(m));
  l.right = std::make_unique<hand::HandLayer>(std::move(m));
  return l;
}

json interaction_json(const ink::Interaction& x) {
  json j = {{"id", x.id},
            {"object_id", x.object_id},
            {"category", x.category},
            {"intent", ink::intent_name(x.intent)},
            {"hand_side", x.hand.side == hand::Side::Left ? "left" : "right"},
            {"subject_id", x.subject_id},
            {"provenance", ink::provenance_name(x.provenance.kind)},
            {"source_interaction", x.provenance.source_interaction},
            {"review", ink::review_status_name(x.review.status)}};
  return j;
}

void run_list(const InkArgs& a) {
  if (a.pairs && (!a.category.empty() || !a.intent.empty() || !a.provenance.empty()))
    throw InvalidInputError("--pairs filters by --object only");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
  if (a.pairs) {
    const auto pairs = r.handover_pairs(a.object);
    if (a.json) {
      print_line(json(pairs).dump());
      return;
    }
    for (const auto& p : pairs) print_line(p.giver + " -> " + p.receiver);
    print_line(std::to_string(pairs.size()) + " handover pairs");
    return;
  }
  repo::InteractionQuery q{a.object, a.category, a.intent, a.provenance, a.limit};
  const auto found = r.find_interactions(q);
  if (a.json) {
    json out = json::array();
    for (const auto& x : found) out.push_back(interaction_json(x));
    print_line(out.dump());
    return;
  }
  for (const auto& x : found) {
    std::string line = x.id + "  " + x.category + "/" + x.object_id + "  " + ink::intent_name(x.intent) + "  " +
                       ink::provenance_name(x.provenance.kind);
    if (!x.provenance.source_interaction.empty()) line += " from " + x.provenance.source_interaction;
    print_line(line);
  }
  print_line(std::to_string(found.size()) + " interactions");
}

json region_counts_json(const ink::ContactMap& map) {
  json regions = json::object();
  const auto counts = map.region_counts();
  for (int k = 0; k < hand::kNumRegions; ++k)
    if (counts[std::size_t(k)] > 0) regions[hand::region_name(k)] = counts[std::size_t(k)];
  return regions;
}

void run_contact(const InkArgs& a) {
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  const ink::Interaction x = r.load_interaction(a.id);
  const oak::Object o = r.load_object(x.object_id);
  const Layers layers = make_layers(a.model);
  const ink::ContactMap map = ink::interaction_contact(layers.get(), x, o.mesh, contact_options(a.method));
  r.store_contact(x.id, map, a.method);
  const json regions = region_counts_json(map);
  if (a.json) {
    print_line(json{{"interaction", x.id},
                    {"object_id", x.object_id},
                    {"method", a.method},
                    {"num_points", map.size()},
                    {"num_in_contact", map.num_in_contact()},
                    {"regions", regions},
                    {"stored", true}}
                   .dump());
    return;
  }
  print_line("interaction " + x.id + ": " + std::to_string(map.num_in_contact()) + " of " + std::to_string(map.size()) +
             " object vertices in contact (" + a.method + "), stored");
  for (auto it = regions.begin(); it != regions.end(); ++it)
    print_line("  " + it.key() + ": " + std::to_string(it->get<int>()));
}

void run_import(const InkArgs& a) {
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  const repo::InkImportReport report = repo::import_oakink_shape(r, a.path);
  if (a.json) {
    print_line(json{{"read", report.read},
                    {"added", report.added},
                    {"already_stored", report.already_stored},
                    {"handover_pairs", report.handover_pairs},
                    {"skipped_objects", report.skipped_objects},
                    {"skipped_folders", report.skipped_folders}}
                   .dump());
    return;
  }
  print_line(report.summary());
}

void run_render(const InkArgs& a) {
  require(a.size > 0 && a.views > 0, "--size and --views must be positive");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
  const ink::Interaction x = r.load_interaction(a.id);
  const oak::Object o = r.load_object(x.object_id);
  const Layers layers = make_layers(a.model);
  std::vector<double> contactness;
  std::string from = "stored";
  if (auto stored = r.find_contact(x.id); stored && std::size_t(stored->map.size()) == std::size_t(o.mesh.num_vertices())) {
    contactness = stored->map.contactness;
  } else {
    contactness = ink::interaction_contact(layers.get(), x, o.mesh, contact_options(a.method)).contactness;
    from = "computed";
  }
  const geom::Mesh hand_mesh = ink::hand_mesh(layers.get().get(x.hand.side), x.hand);
  render::Scene scene;
  render::SceneObject& obj = scene.add(o.mesh, render::Coloring::Scalar);
  obj.scalar = contactness;
  obj.colormap = render::Colormap::Contact;
  obj.scalar_min = 0.0;
  obj.scalar_max = 1.0;
  scene.add(hand_mesh, render::Coloring::Uniform).color = render::Color(0.93f, 0.76f, 0.64f);
  const render::Intrinsics K = render::intrinsics_from_fov(a.size, a.size, 40.0);
  const auto cameras = render::orbit_cameras(K, render::bounding_sphere(scene.meshes()), a.views, 25.0);
  render::Image image = render::render_views(scene, cameras);
  image = render::add_caption(image, x.id + " (" + ink::intent_name(x.intent) + ", " + from + " contact)");
  if (const fs::path parent = fs::path(a.output).parent_path(); !parent.empty()) fs::create_directories(parent);
  render::write_png(a.output, image);
  print_line("wrote " + a.output + " (" + std::to_string(image.width) + " x " + std::to_string(image.height) + " px)");
}

void add_ink_commands(CLI::App& app) {
  static InkArgs a;
  auto* ink_cmd = app.add_subcommand(
      "ink", "Ink interactions in the repository store (--repo DIR, default $OAKINK_REPO or ./oakink-repo)");
  ink_cmd->require_subcommand(1);
  auto repo_opt = [](CLI::App* c) { c->add_option("--repo", a.repo, "Repository directory"); };

  auto* list = ink_cmd->add_subcommand("list", "Interactions, filtered by object, category, intent, provenance");
  repo_opt(list);
  list->add_option("--object", a.object, "Object id");
  list->add_option("--category", a.category, "Object category (name or alias)");
  list->add_option("--intent", a.intent, "use, hold, lift-up, hand-out, receive");
  list->add_option("--provenance", a.provenance, "recorded, synthesised, transferred, imported");
  list->add_option("--limit", a.limit, "At most this many (0: all)");
  list->add_flag("--pairs", a.pairs, "List the handover pairs (giver -> receiver) instead, on --object when given");
  list->add_flag("--json", a.json, "JSON output");
  list->callback([] { run_list(a); });

  auto* contact = ink_cmd->add_subcommand("contact", "Compute an interaction's contact on its object, store it, print per-region counts");
  contact->add_option("id", a.id, "Interaction id")->required();
  repo_opt(contact);
  contact->add_option("--model", a.model, "Hand model: open (default), or a MANO pickle / .oakhand file");
  contact->add_option("--method", a.method, "Contact definition: paper (default) or tink");
  contact->add_flag("--json", a.json, "JSON output");
  contact->callback([] { run_contact(a); });

  auto* imp = ink_cmd->add_subcommand("import-oakink-shape",
                                      "Import the released OakInk-Shape layout onto objects already in the repository");
  imp->add_option("path", a.path, "The oakink_shape_v2 folder (or a folder holding it)")->required();
  repo_opt(imp);
  imp->add_flag("--json", a.json, "JSON output");
  imp->callback([] { run_import(a); });

  auto* ren = ink_cmd->add_subcommand("render", "Render the hand on its object, the object coloured by contactness");
  ren->add_option("id", a.id, "Interaction id")->required();
  repo_opt(ren);
  ren->add_option("-o,--output", a.output, "PNG file")->required();
  ren->add_option("--model", a.model, "Hand model (default open)");
  ren->add_option("--method", a.method, "Contact definition when none is stored: paper (default) or tink");
  ren->add_option("--size", a.size, "Pixels per view side (default 480)");
  ren->add_option("--views", a.views, "Orbit views (default 2)");
  ren->callback([] { run_render(a); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(50, add_ink_commands);

}  // namespace oakink::cli
