// `oakink gen ...`: the grasp generation networks (GraspGen / IntGen / HoverGen, docs/gen.md).
// `gen train` trains CoarseNet and RefineNet on a category's grasps in a repository (source
// and transferred, rejected ones left out; HoverGen: its handover pairs), resumable from its
// checkpoint, and writes a model folder (gen/model_dir.hpp); `gen sample` samples grasps of
// any mesh with such a model (HoverGen: receivers for a giver's hand) and measures them as
// `oakink metrics grasp` does.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/md5.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/gen/model_dir.hpp"
#include "oakink/gen/sample.hpp"
#include "oakink/gen/trainer.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/watertight.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/ink/handover.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/ink/synthesis.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/pipeline/gen_data.hpp"
#include "oakink/pipeline/gen_eval.hpp"
#include "oakink/pipeline/gen_fit.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/render/render.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

struct GenArgs {
  std::string repo = repo::default_repository_dir();
  std::string category, variant = "graspgen", checkpoint, out, model = "open", bps;
  int epochs = gen::TrainerOptions{}.epochs, batch = gen::TrainerOptions{}.batch_size, threads = 1, kl_warmup = 0;
  int points = gen::DatasetOptions{}.num_points;
  std::vector<double> augment_deg{gen::TrainerOptions{}.augment_coarse_deg, gen::TrainerOptions{}.augment_refine_deg};
  bool no_transferred = false, coarse_only = false, refine_only = false, json = false, keep_best = false;
  bool augment_given = false;  // --augment-deg on the command line (else the task's default)
  std::vector<double> perturb;  // RefineNet's training perturbation (m, rad, rad); empty: OGG's
  double refine_from_coarse = 0;  // TrainerOptions::refine_from_coarse
  bool reference_init = false;  // RefineNet's heads as PyTorch initialises them (else zero: zero_init_refine_heads)
};

GenArgs args;

std::string model_stem(const std::string& category, const std::string& variant) {
  return (category.empty() ? std::string("all") : category) + "-" + variant;
}
std::string default_model_dir(const std::string& repo, const std::string& category, const std::string& variant) {
  return (fs::path(repo) / "models" / "gen" / model_stem(category, variant)).string();
}

void run_train(const GenArgs& a) {
  require(a.epochs >= 1, "--epochs must be at least 1");
  require(a.batch >= 2, "--batch must be at least 2 (BatchNorm needs two samples)");
  require(a.threads >= 1, "--threads must be at least 1");
  require(a.points >= 1, "--points must be at least 1");
  require(!(a.coarse_only && a.refine_only), "--coarse-only and --refine-only exclude each other");
  const gen::Variant variant = gen::parse_variant(a.variant);
  const auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
  pipeline::GenDataOptions d;
  d.category = a.category;
  d.transferred = !a.no_transferred;
  const hand::HandModel model = hand::model_from_spec(a.model);
  const hand::HandLayer layer(model);
  const pipeline::GenDataInputs in = variant == gen::Variant::HoverGen
                                         ? pipeline::handover_dataset_inputs(r, ink::HandLayers{&layer, nullptr}, d)
                                         : pipeline::gen_dataset_inputs(r, d);
  gen::DatasetOptions dopt;
  dopt.num_points = a.points;
  if (!a.bps.empty()) dopt.basis = gen::load_bps_basis(a.bps);  // e.g. the reference bps.npz
  const gen::GraspDataset ds = gen::build_grasp_dataset(in.objects, in.grasps, model, dopt);
  const int train = ds.split_summary(gen::Split::Train).grasps;
  if (train < a.batch)
    throw InvalidInputError("--batch " + std::to_string(a.batch) + " is more than the " + std::to_string(train) +
                            " grasps of the train split (" + ds.summary() + "): use --batch " +
                            std::to_string(std::max(2, train)) + " or less");
  if (!a.json) {
    print_line("data: " + in.summary());
    print_line("split: " + ds.summary());
  }

  gen::TrainerOptions o = variant == gen::Variant::HoverGen ? gen::TrainerOptions::hovergen() : gen::TrainerOptions{};
  o.variant = variant;
  if (variant == gen::Variant::IntGen) o.num_intents = gen::kNumIntents;
  o.epochs = a.epochs;
  o.batch_size = a.batch;
  o.threads = a.threads;
  require(a.augment_deg.size() == 2 && a.augment_deg[0] >= 0 && a.augment_deg[1] >= 0,
          "--augment-deg takes two angles >= 0 (CoarseNet's, RefineNet's), e.g. 60,20 or 0,0");
  if (a.augment_given) {
    o.augment_coarse_deg = a.augment_deg[0];
    o.augment_refine_deg = a.augment_deg[1];
  }
  if (!a.perturb.empty()) {
    require(a.perturb.size() == 3 && a.perturb[0] >= 0 && a.perturb[1] >= 0 && a.perturb[2] >= 0,
            "--perturb takes three standard deviations >= 0: translation (m), root and finger axis-angle (rad)");
    o.perturbation = {a.perturb[0], a.perturb[1], a.perturb[2]};
  }
  require(a.refine_from_coarse >= 0 && a.refine_from_coarse <= 1, "--refine-from-coarse takes a fraction in [0, 1]");
  o.refine_from_coarse = a.refine_from_coarse;
  o.zero_init_refine_heads = !a.reference_init;
  require(a.kl_warmup >= 0, "--kl-warmup-epochs must be 0 or more");
  o.kl_warmup_epochs = a.kl_warmup;
  o.train_coarse = !a.refine_only;
  o.train_refine = !a.coarse_only;
  o.checkpoint_path = a.checkpoint.empty()
                          ? (fs::path(a.repo) / "models" / "gen" / (model_stem(a.category, a.variant) + ".ckpt")).string()
                          : a.checkpoint;
  fs::create_directories(fs::path(o.checkpoint_path).parent_path());
  const bool resuming = fs::exists(o.checkpoint_path);
  if (!a.json) {
    o.on_progress = [](const std::string& line) { print_line("  " + line); };
    print_line(std::string(resuming ? "resuming from " : "checkpoint: ") + o.checkpoint_path);
  }
  gen::Trainer trainer(ds, model, o);
  const std::string model_dir = a.out.empty() ? default_model_dir(a.repo, a.category, a.variant) : a.out;
  auto describe = [&] {
    gen::ModelInfo info = trainer.model_info();
    info.category = a.category;
    info.repository = fs::absolute(a.repo).lexically_normal().string();
    return info;
  };
  // --keep-best: the model folder holds the epoch with the lowest validation loss (coarse +
  // refine totals) as GrabNet keeps its best snapshot; a resumed run starts from the folder's.
  double best = std::numeric_limits<double>::infinity();
  int best_epoch = 0;
  if (a.keep_best && resuming && fs::exists(fs::path(model_dir) / "model.json")) {
    const gen::ModelInfo prev = gen::read_model_info(model_dir);
    if (prev.has_val && prev.trainer_signature == trainer.signature()) {
      best = prev.coarse_val.total + prev.refine_val.total;
      best_epoch = prev.epochs;
    }
  }
  auto on_epoch = [&](const gen::EpochReport& e) {
    if (!a.keep_best || !e.has_val) return true;
    const double v = e.coarse_val.total + e.refine_val.total;
    if (v < best) {
      best = v;
      best_epoch = e.epoch;
      trainer.save_model(model_dir, describe());
    }
    return true;
  };
  const gen::TrainReport rep = trainer.train(on_epoch);
  const bool diverged = rep.termination.rfind("diverged", 0) == 0;
  const bool best_written = a.keep_best && best_epoch > 0;
  if (!diverged && !best_written) trainer.save_model(model_dir, describe());
  if (a.json) {
    json epochs = json::array();
    for (const auto& e : rep.history)
      epochs.push_back({{"epoch", e.epoch},
                        {"steps", e.steps},
                        {"coarse_train_total", e.coarse_train.total},
                        {"refine_train_total", e.refine_train.total},
                        {"coarse_val_total", e.has_val ? json(e.coarse_val.total) : json(nullptr)},
                        {"refine_val_total", e.has_val ? json(e.refine_val.total) : json(nullptr)},
                        {"seconds", e.seconds}});
    print_line(json{{"category", a.category},
                    {"variant", a.variant},
                    {"grasps", in.grasps.size()},
                    {"source_grasps", in.source},
                    {"transferred_grasps", in.transferred},
                    {"objects", in.objects.size()},
                    {"train_grasps", rep.train_grasps},
                    {"val_grasps", rep.val_grasps},
                    {"train_digest", rep.train_digest},
                    {"val_digest", rep.val_digest},
                    {"epochs_done", rep.epochs_done},
                    {"resumed_from_epoch", rep.resumed_from_epoch},
                    {"steps_done", rep.steps_done},
                    {"termination", rep.termination},
                    {"checkpoint", o.checkpoint_path},
                    {"model_dir", diverged && !best_written ? json(nullptr) : json(model_dir)},
                    {"model_epoch", best_written ? best_epoch : rep.epochs_done},
                    {"time_s", rep.seconds},
                    {"history", epochs}}
                   .dump());
  } else {
    print_line(rep.summary());
    print_line(best_written ? "model: " + model_dir + " (the best validation epoch, " + std::to_string(best_epoch) + ")"
               : diverged     ? "no model written (the run diverged; rerun from the checkpoint with other options)"
                              : "model: " + model_dir);
  }
}

// ----------------------------------------------------------------------------------- gen sample

struct SampleArgs {
  std::string model_dir, object, intent, out, render, hand = "open", side = "right", giver;
  std::string repo, object_id;  // the object from a repository (and --store: the grasps into it)
  bool store = false;
  int fit_iters = 0;            // test-time fit (repository objects: they carry the Oak parts)
  int count = 8, refine_iters = -1, points = gen::SampleOptions{}.num_points, threads = 1;
  std::uint64_t seed = 0;
  std::vector<double> gravity{0, 9.8, 0};
  bool json = false, no_sim = false, no_metrics = false, numpy_z = false;
};

SampleArgs sample_args;

std::vector<double> to_vector(const Eigen::Ref<const Eigen::VectorXd>& v) { return {v.data(), v.data() + v.size()}; }

std::string object_name_of(const std::string& path) { return fs::path(path).stem().string(); }

void run_sample(const SampleArgs& a) {
  require(a.count >= 1, "-n must be at least 1");
  require(a.refine_iters >= -1, "--refine-iters must be 0 or more");
  require(a.threads >= 1, "--threads must be at least 1");
  if (a.object.empty() == a.object_id.empty())
    throw InvalidInputError("give the object either as a mesh (--object MESH) or as a repository object (--object-id ID)");
  if (!a.object.empty() && !fs::exists(a.object)) throw IOError("--object: " + a.object + " does not exist");
  if (a.store && a.object_id.empty())
    throw InvalidInputError("--store needs the repository object the grasps are on (--object-id ID, --repo R)");
  const hand::HandModel hand_model = hand::model_from_spec(a.hand);
  const gen::GenModel model = gen::load_model(a.model_dir, hand_model, std::nullopt, a.threads);
  const hand::HandLayer layer(hand_model);
  gen::SampleOptions so;
  so.count = a.count;
  so.seed = a.seed;
  so.num_points = a.points;
  so.refine_iterations = a.refine_iters;
  so.numpy_z = a.numpy_z;
  if (a.side != "right" && a.side != "left") throw InvalidInputError("--side must be right or left, not '" + a.side + "'");
  so.side = a.side == "left" ? hand::Side::Left : hand::Side::Right;
  if (!a.intent.empty()) {
    const ink::Intent intent = ink::parse_intent(a.intent);
    if (model.info.variant != gen::Variant::IntGen)
      throw InvalidInputError("--intent: the model in " + a.model_dir + " is " + gen::variant_name(model.info.variant) +
                              ", which takes no intent (train one with --variant intgen)");
    so.intent = pipeline::gen_intent_index(intent);
    if (so.intent < 0)
      throw InvalidInputError("--intent receive: receivers come from a HoverGen model (gen sample --giver P.json)");
  } else if (model.info.variant == gen::Variant::IntGen) {
    throw InvalidInputError("--intent is required: the model is IntGen (use, hold, lift-up or hand-out)");
  }
  std::optional<geom::Mesh> giver_mesh;
  if (model.info.variant == gen::Variant::HoverGen) {
    if (a.giver.empty())
      throw InvalidInputError("--giver is required: the model is HoverGen, which samples the receiver for a giver's "
                              "hand (a JSON file as `oakink hand forward --params` reads, right hand, the mesh's frame)");
    const std::vector<hand::HandParams> g = hand::read_hand_params(hand_model, a.giver);
    if (g.size() != 1)
      throw InvalidInputError("--giver: " + a.giver + " holds " + std::to_string(g.size()) + " hands; give one");
    so.giver = gen::GiverHand{g[0].pose, g[0].shape, g[0].tsl};
    hand::HandOutput out = layer.make_output();
    layer.forward(g[0].pose, g[0].shape, g[0].tsl, out);
    giver_mesh = geom::Mesh{};
    giver_mesh->V = out.verts;
    giver_mesh->F = hand_model.faces;
  } else if (!a.giver.empty()) {
    throw InvalidInputError("--giver: the model in " + a.model_dir + " is " + gen::variant_name(model.info.variant) +
                            "; a giver's hand is HoverGen's input (train one with --task hovergen)");
  }

  std::optional<repo::Repository> store;
  std::string category;
  geom::Mesh object;
  oak::Object labelled;  // the repository object (parts for the fit)
  require(a.fit_iters >= 0, "--fit-iters must be 0 (no fit) or more");
  if (!a.object_id.empty()) {
    const std::string dir = a.repo.empty() ? repo::default_repository_dir() : a.repo;
    store.emplace(repo::Repository::open(dir, a.store ? repo::OpenMode::ReadWrite : repo::OpenMode::ReadOnly));
    labelled = store->load_object(a.object_id);
    object = labelled.mesh;
    category = labelled.category;
  } else {
    geom::ReadOptions ro;
    ro.weld = true;  // scans split vertices at texture seams
    object = geom::read_mesh(a.object, ro);
    if (a.fit_iters > 0) {
      // A mesh without Oak parts: the whole (closed) object is the part to hold, so the fit
      // aims every hand region at its surface. Scans are closed first, as the metrics do.
      const geom::TopologyReport topology = geom::check_topology(object);
      labelled.id = object_name_of(a.object);
      labelled.mesh = topology.watertight && topology.oriented ? object : geom::make_watertight(object);
      labelled.mesh.labels.assign(std::size_t(labelled.mesh.num_vertices()), 0);
      oak::Part whole{"whole object", {}, {"held_by_hand"}, labelled.mesh.num_vertices()};
      for (int v = 0; v < labelled.mesh.num_vertices(); ++v) whole.vertices.push_back(v);
      labelled.parts = {whole};
    }
  }
  const std::string object_name = a.object_id.empty() ? fs::path(a.object).filename().string() : a.object_id;
  gen::SampleResult r = gen::sample_grasps(model, layer, object, so);
  if (!a.json) print_line(r.summary());
  if (a.fit_iters > 0) {
    // The test-time fit (pipeline/gen_fit.hpp, docs/gen.md section 16).
    ink::SynthesisOptions fo;
    fo.iterations = a.fit_iters;
    fo.candidates = 1;
    const hand::HandModel side_model = so.side == hand::Side::Left ? hand::mirror_model(hand_model) : hand_model;
    const hand::HandLayer side_layer(side_model);
    const ink::GraspSynthesizer fitter(side_layer, labelled, fo);
    std::vector<ink::HandParams> start;
    for (const gen::GeneratedGrasp& g : r.grasps) start.push_back(pipeline::generated_hand(g, so.side));
    const std::vector<ink::HandParams> refined =
        pipeline::fit_generated(fitter, pipeline::generated_intent(model.info.variant, so.intent), start,
                                giver_mesh ? &*giver_mesh : nullptr);
    hand::HandOutput fitted = side_layer.make_output();
    for (std::size_t i = 0; i < r.grasps.size(); ++i) {
      gen::GeneratedGrasp& g = r.grasps[i];
      const ink::HandParams& f = refined[i];
      g.pose = f.pose;
      g.shape.head(std::min<Eigen::Index>(10, g.shape.size())) = f.shape.head(std::min<Eigen::Index>(10, g.shape.size()));
      g.tsl = f.tsl;
      side_layer.forward(g.pose, g.shape, g.tsl, fitted);
      g.verts = fitted.verts;
    }
    if (!a.json) print_line("fitted " + std::to_string(r.grasps.size()) + " grasps (up to " + std::to_string(a.fit_iters) +
                            " iterations each)");
  }

  // Left hands are posed by the mirrored model (faces flipped), as the repository poses them.
  const geom::MatX3i faces = so.side == hand::Side::Left ? hand::mirror_model(hand_model).faces : hand_model.faces;
  std::vector<geom::Mesh> hands(r.grasps.size());
  for (std::size_t i = 0; i < r.grasps.size(); ++i) {
    hands[i].V = r.grasps[i].verts;
    hands[i].F = faces;
  }
  std::vector<metrics::GraspMetrics> m;
  if (!a.no_metrics) {
    // A repository object is measured as the repository measures its grasps (z up); a mesh
    // file as `metrics grasp` measures it (--gravity).
    metrics::MetricsOptions mo = store ? pipeline::repository_metrics_options() : metrics::MetricsOptions{};
    mo.simulate = !a.no_sim;
    if (!store) {
      if (a.gravity.size() != 3) throw InvalidInputError("--gravity needs three values (m/s^2), e.g. 0,0,-9.8");
      mo.simulation.gravity = geom::Vec3(a.gravity[0], a.gravity[1], a.gravity[2]);
    }
    const metrics::GraspEvaluator evaluator(object, mo);
    m = evaluator.evaluate(hands, 0);
    if (!a.json) print_line(metrics::summarize(m).summary());
  }
  // HoverGen: each receiver against the giver (ink::check_hands_apart, 5 mm clearance).
  std::vector<ink::HandoverCheck> apart;
  if (giver_mesh) {
    int clear = 0;
    for (const geom::Mesh& h : hands) {
      apart.push_back(ink::check_hands_apart(*giver_mesh, h));
      clear += !apart.back().hands_touch;
    }
    if (!a.json) print_line(std::to_string(clear) + " of " + std::to_string(hands.size()) + " receivers keep clear of the giver");
  }

  json list = json::array();
  for (std::size_t i = 0; i < r.grasps.size(); ++i) {
    const gen::GeneratedGrasp& g = r.grasps[i];
    json e{{"index", i},
           {"pose", to_vector(Eigen::Map<const Eigen::VectorXd>(g.pose.data(), 48))},
           {"shape", to_vector(g.shape)},
           {"tsl", to_vector(g.tsl)},
           {"flat_hand_mean", true},
           {"side", a.side},
           {"provenance", {{"kind", "generated"}, {"model", fs::absolute(a.model_dir).lexically_normal().string()},
                           {"task", gen::variant_name(model.info.variant)}, {"seed", a.seed}, {"sample", i},
                           {"intent", a.intent.empty() ? json(nullptr) : json(a.intent)},
                           {"fit_iterations", a.fit_iters}}}};
    if (!m.empty()) {
      e["metrics"] = grasp_metrics_json(m[i], !a.no_sim);
    }
    if (!apart.empty())
      e["handover"] = {{"hands_touch", apart[i].hands_touch},
                       {"interpenetrating", apart[i].interpenetrating},
                       {"min_distance_to_giver_mm", apart[i].min_distance_m * 1e3}};
    list.push_back(std::move(e));
  }
  if (a.store) {
    // Provenance generated: the model folder (and the md5 of its model.json, which names the
    // weights' training run), task, seed, sample index; ids from those, so a rerun adds nothing.
    std::ifstream model_json(fs::path(a.model_dir) / "model.json", std::ios::binary);
    const std::string model_md5 = md5_hex(std::string(std::istreambuf_iterator<char>(model_json), {}));
    const ink::Intent intent = pipeline::generated_intent(model.info.variant, so.intent);
    int added = 0, existing = 0;
    repo::Transaction t(*store);
    for (std::size_t i = 0; i < r.grasps.size(); ++i) {
      const gen::GeneratedGrasp& g = r.grasps[i];
      ink::Interaction x;
      x.id = "gen/" + a.object_id + "/" + model_md5.substr(0, 10) + "/" + std::to_string(a.seed) + "-" + std::to_string(i);
      if (store->find_interaction(x.id)) {
        ++existing;
        continue;
      }
      x.category = category;
      x.object_id = a.object_id;
      x.intent = intent;
      x.hand = pipeline::generated_hand(g, so.side);
      x.provenance.kind = ink::ProvenanceKind::Generated;
      x.provenance.settings = list[i]["provenance"];
      x.provenance.settings.erase("kind");
      x.provenance.settings["model_json_md5"] = model_md5;
      if (!m.empty()) {
        x.quality = pipeline::to_quality(m[i]);
        x.quality->computed_at = repo::utc_now();
        x.quality->method = pipeline::metrics_method(pipeline::repository_metrics_options(), hand_model.name);
      }
      t.add_interaction(x);
      list[i]["id"] = x.id;
      ++added;
    }
    t.commit();
    if (!a.json)
      print_line("stored " + std::to_string(added) + " generated grasps in the repository" +
                 (existing ? " (" + std::to_string(existing) + " were there already)" : std::string()));
  }
  if (!a.out.empty()) {
    fs::create_directories(a.out);
    std::ofstream(fs::path(a.out) / "grasps.json") << list.dump(2) << "\n";
    for (std::size_t i = 0; i < hands.size(); ++i)
      geom::write_mesh((fs::path(a.out) / ("hand_" + std::to_string(i) + ".ply")).string(), hands[i]);
    if (!a.json) print_line("wrote " + (fs::path(a.out) / "grasps.json").string() + " and " + std::to_string(hands.size()) +
                            " hand meshes (PLY, m, the object's frame)");
  }
  if (!a.render.empty()) {
    std::vector<render::Image> tiles;
    for (std::size_t i = 0; i < hands.size(); ++i) {
      std::string caption = "#" + std::to_string(i);
      if (!m.empty()) {
        std::ostringstream c;
        c.precision(2);
        c << std::fixed << "#" << i << " pen " << m[i].penetration_depth_cm << " cm";
        if (std::isfinite(m[i].sim_displacement_cm)) c << "\nsim " << m[i].sim_displacement_cm << " cm";
        caption = c.str();
      }
      tiles.push_back(giver_mesh ? render::handover_two_views(object, &*giver_mesh, &hands[i], 256, caption)
                                 : render::hand_object_two_views(object, &hands[i], 256, caption));
    }
    render::Image grid = render::tile(tiles, std::min<int>(4, int(tiles.size())), render::Color(1, 1, 1), 4);
    grid = render::add_caption(grid, object_name + ": " + std::to_string(hands.size()) +
                                         " grasps of " + gen::variant_name(model.info.variant) +
                                         (a.intent.empty() ? std::string() : " (" + a.intent + ")") + ", seed " +
                                         std::to_string(a.seed));
    render::write_png(a.render, grid);
    if (!a.json) print_line("picture: " + a.render);
  }
  if (a.json) print_line(list.dump(2));
}

// ----------------------------------------------------------------------------------- gen import

struct ImportArgs {
  std::string coarse, refine, bps, hand = "open", task = "graspgen", convention = "grabnet", out;
  int intents = 2, iterations = 3;
  bool json = false;
};

ImportArgs import_args;

void run_import(const ImportArgs& a) {
  gen::ImportOptions o;
  o.coarse_path = a.coarse;
  o.refine_path = a.refine;
  o.bps_path = a.bps;
  o.variant = gen::parse_variant(a.task);
  o.num_intents = a.intents;
  o.refine_iterations = a.iterations;
  if (a.convention == "grabnet") o.convention = gen::TranslConvention::GrabNet;
  else if (a.convention == "oakink") o.convention = gen::TranslConvention::OakInk;
  else throw InvalidInputError("--convention must be grabnet (translation after skinning) or oakink (joint 9), not '" +
                               a.convention + "'");
  const hand::HandModel hand_model = hand::model_from_spec(a.hand);
  const gen::ModelInfo info = gen::import_model(a.out, hand_model, o);
  if (a.json)
    print_line(json{{"model_dir", a.out}, {"task", gen::variant_name(info.variant)}, {"hand_model", info.hand_model},
                    {"hand_vertices", info.hand_vertices}, {"convention", gen::convention_name(info.convention)}}
                   .dump());
  else
    print_line("model: " + a.out + " (" + info.summary() + ", imported from " + info.imported_coarse + " and " +
               info.imported_refine + (a.bps.empty() ? std::string(", oakink's own BPS basis") : ", basis " + a.bps) + ")");
}

// ------------------------------------------------------------------------------------- gen eval

struct EvalArgs {
  std::string model_dir, repo = repo::default_repository_dir(), split = "test", out, hand = "open";
  std::vector<std::string> intents;
  int samples = 5, threads = 1, pictures = 6, fit_iters = 0;
  std::uint64_t seed = 0;
  bool no_sim = false, json = false;
};

EvalArgs eval_args;

void run_eval(const EvalArgs& a) {
  require(a.samples >= 1, "--samples-per-object must be at least 1");
  require(a.threads >= 1, "--threads must be at least 1");
  pipeline::GenEvalOptions o;
  if (a.split == "test") o.splits = {gen::Split::Test};
  else if (a.split == "val") o.splits = {gen::Split::Val};
  else if (a.split == "train") o.splits = {gen::Split::Train};
  else if (a.split == "held-out") o.splits = {gen::Split::Val, gen::Split::Test};
  else throw InvalidInputError("--split must be test, val, held-out (val and test) or train, not '" + a.split + "'");
  o.samples_per_object = a.samples;
  o.seed = a.seed;
  o.simulate = !a.no_sim;
  o.picture_objects = a.out.empty() ? 0 : a.pictures;
  require(a.fit_iters >= 0, "--fit-iters must be 0 (no fit) or more");
  o.fit_iterations = a.fit_iters;
  o.progress = !a.json;
  for (const std::string& i : a.intents) {
    const int k = pipeline::gen_intent_index(ink::parse_intent(i));
    if (k < 0) throw InvalidInputError("--intent receive: a HoverGen model's evaluation samples receivers (no --intent)");
    o.intents.push_back(k);
  }
  const hand::HandModel hand_model = hand::model_from_spec(a.hand);
  const gen::GenModel model = gen::load_model(a.model_dir, hand_model, std::nullopt, a.threads);
  if (!o.intents.empty() && model.info.variant != gen::Variant::IntGen)
    throw InvalidInputError("--intent: the model is " + std::string(gen::variant_name(model.info.variant)) + ", which takes no intent");
  const hand::HandLayer layer(hand_model);
  const auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
  render::Image grid;
  const pipeline::GenEvalReport rep = pipeline::evaluate_generator(model, r, layer, o, a.out.empty() ? nullptr : &grid);
  if (!a.out.empty()) {
    fs::create_directories(a.out);
    std::ofstream(fs::path(a.out) / "eval.md") << rep.markdown();
    std::ofstream(fs::path(a.out) / "eval.json") << rep.json() << "\n";
    if (grid.width > 0) render::write_png((fs::path(a.out) / "eval.png").string(), grid);
  }
  if (a.json) {
    print_line(rep.json());
  } else {
    print_line(rep.markdown());
    if (!a.out.empty()) print_line("wrote " + (fs::path(a.out) / "eval.md").string() + ", eval.json" +
                                   (grid.width > 0 ? ", eval.png" : ""));
    print_line("time: " + std::to_string(rep.seconds) + " s");
  }
}

void add_gen_commands(CLI::App& app) {
  auto* g = app.add_subcommand("gen", "Grasp generation networks (GraspGen / IntGen / HoverGen, GrabNet-style): training, sampling, evaluation");
  g->require_subcommand(1);
  auto* t = g->add_subcommand("train", "Train CoarseNet and RefineNet on a category's grasps (resumes from the checkpoint)");
  t->add_option("--repo", args.repo, "Repository folder (default: $OAKINK_REPO, else ./oakink-repo)");
  t->add_option("--category", args.category, "Object category (default: every category, as GraspGen trains)");
  t->add_option("--task,--variant", args.variant,
                "graspgen (default), intgen (the intent as a condition) or hovergen (receivers of handover pairs, "
                "conditioned on the giver's hand)");
  t->add_option("--epochs", args.epochs, "Epochs in all, including resumed ones (default " + std::to_string(args.epochs) + ")");
  t->add_option("--batch", args.batch, "Batch size (default " + std::to_string(args.batch) + ")");
  t->add_option("--threads", args.threads, "Threads of libtorch (default 1)");
  t->add_option("--points", args.points, "Surface points per object (default " + std::to_string(args.points) + ")");
  t->add_option("--checkpoint", args.checkpoint, "Checkpoint file (default REPO/models/gen/CATEGORY-VARIANT.ckpt); resumed when it exists");
  t->add_option("--out", args.out, "Model folder to write (default REPO/models/gen/CATEGORY-VARIANT/)");
  t->add_option("--model", args.model, "Hand model: open (default) or a MANO pickle / .oakhand file");
  t->add_option("--bps", args.bps, "BPS basis: an .npz with key basis (4096 x 3, m), e.g. GrabNet's bps.npz (default oakink's own)");
  t->add_option("--augment-deg", args.augment_deg,
                "Sigma (degrees) of the random rotation of CoarseNet's and RefineNet's samples (default 60,20; "
                "hovergen 20,20; 0,0: none)")
      ->delimiter(',')
      ->expected(2)
      ->each([](const std::string&) { args.augment_given = true; });
  t->add_option("--kl-warmup-epochs", args.kl_warmup,
                "Raise CoarseNet's KL weight from 0 to its value over N epochs (against posterior collapse; default 0, the references)");
  t->add_option("--perturb", args.perturb,
                "RefineNet's training perturbation of the ground truth: translation (m), root and finger axis-angle "
                "(rad) standard deviations (default OGG's 0.02,0.004,0.2)")
      ->delimiter(',')
      ->expected(3);
  t->add_option("--refine-from-coarse", args.refine_from_coarse,
                "Fraction of each RefineNet batch that starts from CoarseNet's own samples instead of the perturbed "
                "ground truth (default 0, the references; e.g. 0.5)");
  t->add_flag("--reference-init", args.reference_init,
              "Initialise RefineNet's correction heads as the references (PyTorch's default); without it they start "
              "at zero, so an untrained RefineNet leaves the hand alone (docs/gen.md section 16)");
  t->add_flag("--keep-best", args.keep_best,
              "Write the model of the epoch with the lowest validation loss (GrabNet's snapshot), not the last one");
  t->add_flag("--no-transferred", args.no_transferred, "Source grasps only (no Tink transfers)");
  t->add_flag("--coarse-only", args.coarse_only, "Train CoarseNet only");
  t->add_flag("--refine-only", args.refine_only, "Train RefineNet only");
  t->add_flag("--json", args.json, "JSON output (no progress lines)");
  t->callback([] { run_train(args); });

  SampleArgs& s = sample_args;
  auto* sm = g->add_subcommand("sample", "Sample grasps of any mesh with a trained model (right or left hands, the mesh's frame)");
  sm->add_option("--model", s.model_dir, "Model folder written by `gen train`")->required();
  sm->add_option("--object", s.object, "Object mesh (OBJ or PLY, metres; open scans are made watertight for the metrics)");
  sm->add_option("--object-id", s.object_id, "Or a repository object (with --repo), measured as the repository measures its grasps");
  sm->add_option("--repo", s.repo, "Repository of --object-id (default: $OAKINK_REPO, else ./oakink-repo)");
  sm->add_option("--fit-iters", s.fit_iters,
                 "Refine each grasp by the synthesis energy towards the intent's Oak targets (a mesh file: its whole "
                 "surface; up to N iterations; default 0: the network's grasps as they are)");
  sm->add_flag("--store", s.store,
               "Store the grasps on --object-id with provenance generated (model, seed, sample; GraspGen's as hold, "
               "HoverGen's as receive); a rerun adds nothing");
  sm->add_option("-n,--count", s.count, "Grasps to sample (default 8)");
  sm->add_option("--seed", s.seed, "Seed of the latent codes and surface samples (default 0)");
  sm->add_flag("--numpy-z", s.numpy_z,
               "Latent codes as numpy draws them: np.random.seed(SEED); np.random.normal(0, 1, (N, 16)) (OakInk's and "
               "GrabNet's sampling)");
  sm->add_option("--intent", s.intent, "IntGen: use, hold, lift-up or hand-out");
  sm->add_option("--giver", s.giver,
                 "HoverGen: the giver's right hand (JSON as `hand forward --params` reads: pose 48, shape, tsl; the mesh's frame)");
  sm->add_option("--refine-iters", s.refine_iters, "RefineNet iterations (default: the model's, 3; 0: CoarseNet only)");
  sm->add_option("--points", s.points, "Surface samples of the object (default " + std::to_string(s.points) + ")");
  sm->add_option("--hand", s.hand, "Hand model the network was trained with (default open)");
  sm->add_option("--side", s.side, "right (default) or left: left hands are the right hand's samples on the mirrored mesh, mirrored back");
  sm->add_option("--threads", s.threads, "Threads of libtorch (default 1)");
  sm->add_option("--out", s.out, "Folder for grasps.json and the hand meshes (hand_K.ply)");
  sm->add_option("--render", s.render, "PNG of every grasp from two sides");
  sm->add_option("--gravity", s.gravity, "Gravity x,y,z (m/s^2) of the simulation; +y as `metrics grasp` (default), 0,0,-9.8 for z-up meshes")
      ->delimiter(',')
      ->expected(3);
  sm->add_flag("--no-sim", s.no_sim, "Skip the simulation (sim_displacement_cm null)");
  sm->add_flag("--no-metrics", s.no_metrics, "Skip the metrics");
  sm->add_flag("--json", s.json, "Print a JSON list of grasps (pose 48, shape, tsl as `hand forward` reads them; metrics)");
  sm->callback([] { run_sample(sample_args); });

  ImportArgs& im = import_args;
  auto* ip = g->add_subcommand("import", "Wrap reference networks (GrabNet's / OakInk's coarsenet.pt and refinenet.pt) into a model folder");
  ip->add_option("--coarse", im.coarse, "CoarseNet state dict (torch.save(model.state_dict()))")->required();
  ip->add_option("--refine", im.refine, "RefineNet state dict")->required();
  ip->add_option("--hand", im.hand, "The hand they were trained with (MANO_RIGHT.pkl for the released ones; default open)");
  ip->add_option("--bps", im.bps, "The basis they read: the reference bps.npz (key basis); default oakink's own");
  ip->add_option("--task", im.task, "graspgen (default), intgen or hovergen");
  ip->add_option("--intents", im.intents, "IntGen: rows of intent_embed (default 2, OakInk's shipped config)");
  ip->add_option("--iterations", im.iterations, "RefineNet iterations (default 3)");
  ip->add_option("--convention", im.convention, "Translation: grabnet (after skinning, default) or oakink (joint 9)");
  ip->add_option("--out", im.out, "Model folder to write")->required();
  ip->add_flag("--json", im.json, "JSON output");
  ip->callback([] { run_import(import_args); });

  EvalArgs& e = eval_args;
  auto* ev = g->add_subcommand("eval", "Evaluate a model on a repository's held-out objects (the paper's Table 6 metrics)");
  ev->add_option("--model", e.model_dir, "Model folder written by `gen train`")->required();
  ev->add_option("--repo", e.repo, "Repository folder (default: $OAKINK_REPO, else ./oakink-repo)");
  ev->add_option("--split", e.split, "Objects of this split (md5 law): test (default), val, held-out (val and test) or train");
  ev->add_option("--samples-per-object", e.samples, "Grasps sampled per object and intent (default 5)");
  ev->add_option("--intent", e.intents, "IntGen: intents to evaluate (default: those of the category's grasps)");
  ev->add_option("--seed", e.seed, "Seed (default 0)");
  ev->add_option("--hand", e.hand, "Hand model the network was trained with (default open)");
  ev->add_option("--threads", e.threads, "Threads of libtorch (default 1)");
  ev->add_option("--out", e.out, "Folder for eval.md, eval.json and the picture grid eval.png");
  ev->add_option("--picture-objects", e.pictures, "Objects in the picture grid (default 6)");
  ev->add_option("--fit-iters", e.fit_iters,
                 "Also measure the grasps after a test-time fit: the synthesis energy towards the intent's Oak "
                 "targets, up to N Levenberg-Marquardt iterations (default 0: no fit; e.g. 40)");
  ev->add_flag("--no-sim", e.no_sim, "Skip the simulation");
  ev->add_flag("--json", e.json, "Print the rows as JSON");
  ev->callback([] { run_eval(eval_args); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(70, add_gen_commands);

}  // namespace oakink::cli
