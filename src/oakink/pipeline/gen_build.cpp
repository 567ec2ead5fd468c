#include "oakink/pipeline/gen_build.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/pipeline/gen_data.hpp"
#include "oakink/render/image.hpp"

namespace oakink::pipeline {
namespace {
namespace fs = std::filesystem;
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

std::string repository_generator_dir(const repo::Repository& repo) {
  return (fs::path(repo.root()) / "models" / "gen" / "all-graspgen").string();
}

std::string RepoGeneratorReport::summary() const {
  std::ostringstream s;
  if (!trained) return "no generator: " + note;
  s.precision(3);
  s << "GraspGen on " << grasps << " grasps (" << source << " source, " << transferred << " transferred), "
    << train.epochs_done << " epochs in " << train_seconds << " s; evaluated on " << eval.objects.size()
    << " held-out objects in " << eval_seconds << " s; model " << model_dir;
  return s.str();
}

RepoGeneratorReport build_repository_generator(const repo::Repository& repo, const RepoGeneratorOptions& o) {
  require(o.epochs >= 1 && o.batch >= 2 && o.points >= 1 && o.samples_per_object >= 1,
          "gen stage: epochs >= 1, batch >= 2, points >= 1 and samples per object >= 1 required");
  RepoGeneratorReport r;
  r.model_dir = repository_generator_dir(repo);
  r.eval_dir = (fs::path(r.model_dir) / "eval").string();
  const auto t0 = std::chrono::steady_clock::now();
  GenDataInputs in;
  try {
    in = gen_dataset_inputs(repo, GenDataOptions{});
  } catch (const InvalidInputError& e) {
    r.note = e.what();
    return r;
  }
  r.grasps = int(in.grasps.size());
  r.source = in.source;
  r.transferred = in.transferred;
  const hand::HandModel model = hand::model_from_spec(o.model);
  gen::DatasetOptions dopt;
  dopt.num_points = o.points;
  const gen::GraspDataset ds = gen::build_grasp_dataset(in.objects, in.grasps, model, dopt);
  const int train = ds.split_summary(gen::Split::Train).grasps;
  if (train < 2) {
    r.note = "not trained: the train split holds " + std::to_string(train) + " grasps (" + ds.summary() + ")";
    return r;
  }

  gen::TrainerOptions t;
  t.epochs = o.epochs;
  t.batch_size = std::min(o.batch, train);
  t.threads = o.threads;
  t.zero_init_refine_heads = true;  // docs/gen.md section 16: with PyTorch's init RefineNet throws the hands away
  t.checkpoint_path = (fs::path(repo.root()) / "models" / "gen" / "all-graspgen.ckpt").string();
  t.checkpoint_every = 5;  // 235 MB a checkpoint: every epoch would cost a second of a 3 s epoch
  fs::create_directories(fs::path(t.checkpoint_path).parent_path());
  if (o.progress) {
    t.on_progress = [](const std::string& line) { std::cerr << "  " << line << std::endl; };
    std::cerr << "  gen: " << in.summary() << "\n  gen: " << ds.summary() << std::endl;
  }
  gen::Trainer trainer(ds, model, t);
  r.train = trainer.train();
  if (r.train.termination.rfind("diverged", 0) == 0)
    throw ConsistencyError("gen stage: training diverged (" + r.train.termination + "); the checkpoint " +
                           t.checkpoint_path + " holds the last good epoch");
  gen::ModelInfo info = trainer.model_info();
  info.repository = fs::absolute(repo.root()).lexically_normal().string();
  trainer.save_model(r.model_dir, info);
  std::error_code ec;
  fs::remove(t.checkpoint_path, ec);  // the model folder holds what the repository keeps
  r.train_seconds = since(t0);
  r.trained = true;

  int held_out = 0;
  for (const oak::Object& ob : repo.find_objects())
    held_out += gen::object_split(ob.id) != gen::Split::Train;
  if (held_out == 0) {
    r.note = "not evaluated: every object of the repository is in the train split (md5 law)";
    return r;
  }

  const auto t1 = std::chrono::steady_clock::now();
  const gen::GenModel loaded = gen::load_model(r.model_dir, model, gen::Variant::GraspGen, o.threads);
  const hand::HandLayer layer(model);
  GenEvalOptions eo;
  eo.splits = {gen::Split::Val, gen::Split::Test};
  eo.samples_per_object = o.samples_per_object;
  eo.fit_iterations = o.fit_iterations;
  eo.threads = o.metric_threads;
  eo.progress = o.progress;
  render::Image grid;
  r.eval = evaluate_generator(loaded, repo, layer, eo, &grid);
  fs::create_directories(r.eval_dir);
  write_file_atomic((fs::path(r.eval_dir) / "eval.md").string(), r.eval.markdown());
  write_file_atomic((fs::path(r.eval_dir) / "eval.json").string(), r.eval.json() + "\n");
  if (grid.width > 0) render::write_png((fs::path(r.eval_dir) / "eval.png").string(), grid);
  r.eval_seconds = since(t1);
  r.evaluated = true;
  return r;
}

}  // namespace oakink::pipeline
