// `oakink ink ...`: interactions in the repository store: list them (by object, category,
// intent, provenance), compute and store an interaction's contact, import the released
// OakInk-Shape layout onto stored objects, render a hand on its object with the contact;
// synthesise intent-oriented grasps into the store, measure grasp quality over it, and render
// contact heat maps per object of a category.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/ink/heatmap.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/pipeline/synth_batch.hpp"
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
  // synth / metrics / heatmap
  std::vector<std::string> intents, objects, ids;
  int per_object = 4;
  std::uint64_t seed = 0;
  std::string receiver = "right";
  bool no_metrics = false, recompute = false, no_simulation = false, no_progress = false;
  int threads = 0;
  double sdf_pitch_mm = 2;
  int candidates = 4;
  int max_candidates = 12;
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
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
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
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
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

json synth_report_json(const pipeline::SynthBatchReport& r) {
  return json{{"objects", r.objects},
              {"requested", r.requested},
              {"stored", r.stored},
              {"succeeded", r.succeeded},
              {"failed", r.failed},
              {"skipped_existing", r.skipped_existing},
              {"handover_pairs", r.handover_pairs},
              {"synthesised", r.synthesised},
              {"measured_by_synthesis", r.measured_by_synthesis},
              {"synthesis_ms_per_grasp", r.synthesised ? r.synthesis_ms / r.synthesised : 0.0},
              {"prepare_s", r.prepare_seconds},
              {"seconds_s", r.seconds},
              {"ids", r.ids},
              {"failures", r.failures},
              {"skipped_intents", r.skipped_intents},
              {"metrics",
               {{"computed", r.metrics.computed},
                {"skipped", r.metrics.skipped},
                {"seconds_s", r.metrics.seconds}}}};
}

void run_synth(const InkArgs& a) {
  require(a.receiver == "right" || a.receiver == "left", "--receiver must be right or left, not '" + a.receiver + "'");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  pipeline::SynthBatchOptions o;
  o.category = a.category;
  o.object_ids = a.objects;
  o.intents = a.intents;
  o.per_object = a.per_object;
  o.seed = a.seed;
  o.model = a.model;
  o.compute_metrics = !a.no_metrics;
  o.progress = !a.no_progress;
  o.threads = a.threads;
  o.receiver_side = a.receiver == "left" ? hand::Side::Left : hand::Side::Right;
  o.synthesis.sdf_pitch_m = a.sdf_pitch_mm / 1000;
  require(a.candidates >= 1, "--candidates must be at least 1");
  o.synthesis.candidates = a.candidates;
  require(a.max_candidates >= 1, "--max-candidates must be at least 1");
  o.synthesis.max_candidates = a.max_candidates;
  const pipeline::SynthBatchReport report = pipeline::synthesise_into(r, o);
  if (report.objects == 0)
    throw ConsistencyError("category '" + a.category + "' has no objects in " + a.repo +
                           ": nothing to synthesise (add some with `oakink oak build --repo " + a.repo +
                           " --categories " + a.category + "` or `oakink oak add`)");
  if (a.json) {
    print_line(synth_report_json(report).dump());
    return;
  }
  print_line(report.summary());
  if (report.synthesised > 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "synthesis %.1f ms per grasp (%d grasps), object preparation %.1f s",
                  report.synthesis_ms / report.synthesised, report.synthesised, report.prepare_seconds);
    print_line(buf);
  }
  if (!a.no_metrics) print_line("metrics: " + report.metrics.summary());
  for (const auto& f : report.failures) print_line("failed: " + f);
  for (const auto& s : report.skipped_intents) print_line("skipped: " + s);
}

void run_metrics(const InkArgs& a) {
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  pipeline::MetricsBatchOptions o;
  o.ids = a.ids;
  o.recompute = a.recompute;
  o.threads = a.threads;
  o.progress = !a.no_progress;
  o.model = a.model;
  o.metrics.simulate = !a.no_simulation;
  const pipeline::MetricsBatchReport report = pipeline::compute_metrics(r, o);
  if (a.json) {
    print_line(json{{"computed", report.computed},
                    {"skipped", report.skipped},
                    {"objects", report.objects},
                    {"seconds_s", report.seconds},
                    {"preprocess_s", report.preprocess_seconds},
                    {"evaluate_s", report.evaluate_seconds},
                    {"contact_s", report.contact_seconds},
                    {"method", pipeline::metrics_method(o.metrics, o.model)}}
                   .dump());
    return;
  }
  print_line(report.summary());
  if (report.computed > 0) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "%d objects: preprocessing %.1f s, metrics %.1f ms per grasp, contact %.1f ms per grasp",
                  report.objects, report.preprocess_seconds, 1000 * report.evaluate_seconds / report.computed,
                  1000 * report.contact_seconds / report.computed);
    print_line(buf);
  }
}

// A file name for an object id (ids may hold '/').
std::string file_stem(std::string id) {
  for (char& c : id)
    if (c == '/' || c == '\\' || c == ' ') c = '_';
  return id;
}

void run_heatmap(const InkArgs& a) {
  require(a.size > 0 && a.views > 0, "--size and --views must be positive");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
  const oak::Category* category = r.taxonomy().find(a.category);
  if (!category) throw InvalidInputError("unknown category '" + a.category + "'");
  std::vector<oak::Object> records;
  if (!a.object.empty()) {
    auto o = r.find_object(a.object);
    if (!o) throw InvalidInputError("unknown object '" + a.object + "'");
    if (o->category != category->name)
      throw InvalidInputError("object '" + a.object + "' is a " + o->category + ", not a " + category->name);
    records.push_back(std::move(*o));
  } else {
    repo::ObjectQuery q;
    q.category = category->name;
    records = r.find_objects(q);
  }
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
  const bool one_file = fs::path(a.output).extension() == ".png";
  if (!one_file) fs::create_directories(a.output);
  else if (const fs::path parent = fs::path(a.output).parent_path(); !parent.empty()) fs::create_directories(parent);
  std::vector<render::Image> panels;
  int objects_without = 0;
  for (const oak::Object& rec : records) {
    repo::InteractionQuery q;
    q.object_id = rec.id;
    const auto xs = r.find_interactions(q);
    if (xs.empty()) {
      ++objects_without;
      continue;
    }
    const oak::Object o = r.load_object(rec.id);
    std::vector<ink::ContactMap> maps;
    for (const auto& x : xs) {
      auto stored = r.find_contact(x.id);
      if (stored && stored->method == "paper" && stored->map.size() == o.mesh.num_vertices())
        maps.push_back(std::move(stored->map));
      else
        maps.push_back(ink::interaction_contact(layers.get(), x, o.mesh));
    }
    ink::HeatmapRenderOptions ho;
    ho.size_px = a.size;
    ho.views = a.views;
    ho.caption = rec.id + " (" + std::to_string(xs.size()) + " grasps)";
    render::Image panel = ink::render_heatmap(o.mesh, ink::contact_frequency(maps, ink::kTouchContactness), ho);
    if (!one_file) {
      const std::string path = (fs::path(a.output) / (file_stem(rec.id) + ".png")).string();
      render::write_png(path, panel);
      print_line("wrote " + path);
    }
    panels.push_back(std::move(panel));
  }
  if (panels.empty())
    throw InvalidInputError("no interactions on " + (a.object.empty() ? "the " + category->name + " objects" : "object '" + a.object + "'") +
                            " of the repository");
  const int columns = std::min<int>(int(panels.size()), a.views > 1 ? 2 : 4);
  const render::Image all = render::add_caption(
      render::tile(panels, columns),
      category->name + ": contact frequency over the interactions of each object (grey never, dark red always)");
  const std::string path = one_file ? a.output : (fs::path(a.output) / (file_stem(category->name) + ".png")).string();
  render::write_png(path, all);
  print_line("wrote " + path + " (" + std::to_string(panels.size()) + " objects, " + std::to_string(all.width) +
             " x " + std::to_string(all.height) + " px" +
             (objects_without ? ", " + std::to_string(objects_without) + " objects without interactions left out" : "") +
             ")");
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

  auto* syn = ink_cmd->add_subcommand(
      "synth", "Synthesise intent-oriented grasps for the objects of a category and store them with contact and metrics");
  repo_opt(syn);
  syn->add_option("--category", a.category, "Object category (name or alias)")->required();
  syn->add_option("--intent", a.intents, "use, hold, lift-up, hand-out, receive (repeatable; default all five; "
                                         "hand-out and receive are synthesised together as handover pairs)");
  syn->add_option("--per-object", a.per_object, "Grasps (or handover pairs) per object and intent (default 4)")
      ->check(CLI::Range(1, 64));
  syn->add_option("--seed", a.seed, "Seed (ids are synth/<object>/<intent>/<seed>-<k>)");
  syn->add_option("--objects", a.objects, "Only these object ids");
  syn->add_option("--model", a.model, "Hand model (default open)");
  syn->add_option("--receiver", a.receiver, "The receiving hand of a handover: right (default) or left");
  syn->add_option("--threads", a.threads, "Metrics threads (0: all cores)");
  syn->add_option("--candidates", a.candidates,
                  "Starts per grasp, the best kept by the grasp metrics (default 4; 1: the optimiser alone, no simulation)");
  syn->add_option("--max-candidates", a.max_candidates,
                  "Starts per grasp in all while none has passed the filter (default 12; --candidates or fewer: no extra starts)");
  syn->add_option("--sdf-pitch-mm", a.sdf_pitch_mm, "Object SDF grid pitch of the optimiser (default 2; 4 prepares 8x faster)")
      ->check(CLI::Range(0.5, 10.0));
  syn->add_flag("--no-metrics", a.no_metrics, "Do not compute contact and metrics of the new grasps");
  syn->add_flag("--no-progress", a.no_progress, "No progress bar");
  syn->add_flag("--json", a.json, "Print the report as JSON");
  syn->callback([] { run_synth(a); });

  auto* met = ink_cmd->add_subcommand(
      "metrics", "Compute and store the contact and quality metrics of interactions (skips measured ones)");
  repo_opt(met);
  met->add_option("--ids", a.ids, "Only these interaction ids (default: all)");
  met->add_flag("--recompute", a.recompute, "Also interactions that already have metrics");
  met->add_flag("--no-simulation", a.no_simulation, "Skip the simulation (no sim_displacement)");
  met->add_option("--model", a.model, "Hand model (default open)");
  met->add_option("--threads", a.threads, "Threads (0: all cores)");
  met->add_flag("--no-progress", a.no_progress, "No progress bar");
  met->add_flag("--json", a.json, "Print the report as JSON");
  met->callback([] { run_metrics(a); });

  auto* heat = ink_cmd->add_subcommand(
      "heatmap", "Contact frequency over all interactions of each object of a category, rendered per object");
  repo_opt(heat);
  heat->add_option("--category", a.category, "Object category (name or alias)")->required();
  heat->add_option("--object", a.object, "Only this object");
  heat->add_option("-o,--output", a.output,
                   "A .png (one panel per object), or a folder (<object>.png each and <category>.png)")
      ->required();
  heat->add_option("--model", a.model, "Hand model (default open)");
  heat->add_option("--size", a.size, "Pixels per view side (default 480)");
  heat->add_option("--views", a.views, "Orbit views per object (default 2)");
  heat->callback([] { run_heatmap(a); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(50, add_ink_commands);

}  // namespace oakink::cli
