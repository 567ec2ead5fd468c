// The annotation commands end to end: `capture simulate` on a small repository, `annotate
// fit` on what it wrote, `annotate eval` against the truth, `annotate store` back into the
// repository; and bad inputs refused with one sentence and nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "oakink/ink/interaction.hpp"
#include "oakink/repo/store.hpp"
#include "repo/repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using oakink::testing::run_oakink;

namespace {

// A repository with one 5 cm box and one hand beside it (a half-closed hand, accepted).
std::string make_repo(const std::string& dir) {
  const std::string path = dir + "/repo";
  auto r = oakink::repo::Repository::open(path, oakink::repo::OpenMode::Create);
  r.add_object(repo_testing::box_object("box-1", "mug"));
  oakink::ink::Interaction x;
  x.id = "box-1/test-grasp";
  x.object_id = "box-1";
  x.category = "mug";
  x.intent = oakink::ink::Intent::Hold;
  x.hand.pose.segment<3>(0) << 0.2, 1.4, 0.1;
  for (int j = 1; j < 16; ++j) x.hand.pose(3 * j + 2) = 0.3;
  x.hand.tsl << 0.06, 0.03, 0.02;
  x.provenance.kind = oakink::ink::ProvenanceKind::Synthesised;
  x.review.status = oakink::ink::ReviewStatus::Accepted;
  r.add_interaction(x);
  return path;
}

struct Capture {
  std::string dir, repo, cap, seq;
};

// One simulated sequence of 12 frames, made once for the tests of this file.
const Capture& capture() {
  static const Capture c = [] {
    Capture k;
    k.dir = oakink::testing::temp_dir();
    k.repo = make_repo(k.dir);
    k.cap = k.dir + "/cap";
    const auto run = run_oakink("capture simulate --repo " + k.repo + " --out " + k.cap +
                                " --sequences 1 --frames 12 --no-progress --seed 3");
    EXPECT_EQ(run.code, 0) << run.err;
    const json list = json::parse(oakink::testing::read_text(k.cap + "/sequences.json"));
    k.seq = list["sequences"][0]["sequence"].get<std::string>();
    return k;
  }();
  return c;
}

TEST(AnnotateCli, SimulateFitEvalStore) {
  const Capture& c = capture();
  const std::string seq = c.cap + "/" + c.seq;
  for (const char* f : {"/keypoints/north_east_color/000000.json", "/masks/south_west_color/000011.png",
                        "/object.obj", "/markers.json", "/mocap.csv", "/mocap_calibration.json", "/truth.json"})
    EXPECT_TRUE(fs::exists(seq + f)) << f;
  EXPECT_TRUE(fs::exists(c.cap + "/cameras/intri.yml"));
  EXPECT_TRUE(fs::exists(c.cap + "/cameras/extri.yml"));

  const std::string fit = c.dir + "/fit";
  auto run = run_oakink("annotate fit --capture " + c.cap + " --out " + fit + " --no-progress");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("12 frames"), std::string::npos) << run.out;
  const json f = json::parse(oakink::testing::read_text(fit + "/" + c.seq + "/fit.json"));
  ASSERT_EQ(f["frames"].size(), 12u);
  EXPECT_EQ(f["frames"][0]["pose"].size(), 48u);
  EXPECT_EQ(f["frames"][0]["joints21_world_m"].size(), 21u);
  EXPECT_EQ(f["frames"][0]["in_cameras"]["north_west_color"]["joints21_cam_m"].size(), 21u);
  EXPECT_TRUE(f["frames"][5]["residuals"].contains("repj_px"));
  EXPECT_TRUE(f["frames"][5]["flags"].contains("converged"));
  // The OakInk-Image layout: 12 frames x 4 cameras.
  int samples = 0;
  for (const auto& e : fs::directory_iterator(fit + "/" + c.seq + "/oakink_image/anno/general_info")) samples += e.is_regular_file();
  EXPECT_EQ(samples, 48);

  run = run_oakink("annotate eval --truth " + c.cap + " --fit " + fit + " --json --pictures " + c.dir + "/pics");
  ASSERT_EQ(run.code, 0) << run.err;
  const json e = json::parse(run.out);
  const json& m = e["overall"];
  EXPECT_LT(m["mpjpe_mm"].get<double>(), 6.0) << m.dump();
  EXPECT_LT(m["mpvpe_mm"].get<double>(), 7.0) << m.dump();
  EXPECT_LT(m["pa_mpjpe_mm"].get<double>(), m["mpjpe_mm"].get<double>() + 1e-9);
  EXPECT_LT(m["object_translation_mm"].get<double>(), 1.0) << m.dump();
  EXPECT_LT(m["object_rotation_deg"].get<double>(), 1.0) << m.dump();
  EXPECT_TRUE(fs::exists(c.dir + "/pics/" + c.seq + ".png"));
  // The text table has a row per sequence and one for all.
  run = run_oakink("annotate eval --truth " + c.cap + " --fit " + fit);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find(c.seq.substr(0, 20)), std::string::npos);
  EXPECT_NE(run.out.find("all "), std::string::npos);

  // Back into the repository as a recorded interaction; a second store adds nothing.
  run = run_oakink("annotate store --fit " + fit + "/" + c.seq + " --repo " + c.repo +
                   " --object-id box-1 --intent hold --subject 0001 --frame 000011");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("stored rec/box-1/"), std::string::npos) << run.out;
  {
    const auto r = oakink::repo::Repository::open(c.repo);
    oakink::repo::InteractionQuery q;
    q.provenance = "recorded";
    const auto xs = r.find_interactions(q);
    ASSERT_EQ(xs.size(), 1u);
    EXPECT_EQ(xs[0].provenance.settings["frame"], "000011");
    EXPECT_EQ(xs[0].subject_id, "0001");
    // The stored hand is in the object's frame: close to the grasp that was animated.
    const auto src = r.load_interaction("box-1/test-grasp");
    EXPECT_LT((xs[0].hand.tsl - src.hand.tsl).norm(), 0.01);
  }
  run = run_oakink("annotate store --fit " + fit + "/" + c.seq + " --repo " + c.repo +
                   " --object-id box-1 --intent hold --subject 0001 --frame 000011");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("already"), std::string::npos) << run.out;

  // A handover's two halves, paired (here two frames of one fit stand for the two hands).
  run = run_oakink("annotate store --fit " + fit + "/" + c.seq + " --repo " + c.repo +
                   " --object-id box-1 --intent hand-out --subject 0002 --frame 000009");
  ASSERT_EQ(run.code, 0) << run.err;
  const std::string giver = "rec/box-1/" + c.seq + "/000009";
  run = run_oakink("annotate store --fit " + fit + "/" + c.seq + " --repo " + c.repo +
                   " --object-id box-1 --intent hold --subject 0003 --frame 000010 --pair-with " + giver);
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("pairs a hand-out with a receive"), std::string::npos) << run.err;
  run = run_oakink("annotate store --fit " + fit + "/" + c.seq + " --repo " + c.repo +
                   " --object-id box-1 --intent receive --subject 0003 --frame 000010 --pair-with " + giver);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("paired with " + giver), std::string::npos) << run.out;
  const auto pairs = oakink::repo::Repository::open(c.repo).handover_pairs("box-1");
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].giver, giver);
  EXPECT_EQ(pairs[0].receiver, "rec/box-1/" + c.seq + "/000010");
}

TEST(AnnotateCli, TriangulationBaselineAndAdamReference) {
  const Capture& c = capture();
  const std::string seq = c.cap + "/" + c.seq;
  auto run = run_oakink("annotate fit --capture " + seq + " --out " + c.dir + "/tri --triangulate-only --no-progress");
  ASSERT_EQ(run.code, 0) << run.err;
  run = run_oakink("annotate eval --truth " + seq + " --fit " + c.dir + "/tri --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const json t = json::parse(run.out)["overall"];
  EXPECT_TRUE(t["mpvpe_mm"].is_null());  // no hand model
  EXPECT_LT(t["mpjpe_mm"].get<double>(), 10.0);
  run = run_oakink("annotate fit --capture " + seq + " --out " + c.dir + "/adam --solver adam --no-layout --no-progress");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_FALSE(fs::exists(c.dir + "/adam/oakink_image"));
  run = run_oakink("annotate eval --truth " + seq + " --fit " + c.dir + "/adam --json");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_LT(json::parse(run.out)["overall"]["mpjpe_mm"].get<double>(), 12.0);
}

TEST(AnnotateCli, BadInputIsRefusedAndNothingIsWritten) {
  const Capture& c = capture();
  // Not temp_dir() again: run alone (as ctest runs each test), capture() made its files in
  // this test's temporary folder, which a second temp_dir() would empty.
  const std::string dir = c.dir + "/bad";
  fs::create_directories(dir);
  const std::string seq = c.cap + "/" + c.seq;
  // A camera whose keypoint folder is missing.
  fs::copy(seq + "/keypoints", dir + "/kp", fs::copy_options::recursive);
  fs::remove_all(dir + "/kp/south_east_color");
  auto run = run_oakink("annotate fit --cameras " + c.cap + "/cameras --keypoints " + dir + "/kp --out " + dir +
                        "/out1 --no-progress");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("south_east_color"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir + "/out1"));
  // A keypoint array of the wrong length names the file and the field.
  fs::copy(seq + "/keypoints/south_east_color", dir + "/kp/south_east_color", fs::copy_options::recursive);
  std::ofstream(dir + "/kp/north_east_color/000004.json")
      << R"({"people": [{"hand_right_keypoints_2d": [1, 2, 0.5, 3, 4]}]})";
  run = run_oakink("annotate fit --cameras " + c.cap + "/cameras --keypoints " + dir + "/kp --out " + dir +
                   "/out2 --no-progress");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("000004.json"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("hand_right_keypoints_2d"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir + "/out2"));
  // A mask of the wrong size.
  fs::copy(seq + "/keypoints/north_east_color/000004.json", dir + "/kp/north_east_color/000004.json",
           fs::copy_options::overwrite_existing);
  fs::copy(seq + "/masks", dir + "/masks", fs::copy_options::recursive);
  fs::copy(seq + "/masks/north_east_color/000000.png", dir + "/small.png");
  run = run_oakink("render " + seq + "/object.obj -o " + dir + "/masks/north_west_color/000003.png --size 64");
  ASSERT_EQ(run.code, 0) << run.err;
  run = run_oakink("annotate fit --cameras " + c.cap + "/cameras --keypoints " + dir + "/kp --masks " + dir +
                   "/masks --out " + dir + "/out3 --no-progress");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("000003.png"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir + "/out3"));
  // Object poses that do not match the frames.
  std::ofstream(dir + "/poses.json") << R"({"frames": [{"frame": 0, "T_world_object": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})";
  run = run_oakink("annotate fit --cameras " + c.cap + "/cameras --keypoints " + dir + "/kp --object " + seq +
                   "/object.obj --object-poses " + dir + "/poses.json --out " + dir + "/out4 --no-progress");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("1 object poses for 12 keypoint frames"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir + "/out4"));
}

}  // namespace
