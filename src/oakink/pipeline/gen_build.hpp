#pragma once
// The repository's own grasp generator (build-repo's `gen` stage, issue 12): GraspGen trained
// on every category's accepted grasps (gen_data.hpp: right hands and mirrored left ones, source and transferred, not
// rejected, receive left out) of the train split, written as a model folder, then evaluated
// on the held-out objects (val and test, gen_eval.hpp) with a picture grid. Files:
//   <repo>/models/gen/all-graspgen/            the model folder (gen/model_dir.hpp)
//   <repo>/models/gen/all-graspgen/eval/       eval.md, eval.json, eval.png
//   <repo>/models/gen/all-graspgen.ckpt        the trainer's checkpoint while training runs
//                                              (a killed build resumes from it); removed once
//                                              the model folder is written
// The report (report.hpp) shows eval.json's table and eval.png when they exist.
#include <string>

#include "oakink/gen/trainer.hpp"
#include "oakink/pipeline/gen_eval.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::pipeline {

struct RepoGeneratorOptions {
  int epochs = 30;
  int batch = 32;                 // capped at the train split's size
  int points = 2048;              // surface points per object in training
  int samples_per_object = 5;     // in the evaluation
  int fit_iterations = 40;        // the evaluation's test-time fit row (GenEvalOptions::fit_iterations; 0: none)
  int threads = 1;                // libtorch's (1: deterministic)
  int metric_threads = 0;         // the evaluation's metrics (0: all cores)
  std::string model = "open";     // hand model spec
  bool progress = true;           // a line every few seconds on stderr
};

struct RepoGeneratorReport {
  bool trained = false, evaluated = false;
  std::string note;  // why not, when either is false
  std::string model_dir, eval_dir;
  gen::TrainReport train;
  GenEvalReport eval;
  int grasps = 0, source = 0, transferred = 0;  // training data (all splits)
  double train_seconds = 0, eval_seconds = 0;
  std::string summary() const;
};

// The folder of the repository's generator: <repo>/models/gen/all-graspgen.
std::string repository_generator_dir(const repo::Repository& repo);

// Trains (resuming from the checkpoint when one is there), writes the model folder, evaluates.
// A repository with fewer than 2 training grasps is not trained on, one without held-out
// objects not evaluated: the report says so in `note` (a build goes on).
RepoGeneratorReport build_repository_generator(const repo::Repository& repo, const RepoGeneratorOptions& options);

}  // namespace oakink::pipeline
