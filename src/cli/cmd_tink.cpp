// `oakink tink ...`: Tink over the repository store (paper Sec. 3.3, issue 6): train a
// category's shape model, show the interpolation path between two objects, transfer one grasp
// or every grasp of a category (resumable batch with the automatic filter), review the
// results (votes per reviewer, pictures of the pending ones) and render a transfer.
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/learn/interpolation.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/pipeline/tink_batch.hpp"
#include "oakink/render/render.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

struct TinkArgs {
  std::string repo = repo::default_repository_dir();
  bool json = false;
  std::string model = "open";
  // train
  std::string category;
  int steps = 2000, width = 128, depth = 6, code = 32, samples = 100000, batch_samples = 1024;
  bool reference_size = false;
  std::uint64_t seed = 0;
  // path / transfer / run
  std::string source, target, id, output;
  int count = 10, resolution = 64, iterations = tink::RefineOptions{}.max_iterations, threads = 2;
  pipeline::FilterOptions filter;  // --max-penetration-cm / --max-displacement-cm
  std::size_t max_pairs = 0;
  std::string mapping = "icp+nn";
  std::vector<std::string> squeeze;  // --squeeze-deg; empty: SelectOptions' default
  double object_term = tink::SelectOptions{}.object_penetration_weight;  // --object-term-weight
  bool store = false;
  // review
  std::string reviewer, comment, pictures;
  std::vector<std::string> accept, reject;
  int required = 0;
  bool pending = false;
  // render
  int size = 320, shapes = 3;
};

void make_parent(const std::string& file) {
  if (const fs::path parent = fs::path(file).parent_path(); !parent.empty()) fs::create_directories(parent);
}

tink::TransferOptions transfer_options(const TinkArgs& a, const repo::Repository& r) {
  require(a.count >= 1, "--count must be at least 1");
  require(a.resolution >= 8, "--resolution must be at least 8");
  require(a.iterations >= 0, "--iterations must be non-negative");
  tink::TransferOptions o;
  o.path.count = a.count;
  o.path.reconstruct.resolution = a.resolution;
  o.path.reconstruct.threads = hardware_threads();  // path shapes decoded at once
  o.path.cache_dir = (fs::path(r.root()) / "cache").string();
  o.mapping.method = tink::parse_mapping_method(a.mapping);
  o.mapping.threads = hardware_threads();  // path steps prepared at once
  o.refine.max_iterations = a.iterations;
  if (!a.squeeze.empty()) o.select.squeeze_deg.clear();
  if (!(a.squeeze.size() == 1 && a.squeeze[0] == "none"))
    for (const std::string& v : a.squeeze) {
      double d = 0;
      try {
        d = std::stod(v);
      } catch (const std::exception&) {
        throw InvalidInputError("--squeeze-deg: '" + v + "' is not a number of degrees");
      }
      require(std::isfinite(d) && d > 0 && d <= 10, "--squeeze-deg: each angle must be in (0, 10] degrees");
      o.select.squeeze_deg.push_back(d);
    }
  require(std::isfinite(a.object_term) && a.object_term >= 0 && a.object_term <= 100,
          "--object-term-weight must be in [0, 100] (0: off)");
  o.select.object_penetration_weight = a.object_term;
  o.select.filter = {a.filter.max_penetration_cm, a.filter.max_sim_displacement_cm};
  return o;
}

std::string fmt_number(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

pipeline::FilterOptions filter_options(const TinkArgs& a) {
  require(std::isfinite(a.filter.max_penetration_cm) && a.filter.max_penetration_cm >= 0,
          "--max-penetration-cm must be a non-negative depth (cm)");
  require(std::isfinite(a.filter.max_sim_displacement_cm) && a.filter.max_sim_displacement_cm >= 0,
          "--max-displacement-cm must be a non-negative distance (cm)");
  return a.filter;
}

void run_train(const TinkArgs& a) {
  require(a.steps >= 1 && a.samples >= 1 && a.batch_samples >= 1, "--steps, --samples and --batch-samples must be positive");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  pipeline::TrainCategoryOptions o;
  o.category = a.category;
  if (a.reference_size) {
    o.decoder = learn::DecoderOptions::reference();
  } else {
    o.decoder.width = a.width;
    o.decoder.depth = a.depth;
    o.decoder.code_size = a.code;
  }
  o.train.steps = a.steps;
  o.train.samples_per_shape = a.batch_samples;
  o.train.seed = a.seed;
  o.samples_per_shape = a.samples;
  const pipeline::TrainCategoryReport rep = pipeline::train_category(r, o);
  if (a.json) {
    print_line(json{{"model", rep.model_path},
                    {"shapes", rep.shapes},
                    {"already_trained", rep.already_trained},
                    {"finished", rep.already_trained || rep.train.steps_done >= o.train.steps},
                    {"steps", rep.train.steps_done},
                    {"resumed_from_step", rep.train.resumed_from_step},
                    {"final_loss", rep.train.final_loss},
                    {"time_s", rep.seconds}}
                   .dump());
    return;
  }
  print_line(rep.summary());
}

void run_path(const TinkArgs& a) {
  require(a.count >= 1 && a.resolution >= 8, "--count must be at least 1 and --resolution at least 8");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  const auto src = r.find_object(a.source), tgt = r.find_object(a.target);
  if (!src) throw ConsistencyError("unknown object '" + a.source + "'");
  if (!tgt) throw ConsistencyError("unknown object '" + a.target + "'");
  if (src->category != tgt->category)
    throw InvalidInputError("objects " + a.source + " (" + src->category + ") and " + a.target + " (" + tgt->category +
                            ") are not of one category");
  const learn::DeepSdf model = pipeline::load_category_model(r, src->category);
  learn::PathOptions po;
  po.count = a.count;
  po.reconstruct.resolution = a.resolution;
  po.reconstruct.threads = hardware_threads();  // path shapes decoded at once
  po.cache_dir = (fs::path(r.root()) / "cache").string();
  const learn::ShapePath path =
      learn::interpolation_path(model, pipeline::latent_code(r, model, a.source), pipeline::latent_code(r, model, a.target), po);
  const std::string dir = a.output.empty() ? "tink-path" : a.output;
  fs::create_directories(dir);
  const oak::Object so = r.load_object(a.source), to = r.load_object(a.target);
  std::vector<const geom::Mesh*> all = {&so.mesh};
  for (const geom::Mesh& m : path.meshes) all.push_back(&m);
  all.push_back(&to.mesh);
  // One camera for every panel, so sizes compare.
  const render::Intrinsics K = render::intrinsics_from_fov(a.size, a.size, 40.0);
  const auto cams = render::orbit_cameras(K, render::bounding_sphere(all), 1, 25.0);
  std::vector<render::Image> panels;
  json files = json::array();
  for (std::size_t i = 0; i < all.size(); ++i) {
    render::Scene scene;
    scene.add(*all[i], render::Coloring::Uniform);
    std::string title = i == 0 ? "source " + a.source : i + 1 == all.size() ? "target " + a.target : "";
    if (title.empty()) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "w=%.2f", path.weights[i - 1]);
      title = buf;
      char name[32];
      std::snprintf(name, sizeof name, "shape_%02zu.ply", i - 1);
      const std::string file = (fs::path(dir) / name).string();
      geom::write_mesh(file, path.meshes[i - 1]);
      files.push_back(file);
    }
    panels.push_back(render::render_views(scene, cams, {}, {title}));
  }
  const std::string sheet = (fs::path(dir) / "path.png").string();
  render::write_png(sheet, render::add_caption(render::tile(panels, std::min<int>(int(panels.size()), 6)),
                                                a.source + " -> " + a.target + " (" + src->category + ")"));
  if (a.json) {
    print_line(json{{"key", path.key}, {"from_cache", path.from_cache}, {"seconds", path.seconds}, {"weights", path.weights},
                    {"meshes", files}, {"contact_sheet", sheet}}
                   .dump());
    return;
  }
  print_line("wrote " + std::to_string(files.size()) + " path shapes and " + sheet + (path.from_cache ? " (path from cache)" : ""));
}

void run_transfer(const TinkArgs& a) {
  auto r = repo::Repository::open(a.repo, a.store ? repo::OpenMode::ReadWrite : repo::OpenMode::ReadOnly);
  const ink::Interaction src = r.load_interaction(a.id);
  const auto tgt = r.find_object(a.target);
  if (!tgt) throw ConsistencyError("unknown object '" + a.target + "'");
  if (tgt->category != src.category)
    throw InvalidInputError("object " + a.target + " is a " + tgt->category + ", interaction " + a.id + " is on a " + src.category);
  if (tgt->id == src.object_id) throw InvalidInputError("the target object is the source's own object " + a.target);
  const std::string new_id = pipeline::tink_interaction_id(src.id, a.target);
  if (a.store && r.contains_interaction(new_id)) throw ConsistencyError("interaction " + new_id + " is already stored");
  const learn::DeepSdf model = pipeline::load_category_model(r, src.category);
  const oak::Object so = r.load_object(src.object_id), to = r.load_object(a.target);
  const auto layers = ink::hand_layers_from_spec(a.model);
  const tink::TransferOptions o = transfer_options(a, r);
  // Stored, the result is measured as tink run measures it, with the same selection.
  std::optional<metrics::GraspEvaluator> evaluator;
  if (a.store) evaluator.emplace(to.mesh, pipeline::repository_metrics_options());
  const tink::TransferResult res = tink::transfer(layers.get(), model, src, so.mesh, pipeline::latent_code(r, model, src.object_id),
                                                  to.mesh, pipeline::latent_code(r, model, a.target), a.target, new_id, o,
                                                  evaluator ? &*evaluator : nullptr);
  json out = {{"id", new_id},
              {"source", src.id},
              {"target_object", a.target},
              {"intent", ink::intent_name(res.interaction.intent)},
              {"mapped_points", res.mapped.size()},
              {"path_from_cache", res.path_from_cache},
              {"path_s", res.path_seconds},
              {"total_s", res.total_seconds},
              {"icp_rms_mm", res.mapping.icp_rms_mm},
              {"refine", res.refine.to_json()},
              {"select", res.interaction.provenance.settings.at("select")},
              {"hand", res.interaction.hand},
              {"stored", a.store}};
  if (a.store) {
    {
      repo::Transaction tx(r);
      tx.add_interaction(res.interaction);
      tx.store_mapped_contact(new_id, {new_id, res.mapped.points, res.mapped.region, res.mapped.contactness, tink::mapping_method_name(o.mapping.method)});
      tx.commit();
    }
    pipeline::MetricsBatchOptions mo;
    mo.ids = {new_id};
    mo.progress = false;
    mo.model = a.model;
    mo.threads = 1;
    pipeline::compute_metrics(r, mo);
    const std::string reason = pipeline::apply_filter(r, new_id, filter_options(a));
    const ink::Interaction stored = r.load_interaction(new_id);
    json metrics = json::object();
    for (const ink::Metric& m : stored.quality->values) metrics[m.name + (m.unit.empty() ? "" : "_" + m.unit)] = m.value;
    out["metrics"] = metrics;
    out["filter"] = reason.empty() ? "passed" : reason;
    out["review"] = ink::review_status_name(stored.review.status);
  }
  if (a.json) {
    print_line(out.dump());
    return;
  }
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: %d contact points mapped, refined in %d iterations (%s), %.1f s", new_id.c_str(),
                res.mapped.size(), res.refine.iterations, res.refine.termination.c_str(), res.total_seconds);
  print_line(buf);
  std::snprintf(buf, sizeof buf, "  contact error %.2f -> %.2f mm, penetration %.2f -> %.2f mm",
                res.refine.contact_error_mm_before, res.refine.contact_error_mm_after, res.refine.penetration_mm_before,
                res.refine.penetration_mm_after);
  print_line(buf);
  if (a.store) print_line("  stored; filter " + out["filter"].get<std::string>() + ", review " + out["review"].get<std::string>());
}

void run_batch(const TinkArgs& a) {
  require(a.threads >= 1, "--threads must be at least 1");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  pipeline::TinkRunOptions o;
  o.category = a.category;
  o.transfer = transfer_options(a, r);
  o.threads = a.threads;
  o.model = a.model;
  o.max_pairs = a.max_pairs;
  o.filter = filter_options(a);
  o.progress = !a.json;
  const pipeline::TinkRunReport rep = pipeline::run_tink(r, o);
  if (a.json) {
    print_line(json{{"pairs_total", rep.pairs_total},
                    {"pairs_done", rep.pairs_done},
                    {"pairs_skipped", rep.pairs_skipped},
                    {"pairs_failed", rep.pairs_failed},
                    {"passed_filter", rep.passed_filter},
                    {"failed_filter", rep.failed_filter},
                    {"metrics_computed", rep.metrics_computed},
                    {"codes_fitted", rep.codes_fitted},
                    {"time_s", rep.seconds},
                    {"mean_pair_s", rep.mean_pair_seconds},
                    {"ids", rep.ids},
                    {"failures", rep.failures}}
                   .dump());
    return;
  }
  print_line(rep.summary());
  for (const std::string& f : rep.failures) print_line("  failed: " + f);
}

void run_review(const TinkArgs& a) {
  const bool voting = !a.accept.empty() || !a.reject.empty();
  if (voting == a.pending) throw InvalidInputError("give either --accept / --reject IDs (with --reviewer) or --pending");
  if (a.pending) {
    auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
    const auto pending = pipeline::pending_transfers(r, a.category);
    const int required = a.required > 0 ? a.required : repo::required_reviewers(r);
    std::optional<ink::OwnedHandLayers> layers;
    if (!a.pictures.empty()) {
      fs::create_directories(a.pictures);
      layers = ink::hand_layers_from_spec(a.model);
    }
    json out = json::array();
    for (const ink::Interaction& x : pending) {
      int accepts = 0;
      for (const repo::ReviewVote& v : r.review_votes(x.id)) accepts += v.accept ? 1 : 0;
      json e = {{"id", x.id}, {"source", x.provenance.source_interaction}, {"object_id", x.object_id},
                {"intent", ink::intent_name(x.intent)}, {"accepts", accepts}, {"required", required}};
      std::string line = x.id + "  " + ink::intent_name(x.intent) + "  " + std::to_string(accepts) + "/" +
                         std::to_string(required) + " accepts";
      if (layers) {
        std::string name = x.id;
        for (char& c : name)
          if (c == '/' || c == '\\' || c == ' ') c = '_';
        const std::string file = (fs::path(a.pictures) / (name + ".png")).string();
        render::write_png(file, pipeline::review_picture(r, layers->get(), x, a.size));
        e["picture"] = file;
        line += "  " + file;
      }
      out.push_back(e);
      if (!a.json) print_line(line);
    }
    if (a.json) print_line(out.dump());
    else print_line(std::to_string(pending.size()) + " transferred interactions pending review");
    return;
  }
  if (!a.accept.empty() && !a.reject.empty()) throw InvalidInputError("give --accept or --reject, not both");
  if (a.reviewer.empty()) throw InvalidInputError("--reviewer NAME is required to vote");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  const bool accept = !a.accept.empty();
  json out = json::array();
  for (const std::string& id : accept ? a.accept : a.reject) {
    const repo::VoteResult v = repo::cast_vote(r, id, a.reviewer, accept, a.comment, a.required);
    out.push_back({{"id", v.id}, {"status", ink::review_status_name(v.status)}, {"accepts", v.accepts},
                   {"rejects", v.rejects}, {"required", v.required}});
    if (!a.json)
      print_line(v.id + ": " + (accept ? "accepted" : "rejected") + " by " + a.reviewer + "; " + std::to_string(v.accepts) +
                 "/" + std::to_string(v.required) + " accepts, " + std::to_string(v.rejects) + " rejects -> " +
                 ink::review_status_name(v.status));
  }
  if (a.json) print_line(out.dump());
}

void run_render(const TinkArgs& a) {
  require(a.size >= 16 && a.shapes >= 1, "--size must be at least 16 and --shapes at least 1");
  auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadWrite);
  const ink::Interaction x = r.load_interaction(a.id);
  const auto layers = ink::hand_layers_from_spec(a.model);
  const render::Image image = pipeline::transfer_picture(r, layers.get(), x, a.size, a.shapes);
  make_parent(a.output);
  render::write_png(a.output, image);
  print_line("wrote " + a.output + " (" + std::to_string(image.width) + " x " + std::to_string(image.height) + " px)");
}

void add_tink_commands(CLI::App& app) {
  static TinkArgs a;
  auto* tink = app.add_subcommand(
      "tink", "Tink: transfer grasps to the other objects of a category (--repo DIR, default $OAKINK_REPO or ./oakink-repo)");
  tink->require_subcommand(1);
  auto repo_opt = [](CLI::App* c) { c->add_option("--repo", a.repo, "Repository directory"); };
  auto path_opts = [](CLI::App* c) {
    c->add_option("--count", a.count, "Intermediate shapes of the path (default 10)");
    c->add_option("--resolution", a.resolution, "Grid nodes per axis of each decoded shape (default 64)");
  };
  auto transfer_opts = [&](CLI::App* c) {
    path_opts(c);
    c->add_option("--mapping", a.mapping, "Contact mapping: icp+nn (paper, default) or nn (released code)");
    c->add_option("--iterations", a.iterations, "Pose refinement iterations at most (default " + std::to_string(tink::RefineOptions{}.max_iterations) + ")");
    c->add_option("--model", a.model, "Hand model: open (default), or a MANO pickle / .oakhand file");
    c->add_option("--squeeze-deg", a.squeeze,
                  "A transfer failing the filter is measured again with its fingers closed by each angle in turn "
                  "(degrees, comma separated; default 1,2; none: off) and the best kept")
        ->delimiter(',');
    c->add_option("--object-term-weight", a.object_term,
                  "A transfer deeper than " + fmt_number(tink::SelectOptions{}.object_term_deeper_cm) +
                      " cm, with more than " + fmt_number(tink::SelectOptions{}.object_term_above_cm3) +
                      " cm^3 of intersection, or failing the filter, is refined again from the source grasp "
                      "with the object-in-hand term at this weight and the penetration weighted " +
                      fmt_number(tink::SelectOptions{}.object_term_penetration_scale) +
                      "x, and the better kept (default " + fmt_number(a.object_term) + "; 0: off)");
    c->add_option("--max-penetration-cm", a.filter.max_penetration_cm,
                  "Filter: reject deeper penetration (cm, default " + fmt_number(a.filter.max_penetration_cm) + ")");
    c->add_option("--max-displacement-cm", a.filter.max_sim_displacement_cm,
                  "Filter: reject a larger simulation displacement (cm, default " +
                      fmt_number(a.filter.max_sim_displacement_cm) + ")");
  };

  auto* train = tink->add_subcommand("train", "Train (or resume) the category's DeepSDF shape model on all its objects");
  repo_opt(train);
  train->add_option("--category", a.category, "Object category")->required();
  train->add_option("--steps", a.steps, "Optimiser steps (default 2000)");
  train->add_option("--width", a.width, "Units per hidden layer (default 128)");
  train->add_option("--depth", a.depth, "Hidden layers (default 6)");
  train->add_option("--code", a.code, "Latent code size (default 32)");
  train->add_flag("--reference-size", a.reference_size, "DeepSDF's reference network (8 x 512, code 256)");
  train->add_option("--samples", a.samples, "SDF samples per object (default 100000)");
  train->add_option("--batch-samples", a.batch_samples, "Samples of each shape per step (default 1024)");
  train->add_option("--seed", a.seed, "Seed (default 0)");
  train->add_flag("--json", a.json, "JSON output");
  train->callback([] { run_train(a); });

  auto* path = tink->add_subcommand("path", "Decode the interpolation path between two objects: PLY meshes and a contact sheet");
  path->add_option("source", a.source, "Source object id")->required();
  path->add_option("target", a.target, "Target object id")->required();
  repo_opt(path);
  path->add_option("-o,--output", a.output, "Output folder (default ./tink-path)");
  path_opts(path);
  path->add_option("--size", a.size, "Pixels per panel (default 320)");
  path->add_flag("--json", a.json, "JSON output");
  path->callback([] { run_path(a); });

  auto* tr = tink->add_subcommand("transfer", "Transfer one interaction to a target object of its category");
  tr->add_option("id", a.id, "Source interaction id")->required();
  tr->add_option("target", a.target, "Target object id")->required();
  repo_opt(tr);
  transfer_opts(tr);
  tr->add_flag("--store", a.store, "Store the result (with mapped contact, metrics and the filter's verdict)");
  tr->add_flag("--json", a.json, "JSON output");
  tr->callback([] { run_transfer(a); });

  auto* run = tink->add_subcommand("run", "Transfer every source grasp of a category to every other object (resumable)");
  repo_opt(run);
  run->add_option("--category", a.category, "Object category")->required();
  run->add_option("--threads", a.threads, "Pairs in parallel (default 2)");
  run->add_option("--max-pairs", a.max_pairs, "Transfer at most this many new pairs (default 0: all)");
  transfer_opts(run);
  run->add_flag("--json", a.json, "JSON output (no progress bar)");
  run->callback([] { run_batch(a); });

  auto* review = tink->add_subcommand(
      "review", "Vote on transferred grasps (--accept / --reject IDs) or list the pending ones (--pending)");
  repo_opt(review);
  review->add_option("--reviewer", a.reviewer, "Your name (required to vote)");
  review->add_option("--accept", a.accept, "Interaction ids to accept");
  review->add_option("--reject", a.reject, "Interaction ids to reject");
  review->add_option("--comment", a.comment, "Comment stored with the votes");
  review->add_option("--required", a.required,
                     "Accepting reviewers needed (default: repository info review.required, else 5)");
  review->add_flag("--pending", a.pending, "List the transferred grasps pending review");
  review->add_option("--category", a.category, "With --pending: only this category");
  review->add_option("--pictures", a.pictures, "With --pending: write source | target pictures to this folder");
  review->add_option("--size", a.size, "Pixels per picture panel (default 320)");
  review->add_option("--model", a.model, "Hand model (default open)");
  review->add_flag("--json", a.json, "JSON output");
  review->callback([] { run_review(a); });

  auto* ren = tink->add_subcommand("render", "Picture of a transfer: source grasp | path shapes with mapped contact | target grasp");
  ren->add_option("id", a.id, "Transferred interaction id")->required();
  repo_opt(ren);
  ren->add_option("-o,--output", a.output, "PNG file")->required();
  ren->add_option("--size", a.size, "Pixels per panel (default 320)");
  ren->add_option("--shapes", a.shapes, "Path shapes shown (default 3)");
  ren->add_option("--model", a.model, "Hand model (default open)");
  ren->callback([] { run_render(a); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(60, add_tink_commands);

}  // namespace oakink::cli
