// The OakInk-Image layout (stems, sequence ids, the released pickles) and `oakink image info` /
// `oakink bench hmr|hope` on a small dataset written by numpy in the released form
// (fixtures/make_dataset.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/image/layout.hpp"
#include "oakink/image/metrics.hpp"
#include "oakink/image/splits.hpp"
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
  EXPECT_EQ(test.size() + train.size(), 6u * 3 * 4);  // 6 hands (4 + a pair) x 3 frames x 4 cameras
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
  // 60 images for 72 samples: the two hands of the handover share their frames.
  EXPECT_NE(r.out.find("5 sequences, 60 images, 2 objects"), std::string::npos) << r.out;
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

namespace {

// A copy of the fixture to write splits into.
std::string writable_copy(const std::string& from) {
  const std::string to = oakink::testing::temp_dir() + "/data";
  std::filesystem::copy(from, to, std::filesystem::copy_options::recursive);
  return to;
}

std::set<std::string> subjects_of(const std::vector<SampleKey>& v) {
  std::set<std::string> s;
  for (const auto& k : v) {
    const SequenceId q = SequenceId::parse(k.seq_id());
    s.insert(q.subject);
    if (!q.receiver.empty()) s.insert(q.receiver);
  }
  return s;
}

bool disjoint(const std::set<std::string>& a, const std::set<std::string>& b) {
  for (const auto& x : a)
    if (b.count(x)) return false;
  return true;
}

TEST_F(ImageDataset, SplitsKeepThePromisesOfEachProtocol) {
  const Dataset d(*dir_);
  const Split sp0 = make_split(d, "SP0");
  // The six hands' samples of camera 2, frame 1 (twelve joints outside) were left out.
  EXPECT_EQ(sp0.dropped_outside_image, 6);
  EXPECT_EQ(long(sp0.train.size() + sp0.val.size() + sp0.test.size()), 72 - 6);
  // SP0: one camera per sequence in test, and no (sequence, camera) in two parts.
  std::map<std::string, std::set<int>> test_cams, other_cams;
  for (const auto& k : sp0.test) test_cams[k.seq_ts].insert(k.camera);
  for (const auto* part : {&sp0.train, &sp0.val})
    for (const auto& k : *part) other_cams[k.seq_ts].insert(k.camera);
  EXPECT_EQ(test_cams.size(), 5u);
  for (const auto& [seq, cams] : test_cams) {
    EXPECT_EQ(cams.size(), 1u) << seq;
    EXPECT_EQ(other_cams[seq].count(*cams.begin()), 0u) << seq;
  }
  // Deterministic from the seed, and the seed matters.
  const Split again = make_split(d, "SP0");
  EXPECT_EQ(again.test, sp0.test);
  std::set<std::string> distinct;
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    std::string stems;
    for (const auto& k : make_split(d, "SP0", {seed}).test) stems += k.stem() + ";";
    distinct.insert(stems);
  }
  EXPECT_GT(distinct.size(), 1u);
  // SP1: no subject in two parts; the handover's pair is dropped unless both fall together.
  const Split sp1 = make_split(d, "SP1");
  EXPECT_TRUE(disjoint(subjects_of(sp1.test), subjects_of(sp1.train)));
  EXPECT_TRUE(disjoint(subjects_of(sp1.test), subjects_of(sp1.val)));
  EXPECT_TRUE(disjoint(subjects_of(sp1.val), subjects_of(sp1.train)));
  EXPECT_FALSE(sp1.test.empty());
  EXPECT_EQ(long(sp1.train.size() + sp1.val.size() + sp1.test.size()) + sp1.dropped_overlap, 66);
  // SP2: no object in two parts.
  const Split sp2 = make_split(d, "SP2");
  std::set<std::string> test_objects, train_objects;
  for (const auto& k : sp2.test) test_objects.insert(SequenceId::parse(k.seq_id()).object);
  for (const auto& k : sp2.train) train_objects.insert(SequenceId::parse(k.seq_id()).object);
  EXPECT_EQ(test_objects.size(), 1u);  // 25 % of two objects, at least one
  EXPECT_TRUE(disjoint(test_objects, train_objects));
  // SP0-HO: SP0's samples with the hand within 5 mm of the object, recomputed here.
  const Split ho = make_split(d, "SP0-HO");
  EXPECT_EQ(long(ho.train.size() + ho.val.size() + ho.test.size()) + ho.dropped_far, 66);
  for (const auto& k : ho.test) {
    EXPECT_NE(std::find(sp0.test.begin(), sp0.test.end(), k), sp0.test.end()) << k.stem();
    EXPECT_LE(hand_object_distance(d, k), 0.005) << k.stem();
  }
  long far = 0;
  for (const auto* part : {&sp0.train, &sp0.val, &sp0.test})
    for (const auto& k : *part) far += hand_object_distance(d, k) > 0.005;
  EXPECT_EQ(far, ho.dropped_far);
}

// A sample without its pickle is read from annotate's JSON twin (anno_json/<stem>.json).
TEST_F(ImageDataset, ReadsTheJsonTwinWhereThereIsNoPickle) {
  const std::string data = writable_copy(*dir_);
  const Dataset d(data);
  const SampleKey k = d.split("SP0", "test")[0];
  const Joints21 want = d.hand_joints(k) * 2.0;
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 21; ++r) rows.push_back({want(r, 0), want(r, 1), want(r, 2)});
  std::filesystem::create_directories(data + "/image/anno_json");
  std::ofstream(data + "/image/anno_json/" + k.stem() + ".json") << nlohmann::json{{"hand_j", rows}}.dump();
  std::filesystem::remove(data + "/image/anno/hand_j/" + k.stem() + ".pkl");
  EXPECT_EQ(d.hand_joints(k), want);
  EXPECT_EQ(list_samples(d).size(), 72u);  // still listed, through the twin
  std::filesystem::remove(data + "/image/anno/hand_v/" + k.stem() + ".pkl");
  try {
    d.hand_verts(k);
    FAIL() << "a twin without hand_v accepted";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("the twin has no \"hand_v\""), std::string::npos) << e.what();
  }
}

TEST_F(ImageDataset, SplitCommandWritesTheReleasedFiles) {
  const std::string data = writable_copy(*dir_);
  // Five subjects, two of them a handover pair: a seed that splits the pair and leaves a part
  // empty is a refusal naming the protocol; the first seed from 1 that works is used.
  std::uint64_t seed = 1;
  for (;; ++seed) {
    ASSERT_LT(seed, 40u);
    try {
      make_split(Dataset(data), "SP1", {seed});
      break;
    } catch (const InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find("SP1 leaves no"), std::string::npos) << e.what();
    }
  }
  auto r = run_oakink("image split --data " + data + " --protocol SP1 --seed " + std::to_string(seed) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const Dataset d(data);
  const auto test = d.split("SP1", "test"), train = d.split("SP1", "train");
  EXPECT_EQ(long(test.size()), j["test"].get<long>());
  EXPECT_EQ(long(train.size()), j["train"].get<long>() + j["val"].get<long>());  // train = train + val
  const Split want = make_split(d, "SP1", {seed});
  EXPECT_EQ(test, want.test);
  EXPECT_TRUE(std::filesystem::exists(data + "/image/anno/split_train_val/split1/example_split_val.json"));
  // The evaluator runs on the new split.
  r = run_oakink("bench hmr --data " + data + " --split SP1 --pred " + *dir_ + "/pred.json --no-progress");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("HMR on SP1 (test): " + std::to_string(test.size()) + " samples"), std::string::npos) << r.out;
}

}  // namespace
