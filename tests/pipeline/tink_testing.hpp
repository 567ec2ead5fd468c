#pragma once
// A tiny Tink repository for the pipeline tests: three ellipsoids of one category ("can"), a
// synthesised hold grasp on each of two of them, and a small shape model trained in about a
// second. Built once per test process; every test works on its own copy.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "geom/shapes.hpp"
#include "oakink/ink/synthesis.hpp"
#include "oakink/pipeline/tink_batch.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

namespace tink_testing {

namespace fs = std::filesystem;
namespace pipeline = oakink::pipeline;
namespace repo = oakink::repo;

inline constexpr const char* kCategory = "can";

// A closed ellipsoid (m) with one part "body" that a hand can hold.
inline oakink::oak::Object ellipsoid(const std::string& id, double rx, double ry, double rz) {
  oakink::geom::Mesh m = oakink::geom::shapes::make_uv_sphere(oakink::geom::Vec3::Zero(), 1.0, 14, 20);
  for (int i = 0; i < m.num_vertices(); ++i) {
    m.V(i, 0) *= rx;
    m.V(i, 1) *= ry;
    m.V(i, 2) *= rz;
  }
  m.labels.assign(std::size_t(m.num_vertices()), 0);
  oakink::oak::Object o;
  o.id = id;
  o.name = "ellipsoid " + id;
  o.category = kCategory;
  o.source = oakink::oak::Source::User;
  o.mesh = std::move(m);
  o.parts = {{"body", {}, {"held_by_hand"}, 0}};
  return o;
}

// Tiny network and training (seconds, not minutes).
inline pipeline::TrainCategoryOptions tiny_training() {
  pipeline::TrainCategoryOptions o;
  o.category = kCategory;
  o.decoder.depth = 4;
  o.decoder.width = 48;
  o.decoder.code_size = 8;
  o.train.steps = 150;
  o.train.samples_per_shape = 512;
  o.train.lr_decay_every = 0;
  o.train.decoder_lr = 3e-3;
  o.train.code_lr = 1e-2;
  o.train.seed = 7;
  o.train.progress = false;
  o.samples_per_shape = 20000;
  o.progress = false;
  return o;
}

// Cheap transfer and metrics settings for the tiny repository.
inline pipeline::TinkRunOptions tiny_run() {
  pipeline::TinkRunOptions o;
  o.category = kCategory;
  o.transfer.path.count = 3;
  o.transfer.path.reconstruct.resolution = 24;
  o.transfer.mapping.surface_samples = 1500;
  o.transfer.refine.max_iterations = 15;
  o.metrics.simulate = false;
  o.metrics.intersection.resolution = 32;
  o.fit.iterations = 60;
  o.fit.samples_per_iteration = 2000;
  o.threads = 2;
  o.progress = false;
  return o;
}

// Objects e1, e2, e3 and hold grasps "src/e1/hold", "src/e2/hold"; untrained.
inline void build_untrained(const std::string& dir) {
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  const oakink::oak::Object objects[] = {ellipsoid("e1", 0.035, 0.035, 0.05), ellipsoid("e2", 0.03, 0.04, 0.055),
                                         ellipsoid("e3", 0.04, 0.032, 0.045)};
  for (const auto& o : objects) r.add_object(o);
  const auto layers = oakink::ink::hand_layers_from_spec("open");
  for (int i = 0; i < 2; ++i) {
    oakink::ink::SynthesisOptions so;
    so.num_grasps = 1;
    so.seed = 3;
    so.candidates = 1;  // the fixture's grasps as first written (the tests are about the batch, not the ranking)
    const oakink::oak::Object loaded = r.load_object(objects[i].id);  // with part vertex sets
    const oakink::ink::GraspSynthesizer synth(*layers.right, loaded, so);
    oakink::ink::Interaction x = synth.synthesise(oakink::ink::Intent::Hold).at(0).interaction;
    x.id = "src/" + objects[i].id + "/hold";
    x.category = kCategory;
    r.add_interaction(x);
  }
}

// The trained base repository (built on first use in this process); read it, copy it.
inline const std::string& base_repository() {
  static const std::string dir = [] {
    const fs::path d = oakink::testing::process_temp_dir("tink_base");
    build_untrained(d.string());
    auto r = repo::Repository::open(d.string(), repo::OpenMode::ReadWrite);
    pipeline::train_category(r, tiny_training());
    return d.string();
  }();
  return dir;
}

// A copy of the base repository at `dst` (e.g. testing::temp_dir() + "/repo").
inline std::string copy_of_base(const std::string& dst) {
  fs::copy(base_repository(), dst, fs::copy_options::recursive);
  return dst;
}

}  // namespace tink_testing
