// The libtorch baselines on a small export: training lowers the loss, a resumed run trains
// as an uninterrupted one (the same losses bit for bit), a checkpoint of another run is
// refused, and the predictions are an .npz the evaluator scores; the command does it all.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "oakink/annotate/capture.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/image/baseline.hpp"
#include "oakink/image/export.hpp"
#include "oakink/image/splits.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/repo/store.hpp"
#include "repo/repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace oakink;
using oakink::testing::run_oakink;

namespace {

const hand::HandLayer& right_layer() {
  static const ink::OwnedHandLayers layers = ink::hand_layers_from_spec("open");
  return *layers.right;
}

// Three sequences of 6 frames in 4 views on a box (the hand beside it, never within the 5 mm of
// SP0-HO), and its SP0 split.
const std::string& dataset() {
  static const std::string dir = [] {
    const std::string d = oakink::testing::process_temp_dir("image_baseline");
    auto r = repo::Repository::open(d + "/repo", repo::OpenMode::Create);
    r.add_object(repo_testing::box_object("box-1", "mug"));
    for (int k = 0; k < 3; ++k) {
      ink::Interaction x;
      x.id = "box-1/grasp-" + std::to_string(k);
      x.object_id = "box-1";
      x.category = "mug";
      x.intent = ink::Intent::Hold;
      x.hand.pose.segment<3>(0) << 0.2 + 0.2 * k, 1.4, 0.1;
      for (int j = 1; j < 16; ++j) x.hand.pose(3 * j + 2) = 0.2 + 0.1 * k;
      x.hand.tsl << 0.06, 0.03, 0.02;
      x.provenance.kind = ink::ProvenanceKind::Synthesised;
      x.review.status = ink::ReviewStatus::Accepted;
      r.add_interaction(x);
    }
    image::ExportOptions o;
    o.frames = 6;
    o.seed = 2;
    image::export_dataset(right_layer(), annotate::grasps_for_simulation(r, 3), {}, d + "/data", o);
    const image::Dataset data(d + "/data");
    image::write_split(data, image::make_split(data, "SP0", {}));
    return d + "/data";
  }();
  return dir;
}

image::BaselineOptions small(const std::string& task = "hmr") {
  image::BaselineOptions o;
  o.task = task;
  o.epochs = 4;
  o.batch = 8;
  o.crop_px = 64;
  o.threads = 1;  // one thread: the same floating-point sums in every run
  return o;
}

TEST(ImageBaseline, TrainingLowersTheLossAndAResumedRunTrainsAsAnUninterruptedOne) {
  const image::Dataset data(dataset());
  const std::string run = oakink::testing::temp_dir();
  const image::BaselineReport whole = image::train_baseline(data, "SP0", right_layer(), run + "/whole", small());
  ASSERT_EQ(whole.epoch_loss.size(), 4u);
  EXPECT_GT(whole.train_samples, 8);
  EXPECT_LT(whole.epoch_loss.back(), 0.8 * whole.epoch_loss.front());
  EXPECT_TRUE(fs::exists(run + "/whole/checkpoint.pt"));
  EXPECT_TRUE(fs::exists(run + "/whole/baseline.json"));
  // Two epochs, then on to four.
  image::BaselineOptions o = small();
  o.epochs = 2;
  image::train_baseline(data, "SP0", right_layer(), run + "/parts", o);
  o.epochs = 4;
  EXPECT_THROW(image::train_baseline(data, "SP0", right_layer(), run + "/parts", o), InvalidInputError);  // no --resume
  o.resume = true;
  const image::BaselineReport resumed = image::train_baseline(data, "SP0", right_layer(), run + "/parts", o);
  EXPECT_EQ(resumed.first_epoch, 2);
  ASSERT_EQ(resumed.epoch_loss.size(), 4u);
  for (std::size_t e = 0; e < 4; ++e) EXPECT_EQ(resumed.epoch_loss[e], whole.epoch_loss[e]) << "epoch " << e;
  // A checkpoint of another run (another learning rate) is refused.
  o.lr = 5e-4;
  o.epochs = 5;
  EXPECT_THROW(image::train_baseline(data, "SP0", right_layer(), run + "/parts", o), InvalidInputError);
}

TEST(ImageBaseline, PredictionsAreAnNpzTheEvaluatorScores) {
  const image::Dataset data(dataset());
  const std::string run = oakink::testing::temp_dir();
  image::train_baseline(data, "SP0", right_layer(), run + "/hope", small("hope"));
  const std::string pred = run + "/pred.npz";
  const int n = image::predict_baseline(data, "SP0", right_layer(), run + "/hope", pred, 1);
  EXPECT_EQ(std::size_t(n), data.split("SP0", "test").size());
  const auto arrays = read_npz(pred);
  EXPECT_EQ(arrays.at("joints").shape, (std::vector<std::int64_t>{n, 21, 3}));
  EXPECT_EQ(arrays.at("verts").shape, (std::vector<std::int64_t>{n, right_layer().num_vertices(), 3}));
  EXPECT_EQ(arrays.at("corners").shape, (std::vector<std::int64_t>{n, 8, 3}));
  for (const char* task : {"hmr", "hope"}) {
    const auto r = run_oakink(std::string("bench ") + task + " --data " + dataset() + " --split SP0 --pred " + pred +
                              " --json --no-progress");
    ASSERT_EQ(r.code, 0) << r.err;
    const json s = json::parse(r.out);
    // Finite, and within what a 4-epoch network on a dozen crops can do (the root depth is the truth's).
    EXPECT_GT(s["mpjpe_mm"].get<double>(), 0);
    EXPECT_LT(s["mpjpe_mm"].get<double>(), 150);
    if (std::string(task) == "hope") {
      EXPECT_LT(s["mpcpe_mm"].get<double>(), 300);
    }
  }
  EXPECT_THROW(image::predict_baseline(data, "SP0", right_layer(), run + "/none", pred), IOError);
}

TEST(ImageBaseline, TheCommandTrainsPredictsAndScores) {
  const std::string run = oakink::testing::temp_dir();
  auto r = run_oakink("bench train-baseline --task hmr --data " + dataset() + " --split SP0 --out " + run +
                      "/hmr --epochs 1 --batch 8 --crop 64 --threads 1 --no-progress --pred " + run + "/pred.npz");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("trained the hmr baseline on SP0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("HMR on SP0 (test)"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(run + "/pred.npz"));
  // predict-baseline with the same checkpoint: the same predictions, bit for bit.
  r = run_oakink("bench predict-baseline --data " + dataset() + " --split SP0 --out " + run + "/hmr --pred " + run +
                 "/again.npz --threads 1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("HMR on SP0 (test)"), std::string::npos) << r.out;
  EXPECT_EQ(read_npz(run + "/again.npz").at("verts").values, read_npz(run + "/pred.npz").at("verts").values);
  // Again without --resume: refused in one sentence, the checkpoint kept.
  r = run_oakink("bench train-baseline --task hmr --data " + dataset() + " --split SP0 --out " + run +
                 "/hmr --epochs 2 --batch 8 --crop 64 --threads 1 --no-progress");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
}

}  // namespace
