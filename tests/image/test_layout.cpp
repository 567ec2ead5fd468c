// The OakInk-Image layout (stems, sequence ids, the released pickles) and `oakink image info` /
// `oakink bench hmr|hope` on a small dataset written by numpy in the released form
// (fixtures/make_dataset.py).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "oakink/core/errors.hpp"
#include "oakink/image/layout.hpp"
#include "oakink/image/metrics.hpp"
#include "testing/testing.hpp"

using namespace oakink;
using namespace oakink::image;
using oakink::testing::run_oakink;

namespace {

TEST(ImageLayout, StemsAndSequenceIdsAsTheToolkitBuildsThem) {
  const SampleKey k{"A01001_0001_0000/2021-09-26-19-59-58", 0, 6, 1};
  EXPECT_EQ(k.stem(), "A01001_0001_0000__2021-09-26-19-59-58__0__6__1");  // ANNOTATION.md's example
  EXPECT_EQ(k.seq_id(), "A01001_0001_0000");
  EXPECT_EQ(k.timestamp(), "2021-09-26-19-59-58");
  EXPECT_EQ(SampleKey::from_json(k.to_json(), "t"), k);
  EXPECT_THROW(SampleKey::from_json(nlohmann::json::parse(R"(["a/b", 0, 1])"), "t"), InvalidInputError);
  EXPECT_THROW(SampleKey::from_json(nlohmann::json::parse(R"(["a/b", 0, 1, 4])"), "t"), InvalidInputError);
  const SequenceId h = SequenceId::parse("C10001_0004_0003_0005");
  EXPECT_EQ(h.intent(), "handover");
  EXPECT_EQ(h.receiver, "0005");
  EXPECT_EQ(h.str(), "C10001_0004_0003_0005");
  EXPECT_EQ(SequenceId::parse("A01001_0003_0000").intent(), "liftup");
  EXPECT_THROW(SequenceId::parse("A01001_0009_0000"), InvalidInputError);       // no such intent
  EXPECT_THROW(SequenceId::parse("A01001_0001_0000_0002"), InvalidInputError);  // a receiver outside handover
  EXPECT_THROW(SequenceId::parse("A01001_0004_0000"), InvalidInputError);       // handover without one
  EXPECT_EQ(intent_code("hold"), "0002");
  EXPECT_EQ(split_folder("SP0-HO"), "split0_ho");
  EXPECT_THROW(split_folder("SP3"), InvalidInputError);
}

class ImageDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0) return;
    dir_ = new std::string(oakink::testing::process_temp_dir("image_dataset"));
    const std::string script = oakink::testing::source_dir() + "/tests/image/fixtures/make_dataset.py";
    if (std::system(("/usr/bin/python3 " + script + " " + *dir_).c_str()) != 0) dir_->clear();
  }
  void SetUp() override {
    if (!dir_ || dir_->empty()) GTEST_SKIP() << "python3 with numpy is needed to write the dataset fixture";
  }
  static std::string* dir_;
};
std::string* ImageDataset::dir_ = nullptr;

TEST_F(ImageDataset, ReadsTheReleasedPicklesAndSplits) {
  const Dataset d(*dir_);
  EXPECT_EQ(d.protocols(), (std::vector<std::string>{"SP0", "SP0-HO"}));
  const auto test = d.split("SP0", "test"), train = d.split("SP0", "train");
  EXPECT_EQ(test.size() + train.size(), 3u * 3 * 4);  // 3 hands (1 + a pair) x 3 frames x 4 cameras
  const auto truth = nlohmann::json::parse(std::ifstream(*dir_ + "/truth.json"));
  ASSERT_EQ(test[0].stem(), truth["stem"].get<std::string>());
  const Joints21 j = d.hand_joints(test[0]);
  for (int r = 0; r < 21; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(j(r, c), truth["hand_j"][r][c].get<double>());  // float32 pickles, exactly
  const Eigen::Matrix4d T = d.object_transform(test[0]);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(T(r, c), truth["obj_transf"][r][c].get<double>());
  EXPECT_EQ(d.hand_verts(test[0]).rows(), 778);
  EXPECT_DOUBLE_EQ(d.intrinsics(test[0])(0, 0), 600.0);
  EXPECT_EQ(d.object_category("C10001"), "knife");
  EXPECT_EQ(d.object_category("Z99999"), "Z99999");
  EXPECT_TRUE(std::filesystem::exists(d.image_path(test[0]))) << d.image_path(test[0]);
  EXPECT_EQ(d.object_mesh("A01001").num_vertices(), 8);
  EXPECT_THROW(d.split("SP1", "test"), IOError);
  // The samples whose five first joints were moved 1 m sideways: those are outside the image.
  for (const SampleKey& k : test) {
    const auto in = joints_in_image(d.hand_joints(k), d.intrinsics(k));
    const int outside = int(std::count(in.begin(), in.end(), false));
    EXPECT_EQ(outside, k.camera == 3 && k.frame == 2 ? 5 : 0) << k.stem();
  }
}

TEST_F(ImageDataset, BenchCommandsScoreTheSplitAsTheLibrary) {
  const Dataset d(*dir_);
  const auto pred = nlohmann::json::parse(std::ifstream(*dir_ + "/pred.json"));
  HmrEvaluator e;
  HopeEvaluator h;
  for (const SampleKey& k : d.split("SP0", "test")) {
    const auto& p = pred[k.stem()];
    Joints21 pj;
    Points pv(778, 3);
    Corners8 pc;
    for (int r = 0; r < 21; ++r)
      for (int c = 0; c < 3; ++c) pj(r, c) = p["joints"][r][c].get<double>();
    for (int r = 0; r < 778; ++r)
      for (int c = 0; c < 3; ++c) pv(r, c) = p["verts"][r][c].get<double>();
    for (int r = 0; r < 8; ++r)
      for (int c = 0; c < 3; ++c) pc(r, c) = p["corners"][r][c].get<double>();
    const Joints21 gj = d.hand_joints(k);
    const Points gv = d.hand_verts(k);
    const auto vis = joints_in_image(gj, d.intrinsics(k));
    e.add(k.stem(), pj, gj, &pv, &gv, vis.data());
    const std::string obj = SequenceId::parse(k.seq_id()).object;
    h.add(k.stem(), d.object_category(obj), pj, gj, pc, box_corners(d.object_mesh(obj), d.object_transform(k)));
  }
  const HmrScores want = e.scores();
  const HopeScores want_h = h.scores();
  oakink::testing::CliRun r = run_oakink("bench hmr --data " + *dir_ + " --pred " + *dir_ + "/pred.json --json");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json got = nlohmann::json::parse(r.out);
  EXPECT_EQ(got["samples"].get<long>(), want.samples);
  EXPECT_EQ(got["split"], "SP0");
  EXPECT_NEAR(got["mpjpe_mm"].get<double>(), want.mpjpe_mm, 1e-9);
  EXPECT_NEAR(got["mpvpe_mm"].get<double>(), want.mpvpe_mm, 1e-9);
  EXPECT_NEAR(got["auc"].get<double>(), want.auc, 1e-12);
  EXPECT_GT(want.mpjpe_mm, 2.0);  // the noise of the fixture's predictions: 2-12 mm per axis
  EXPECT_LT(want.mpjpe_mm, 25.0);
  r = run_oakink("bench hmr --data " + *dir_ + " --pred " + *dir_ + "/pred.json --convention dexycb --no-progress");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("DexYCB convention, root = wrist"), std::string::npos) << r.out;
  r = run_oakink("bench hope --data " + *dir_ + " --split SP0-HO --pred " + *dir_ + "/pred.json --json");
  ASSERT_EQ(r.code, 0) << r.err;
  got = nlohmann::json::parse(r.out);
  EXPECT_NEAR(got["mpcpe_mm"].get<double>(), want_h.mpcpe_mm, 1e-9);
  EXPECT_EQ(got["per_category"].size(), 2u);
  EXPECT_NEAR(got["per_category"]["knife"]["mpcpe_mm"].get<double>(), want_h.per_category.at("knife").mpcpe_mm, 1e-9);
  r = run_oakink("image info " + *dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  // 24 images for 36 samples: the two hands of the handover share their frames.
  EXPECT_NE(r.out.find("2 sequences, 24 images, 2 objects"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SP0: "), std::string::npos) << r.out;
}

TEST_F(ImageDataset, BadPredictionsAreOneSentenceNamingTheSample) {
  auto pred = nlohmann::json::parse(std::ifstream(*dir_ + "/pred.json"));
  const std::string t = oakink::testing::temp_dir();
  const std::string stem = Dataset(*dir_).split("SP0", "test")[1].stem();
  auto expect_refusal = [&](const nlohmann::json& p, const std::string& what) {
    std::ofstream(t + "/p.json") << p.dump();
    const auto r = run_oakink("bench hmr --data " + *dir_ + " --pred " + t + "/p.json --no-progress");
    EXPECT_EQ(r.code, 1) << what;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  auto missing = pred;
  missing.erase(stem);
  expect_refusal(missing, "has no prediction for sample " + stem);
  auto short_rows = pred;
  short_rows[stem]["joints"].erase(short_rows[stem]["joints"].begin());
  expect_refusal(short_rows, "sample " + stem + ": \"joints\" must be 21 x 3 numbers, not 20 rows");
  auto text = pred;
  text[stem]["verts"][5][1] = "x";
  expect_refusal(text, "sample " + stem + ": \"verts\" row 5 holds \"x\", not a number");
  expect_refusal(nlohmann::json::array(), "expected an object");
  const auto r = run_oakink("bench hmr --data " + t + " --pred " + t + "/p.json");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is not an OakInk-Image dataset"), std::string::npos) << r.err;
}

}  // namespace
