// `oakink gen ...`: the grasp generation networks (GraspGen / IntGen, docs/gen.md). `gen train`
// trains CoarseNet and RefineNet on a category's grasps in a repository (source and
// transferred, rejected ones left out), resumable from its checkpoint.
#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/gen/trainer.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/pipeline/gen_data.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

struct GenArgs {
  std::string repo = repo::default_repository_dir();
  std::string category, variant = "graspgen", checkpoint, model = "open";
  int epochs = gen::TrainerOptions{}.epochs, batch = gen::TrainerOptions{}.batch_size, threads = 1;
  int points = gen::DatasetOptions{}.num_points;
  bool no_transferred = false, coarse_only = false, refine_only = false, json = false;
};

GenArgs args;

gen::Variant parse_variant(const std::string& v) {
  if (v == "graspgen") return gen::Variant::GraspGen;
  if (v == "intgen") return gen::Variant::IntGen;
  throw InvalidInputError("--variant: '" + v + "' is not one of graspgen, intgen (HoverGen training is not built yet)");
}

void run_train(const GenArgs& a) {
  require(a.epochs >= 1, "--epochs must be at least 1");
  require(a.batch >= 2, "--batch must be at least 2 (BatchNorm needs two samples)");
  require(a.threads >= 1, "--threads must be at least 1");
  require(a.points >= 1, "--points must be at least 1");
  require(!(a.coarse_only && a.refine_only), "--coarse-only and --refine-only exclude each other");
  const gen::Variant variant = parse_variant(a.variant);
  const auto r = repo::Repository::open(a.repo, repo::OpenMode::ReadOnly);
  pipeline::GenDataOptions d;
  d.category = a.category;
  d.transferred = !a.no_transferred;
  const pipeline::GenDataInputs in = pipeline::gen_dataset_inputs(r, d);
  const hand::HandModel model = hand::model_from_spec(a.model);
  gen::DatasetOptions dopt;
  dopt.num_points = a.points;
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

  gen::TrainerOptions o;
  o.variant = variant;
  if (variant == gen::Variant::IntGen) o.num_intents = gen::kNumIntents;
  o.epochs = a.epochs;
  o.batch_size = a.batch;
  o.threads = a.threads;
  o.train_coarse = !a.refine_only;
  o.train_refine = !a.coarse_only;
  o.checkpoint_path = a.checkpoint.empty()
                          ? (fs::path(a.repo) / "models" / "gen" / (a.category + "-" + a.variant + ".ckpt")).string()
                          : a.checkpoint;
  fs::create_directories(fs::path(o.checkpoint_path).parent_path());
  const bool resuming = fs::exists(o.checkpoint_path);
  if (!a.json) {
    o.on_progress = [](const std::string& line) { print_line("  " + line); };
    print_line(std::string(resuming ? "resuming from " : "checkpoint: ") + o.checkpoint_path);
  }
  gen::Trainer trainer(ds, model, o);
  const gen::TrainReport rep = trainer.train();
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
                    {"time_s", rep.seconds},
                    {"history", epochs}}
                   .dump());
  } else {
    print_line(rep.summary());
  }
}

void add_gen_commands(CLI::App& app) {
  auto* g = app.add_subcommand("gen", "Grasp generation networks (GraspGen / IntGen, GrabNet-style): training");
  g->require_subcommand(1);
  auto* t = g->add_subcommand("train", "Train CoarseNet and RefineNet on a category's grasps (resumes from the checkpoint)");
  t->add_option("--repo", args.repo, "Repository folder (default: $OAKINK_REPO, else ./oakink-repo)");
  t->add_option("--category", args.category, "Object category")->required();
  t->add_option("--variant", args.variant, "graspgen (default) or intgen (the intent as a condition)");
  t->add_option("--epochs", args.epochs, "Epochs in all, including resumed ones (default " + std::to_string(args.epochs) + ")");
  t->add_option("--batch", args.batch, "Batch size (default " + std::to_string(args.batch) + ")");
  t->add_option("--threads", args.threads, "Threads of libtorch (default 1)");
  t->add_option("--points", args.points, "Surface points per object (default " + std::to_string(args.points) + ")");
  t->add_option("--checkpoint", args.checkpoint, "Checkpoint file (default REPO/models/gen/CATEGORY-VARIANT.ckpt); resumed when it exists");
  t->add_option("--model", args.model, "Hand model: open (default) or a MANO pickle / .oakhand file");
  t->add_flag("--no-transferred", args.no_transferred, "Source grasps only (no Tink transfers)");
  t->add_flag("--coarse-only", args.coarse_only, "Train CoarseNet only");
  t->add_flag("--refine-only", args.refine_only, "Train RefineNet only");
  t->add_flag("--json", args.json, "JSON output (no progress lines)");
  t->callback([] { run_train(args); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(70, add_gen_commands);

}  // namespace oakink::cli
