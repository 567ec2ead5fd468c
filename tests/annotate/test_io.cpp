// Capture file readers and writers: EasyMocap's YAML cameras (as EasyMocap and OpenCV write
// them), cameras.json, OpenPose / COCO-WholeBody / plain keypoints, keypoint folders, masks;
// every bad file gives an error naming the file and the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "oakink/annotate/io.hpp"
#include "oakink/annotate/mocap.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/repo/importers.hpp"
#include "annotate_testing.hpp"
#include "testing/testing.hpp"

using namespace oakink::annotate;
using ::testing::AllOf;
using ::testing::HasSubstr;
namespace fs = std::filesystem;
using annotate_testing::error_of;
using annotate_testing::fixture;
using annotate_testing::write_text;

namespace {

std::string easymocap(const std::string& name) { return fixture("easymocap/" + name); }



double max_abs(const Eigen::MatrixXd& a) { return a.cwiseAbs().maxCoeff(); }

// A camera with values no decimal writes exactly.
CaptureCamera odd_camera(const std::string& name, double s) {
  CaptureCamera c;
  c.name = name;
  c.K << 1000 + s / 3, 0.1 / 7, 424 + s / 9, 0, 1001 + s / 11, 240 - s / 13, 0, 0, 1;
  c.dist = {-0.1 * s / 3, 0.01 / 7, 1e-3 / 9, -1e-3 / 11, 1e-4 / 13};
  c.R = Eigen::AngleAxisd(0.3 + s, Eigen::Vector3d(1, -2, 0.5 + s).normalized()).toRotationMatrix();
  c.T = Vec3(0.1 / 3, -0.2 / 7 + s, 1.0 + s / 17);
  c.width = 848;
  c.height = 480;
  return c;
}

}  // namespace

// ---- EasyMocap YAML ----

TEST(EasyMocapCameras, ReadsWhatEasyMocapAndOpenCvWrite) {
  const auto cams = read_easymocap_cameras(easymocap("intri.yml"), easymocap("extri.yml"), Eigen::Vector2i(800, 600));
  ASSERT_EQ(cams.size(), 3u);
  EXPECT_EQ(cams[0].name, "01");
  EXPECT_EQ(cams[1].name, "02");
  EXPECT_EQ(cams[2].name, "03");
  // 01: EasyMocap's writer ({:.6f} on one line).
  EXPECT_EQ(cams[0].K(0, 0), 1000.5);
  EXPECT_EQ(cams[0].K(1, 1), 1001.25);
  EXPECT_EQ(cams[0].K(0, 2), 424.0);
  EXPECT_EQ(cams[0].K(1, 2), 240.0);
  EXPECT_EQ(cams[0].dist[0], -0.12);
  EXPECT_EQ(cams[0].dist[3], -0.0005);
  EXPECT_EQ(cams[0].width, 848);
  EXPECT_EQ(cams[0].height, 480);
  EXPECT_LT(max_abs(cams[0].R - rodrigues_to_matrix(Vec3(0.1, -0.2, 0.05))), 1e-15);
  EXPECT_EQ(cams[0].T, Vec3(0.05, -0.1, 0.9));
  // 02: OpenCV's writer (data wrapped over lines, "612.", "-0.", D_ instead of dist_, 5x1).
  EXPECT_EQ(cams[1].K(0, 0), 612.0);
  EXPECT_EQ(cams[1].K(0, 2), 320.5);
  EXPECT_EQ(cams[1].K(2, 2), 1.0);
  for (double d : cams[1].dist) EXPECT_EQ(d, 0.0);
  EXPECT_EQ(cams[1].width, 640);
  EXPECT_LT(max_abs(cams[1].R - rodrigues_to_matrix(Vec3(-0.3, 0.4, 1.2))), 1e-15);
  EXPECT_EQ(cams[1].T, Vec3(-0.2, 0.05, 1.1));
  // 03: no H_ / W_, so the default size; R_ of zeros ("-0.").
  EXPECT_EQ(cams[2].width, 800);
  EXPECT_EQ(cams[2].height, 600);
  EXPECT_EQ(cams[2].R, Eigen::Matrix3d::Identity());
  EXPECT_EQ(cams[2].T, Vec3(0, 0, 1.5));
}

TEST(EasyMocapCameras, LfLineEndingsReadTheSame) {
  const std::string dir = oakink::testing::temp_dir();
  for (const char* name : {"intri.yml", "extri.yml"}) {
    std::string text = oakink::testing::read_text(easymocap(name));
    std::erase(text, '\r');
    write_text(dir + "/" + name, text);
  }
  const auto a = read_easymocap_cameras(easymocap("intri.yml"), easymocap("extri.yml"), Eigen::Vector2i(800, 600));
  const auto b = read_cameras(dir, Eigen::Vector2i(800, 600));
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(b[i].K, a[i].K);
    EXPECT_EQ(b[i].R, a[i].R);
    EXPECT_EQ(b[i].T, a[i].T);
  }
}

TEST(EasyMocapCameras, MissingImageSizeAsksForIt) {
  EXPECT_THAT(error_of<oakink::InvalidInputError>(
                  [] { read_easymocap_cameras(easymocap("intri.yml"), easymocap("extri.yml")); }),
              AllOf(HasSubstr("intri.yml"), HasSubstr("camera '03'"), HasSubstr("H_03")));
}

TEST(EasyMocapCameras, BadFilesNameTheFileAndTheField) {
  const Eigen::Vector2i size(800, 600);
  EXPECT_THAT(error_of<oakink::InvalidInputError>(
                  [&] { read_easymocap_cameras(easymocap("intri.yml"), easymocap("extri_missing_r.yml"), size); }),
              AllOf(HasSubstr("extri_missing_r.yml: camera '02' listed in intri.yml has no R_02")));
  EXPECT_THAT(error_of<oakink::InvalidInputError>(
                  [&] { read_easymocap_cameras(easymocap("intri_bad_k.yml"), easymocap("extri.yml"), size); }),
              AllOf(HasSubstr("intri_bad_k.yml"), HasSubstr("K_01 is 2x3, expected 3x3")));
  EXPECT_THAT(error_of<oakink::InvalidInputError>(
                  [&] { read_easymocap_cameras(easymocap("intri.yml"), easymocap("extri_nan.yml"), size); }),
              AllOf(HasSubstr("extri_nan.yml"), HasSubstr("T_01.data[1] is not finite")));
  EXPECT_THAT(error_of<oakink::IOError>(
                  [&] { read_easymocap_cameras(easymocap("intri.yml"), easymocap("no_such_extri.yml"), size); }),
              HasSubstr("no_such_extri.yml"));
}

TEST(EasyMocapCameras, MalformedEntries) {
  const std::string dir = oakink::testing::temp_dir();
  const std::string extri = easymocap("extri.yml");
  const std::string head = "%YAML:1.0\r\n---\r\nnames:\r\n  - \"01\"\r\n";
  const std::string K = "K_01: !!opencv-matrix\r\n  rows: 3\r\n  cols: 3\r\n  dt: d\r\n";
  const std::string rest =
      "dist_01: !!opencv-matrix\r\n  rows: 1\r\n  cols: 5\r\n  dt: d\r\n  data: [0, 0, 0, 0, 0]\r\n"
      "H_01: 480\r\nW_01: 848\r\n";
  auto intri = [&](const std::string& name, const std::string& text) {
    write_text(dir + "/" + name, text);
    return dir + "/" + name;
  };
  const std::string count = intri("count.yml", head + K + "  data: [1., 0., 2., 0., 1., 2., 0., 0.]\r\n" + rest);
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_easymocap_cameras(count, extri); }),
              AllOf(HasSubstr("count.yml"), HasSubstr("K_01 has 8 data values")));
  const std::string word = intri("word.yml", head + K + "  data: [1., 0., abc, 0., 1., 2., 0., 0., 1.]\r\n" + rest);
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_easymocap_cameras(word, extri); }),
              AllOf(HasSubstr("word.yml"), HasSubstr("K_01.data[2] is not a number ('abc')")));
  const std::string no_names =
      intri("no_names.yml", "%YAML:1.0\r\n---\r\n" + K + "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\r\n");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_easymocap_cameras(no_names, extri); }),
              AllOf(HasSubstr("no_names.yml"), HasSubstr("'names'")));
  const std::string no_dist = intri("no_dist.yml", head + K + "  data: [1000, 0, 400, 0, 1000, 300, 0, 0, 1]\r\n");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_easymocap_cameras(no_dist, extri); }),
              AllOf(HasSubstr("no_dist.yml"), HasSubstr("dist_01")));
  const std::string broken = intri("broken.yml", head + "K_01: [1, 2\r\n");
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_easymocap_cameras(broken, extri); }),
              AllOf(HasSubstr("broken.yml"), HasSubstr("not valid YAML")));
  // A matrix K that is not [fx s cx; 0 fy cy; 0 0 1]: CaptureCamera's validate names the camera.
  const std::string skew = intri("skew.yml", head + K + "  data: [1000, 0, 400, 0, 1000, 300, 0, 0, 2]\r\n" + rest);
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_easymocap_cameras(skew, extri); }),
              AllOf(HasSubstr("skew.yml"), HasSubstr("'01'"), HasSubstr("K")));
}

TEST(EasyMocapCameras, WriteThenReadWithinTheWritersPrecision) {
  const std::vector<CaptureCamera> cams = {odd_camera("north_east_color", 0.1), odd_camera("02", 0.2)};
  const std::string dir = oakink::testing::temp_dir() + "/calib";
  write_easymocap_cameras(dir, cams);
  const std::string text = oakink::testing::read_text(dir + "/intri.yml");
  EXPECT_EQ(text.rfind("%YAML:1.0\r\n---\r\nnames:\r\n  - \"north_east_color\"\r\n", 0), 0u);
  EXPECT_THAT(text, HasSubstr("K_02: !!opencv-matrix\r\n  rows: 3\r\n  cols: 3\r\n  dt: d\r\n  data: [1000.066667, "));
  EXPECT_THAT(text, HasSubstr("H_02: 480\r\nW_02: 848\r\n"));
  EXPECT_THAT(oakink::testing::read_text(dir + "/extri.yml"),
              AllOf(HasSubstr("R_02: "), HasSubstr("Rot_02: "), HasSubstr("T_02: ")));
  const auto back = read_easymocap_cameras(dir + "/intri.yml", dir + "/extri.yml");
  ASSERT_EQ(back.size(), cams.size());
  for (std::size_t i = 0; i < cams.size(); ++i) {
    EXPECT_EQ(back[i].name, cams[i].name);
    EXPECT_LE(max_abs(back[i].K - cams[i].K), 5e-7);  // {:.6f}: half a unit of the last digit
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(back[i].dist[std::size_t(k)], cams[i].dist[std::size_t(k)], 5e-7);
    EXPECT_LE(max_abs(back[i].T - cams[i].T), 5e-7);
    // R from the rounded Rodrigues vector: |dr| <= sqrt(3) * 5e-7 moves R by about as much.
    EXPECT_LE(max_abs(back[i].R - cams[i].R), 2e-6);
    EXPECT_EQ(back[i].width, 848);
    EXPECT_EQ(back[i].height, 480);
  }
}

TEST(EasyMocapCameras, WriterRefusesNamesThatAreNotKeys) {
  const std::string dir = oakink::testing::temp_dir();
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { write_easymocap_cameras(dir, {odd_camera("cam 1", 0.1)}); }),
              HasSubstr("'cam 1'"));
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] {
                write_easymocap_cameras(dir, {odd_camera("a", 0.1), odd_camera("a", 0.2)});
              }),
              HasSubstr("'a' given twice"));
}

// ---- cameras.json ----

TEST(CamerasJson, RoundTripIsExact) {
  const std::vector<CaptureCamera> cams = {odd_camera("north_east_color", 0.1), odd_camera("south_west_color", 0.7)};
  const std::string path = oakink::testing::temp_dir() + "/cameras.json";
  write_cameras_json(path, cams);
  const auto back = read_cameras_json(path);
  ASSERT_EQ(back.size(), cams.size());
  for (std::size_t i = 0; i < cams.size(); ++i) {
    EXPECT_EQ(back[i].name, cams[i].name);
    EXPECT_EQ(back[i].K, cams[i].K);
    EXPECT_EQ(back[i].dist, cams[i].dist);
    EXPECT_EQ(back[i].R, cams[i].R);
    EXPECT_EQ(back[i].T, cams[i].T);
    EXPECT_EQ(back[i].width, cams[i].width);
    EXPECT_EQ(back[i].height, cams[i].height);
  }
}

TEST(CamerasJson, BadFieldsAreNamed) {
  const std::string dir = oakink::testing::temp_dir();
  const std::string K = "\"K\": [[1000, 0, 400], [0, 1000, 300], [0, 0, 1]]";
  const std::string T = "\"T_cam_world\": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]]";
  auto file = [&](const std::string& name, const std::string& cam) {
    write_text(dir + "/" + name, "{\"cameras\": [" + cam + "]}");
    return dir + "/" + name;
  };
  const std::string ok = file("ok.json", "{\"name\": \"a\", " + K + ", " + T + ", \"width\": 800, \"height\": 600}");
  EXPECT_EQ(read_cameras_json(ok)[0].dist, (std::array<double, 5>{}));  // "dist" absent = none
  const std::string short_T = file("short.json", "{\"name\": \"a\", " + K +
                                                     ", \"T_cam_world\": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 1]], "
                                                     "\"width\": 800, \"height\": 600}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_cameras_json(short_T); }),
              AllOf(HasSubstr("short.json"), HasSubstr("cameras[0].T_cam_world has 12 values")));
  const std::string no_width = file("no_width.json", "{\"name\": \"a\", " + K + ", " + T + ", \"height\": 600}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_cameras_json(no_width); }),
              AllOf(HasSubstr("no_width.json"), HasSubstr("cameras[0].width")));
  const std::string cam = "{\"name\": \"a\", " + K + ", " + T + ", \"width\": 800, \"height\": 600}";
  const std::string twice = file("twice.json", cam + ", " + cam);
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_cameras_json(twice); }),
              AllOf(HasSubstr("twice.json"), HasSubstr("cameras[1].name 'a' is given twice")));
}

TEST(ReadCameras, FolderOrEitherFile) {
  const Eigen::Vector2i size(800, 600);
  EXPECT_EQ(read_cameras(fixture("easymocap"), size).size(), 3u);
  EXPECT_EQ(read_cameras(easymocap("extri.yml"), size).size(), 3u);  // finds intri.yml beside it
  const std::string dir = oakink::testing::temp_dir();
  write_cameras_json(dir + "/cameras.json", {odd_camera("a", 0.1)});
  EXPECT_EQ(read_cameras(dir)[0].name, "a");
  EXPECT_EQ(read_cameras(dir + "/cameras.json")[0].name, "a");
  fs::create_directories(dir + "/empty");
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_cameras(dir + "/empty"); }),
              AllOf(HasSubstr("empty"), HasSubstr("intri.yml")));
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_cameras(dir + "/missing.json"); }), HasSubstr("missing.json"));
}

// ---- Keypoints ----

TEST(Keypoints, OpenPoseFirstPersonWithTheHand) {
  const HandKeypoints right = read_keypoints_file(fixture("openpose.json"), oakink::hand::Side::Right);
  const HandKeypoints left = read_keypoints_file(fixture("openpose.json"), oakink::hand::Side::Left);
  ASSERT_TRUE(right.any());
  ASSERT_TRUE(left.any());
  EXPECT_EQ(right.uvc(3, 0), 500 + 3.5 * 3);  // person 1 (person 0's right hand is 63 zeros)
  EXPECT_EQ(right.uvc(3, 1), 250 - 2.25 * 3);
  EXPECT_EQ(right.uvc(20, 2), 0.5);
  EXPECT_EQ(left.uvc(0, 0), 100);  // person 0
  EXPECT_EQ(left.uvc(20, 2), 0.75);
  EXPECT_EQ(read_keypoints_file(fixture("openpose.json"), oakink::hand::Side::Right, KeypointFormat::OpenPose).uvc,
            right.uvc);
}

TEST(Keypoints, CocoWholeBodyHandRanges) {
  const HandKeypoints right = read_keypoints_file(fixture("coco_wholebody.json"), oakink::hand::Side::Right);
  const HandKeypoints left = read_keypoints_file(fixture("coco_wholebody.json"), oakink::hand::Side::Left);
  EXPECT_EQ(right.uvc(0, 0), 600);  // points 112-132
  EXPECT_EQ(right.uvc(20, 1), 120 - 2.25 * 20);
  EXPECT_EQ(right.uvc(0, 2), 0.8);
  EXPECT_EQ(right.uvc(4, 2), 1.0);  // a score of 1.02 read as 1
  EXPECT_EQ(left.uvc(0, 0), 200);   // points 91-111
  EXPECT_EQ(left.uvc(0, 2), 0.9);
  // mmpose's 133 x (x, y) with keypoint_scores, as a bare instance.
  std::string kp, sc;
  for (int k = 0; k < 133; ++k) {
    if (k) kp += ", ", sc += ", ";
    kp += "[";
    kp += std::to_string(k);
    kp += ", ";
    kp += std::to_string(2 * k);
    kp += "]";
    sc += k >= 112 ? "0.25" : "0.5";
  }
  const std::string path = oakink::testing::temp_dir() + "/mmpose.json";
  write_text(path, "{\"keypoints\": [" + kp + "], \"keypoint_scores\": [" + sc + "]}");
  const HandKeypoints m = read_keypoints_file(path, oakink::hand::Side::Right);
  EXPECT_EQ(m.uvc(1, 0), 113);
  EXPECT_EQ(m.uvc(1, 1), 226);
  EXPECT_EQ(m.uvc(1, 2), 0.25);
}

TEST(Keypoints, PlainForms) {
  const HandKeypoints right = read_keypoints_file(fixture("plain.json"), oakink::hand::Side::Right);
  EXPECT_EQ(right.uvc(2, 0), 327.0);
  EXPECT_EQ(right.uvc(2, 2), 1.0);
  EXPECT_FALSE(read_keypoints_file(fixture("plain.json"), oakink::hand::Side::Left).any());  // "left": null
  const std::string dir = oakink::testing::temp_dir();
  std::string rows;
  for (int j = 0; j < 21; ++j) rows += (j ? ", " : "") + std::string("[") + std::to_string(10 + j) + ", 20, 0.5]";
  write_text(dir + "/side.json", "{\"side\": \"left\", \"keypoints\": [" + rows + "]}");
  EXPECT_EQ(read_keypoints_file(dir + "/side.json", oakink::hand::Side::Left).uvc(5, 0), 15);
  EXPECT_FALSE(read_keypoints_file(dir + "/side.json", oakink::hand::Side::Right).any());
  write_text(dir + "/annots.json", "{\"annots\": [{\"personID\": 0, \"handr2d\": [" + rows + "]}]}");  // EasyMocap
  EXPECT_EQ(read_keypoints_file(dir + "/annots.json", oakink::hand::Side::Right).uvc(20, 0), 30);
}

TEST(Keypoints, BadFilesNameTheFileAndTheField) {
  EXPECT_THAT(error_of<oakink::InvalidInputError>(
                  [] { read_keypoints_file(fixture("openpose_short.json"), oakink::hand::Side::Right); }),
              AllOf(HasSubstr("openpose_short.json"), HasSubstr("people[1].hand_right_keypoints_2d has 60 values")));
  // The left hands of that file are fine.
  EXPECT_TRUE(read_keypoints_file(fixture("openpose_short.json"), oakink::hand::Side::Left).any());
  EXPECT_THAT(error_of<oakink::InvalidInputError>(
                  [] { read_keypoints_file(fixture("plain_nan.json"), oakink::hand::Side::Right); }),
              AllOf(HasSubstr("plain_nan.json"), HasSubstr("keypoints holds NaN or null at value 22")));
  const std::string dir = oakink::testing::temp_dir();
  write_text(dir + "/what.json", "{\"hands\": []}");
  EXPECT_THAT(
      error_of<oakink::InvalidInputError>([&] { read_keypoints_file(dir + "/what.json", oakink::hand::Side::Right); }),
      AllOf(HasSubstr("what.json"), HasSubstr("unknown keypoint layout")));
  std::string rows;
  for (int j = 0; j < 21; ++j) rows += (j ? ", " : "") + std::string(j == 4 ? "[1, 2, -0.5]" : "[1, 2, 0.5]");
  write_text(dir + "/negative.json", "{\"right\": [" + rows + "]}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>(
                  [&] { read_keypoints_file(dir + "/negative.json", oakink::hand::Side::Right); }),
              AllOf(HasSubstr("negative.json: right"), HasSubstr("joint 4 has a negative confidence")));
  write_text(dir + "/broken.json", "{\"right\": [1, 2");
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_keypoints_file(dir + "/broken.json", oakink::hand::Side::Right); }),
              AllOf(HasSubstr("broken.json"), HasSubstr("not valid JSON")));
  EXPECT_THAT(error_of<oakink::InvalidInputError>([] {
                read_keypoints_file(fixture("plain.json"), oakink::hand::Side::Right, KeypointFormat::OpenPose);
              }),
              AllOf(HasSubstr("plain.json"), HasSubstr("\"people\"")));
}

TEST(Keypoints, OpenPoseWriteThenRead) {
  HandKeypoints h;
  for (int j = 0; j < 21; ++j) h.uvc.row(j) << 100.0 / (j + 3), 200.0 / (j + 7), (j % 4) / 3.0;
  const std::string path = oakink::testing::temp_dir() + "/000000_keypoints.json";
  write_openpose_json(path, &h, nullptr);
  EXPECT_EQ(read_keypoints_file(path, oakink::hand::Side::Right).uvc, h.uvc);
  EXPECT_FALSE(read_keypoints_file(path, oakink::hand::Side::Left).any());  // 63 zeros
}

TEST(Keypoints, FoldersUnionOfFramesInNumberOrder) {
  const std::string dir = oakink::testing::temp_dir();
  HandKeypoints h;
  h.uvc.col(2).setConstant(1);
  for (const char* f : {"a/1", "a/2", "a/10", "b/2", "b/10", "b/11"}) {
    fs::create_directories(fs::path(dir + "/" + f).parent_path());
    h.uvc(0, 0) = double(std::hash<std::string>{}(f) % 1000);
    write_openpose_json(dir + "/" + f + ".json", &h, nullptr);
  }
  write_text(dir + "/a/notes.txt", "not a frame");
  const KeypointFrames k = read_keypoint_folders(dir, {"b", "a"}, oakink::hand::Side::Right);
  EXPECT_EQ(k.cameras, (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(k.frames, (std::vector<std::string>{"1", "2", "10", "11"}));
  ASSERT_EQ(k.views.size(), 4u);
  EXPECT_FALSE(k.views[0][0].any());  // b has no frame 1
  EXPECT_TRUE(k.views[0][1].any());
  EXPECT_EQ(k.views[2][1].uvc(0, 0), double(std::hash<std::string>{}("a/10") % 1000));
  EXPECT_FALSE(k.views[3][1].any());  // a has no frame 11
  EXPECT_THAT(error_of<oakink::IOError>([&] {
                read_keypoint_folders(dir, {"a", "c"}, oakink::hand::Side::Right);
              }),
              AllOf(HasSubstr(dir), HasSubstr("camera 'c'")));
}

// ---- Masks ----

TEST(Masks, ReadBinaryAbsentAndWrongSize) {
  const std::string dir = oakink::testing::temp_dir();
  oakink::render::Image png(4, 3, 1, 0);
  png.data[1] = 7;
  png.data[5] = 255;
  fs::create_directories(dir + "/01");
  oakink::render::write_png(dir + "/01/000003.png", png);
  CaptureCamera cam;
  cam.name = "01";
  cam.width = 4;
  cam.height = 3;
  const oakink::render::Image mask = read_mask(dir, cam, "000003");
  ASSERT_EQ(mask.channels, 1);
  EXPECT_EQ(mask.data[0], 0);
  EXPECT_EQ(mask.data[1], 255);  // any non-zero value is foreground
  EXPECT_EQ(mask.data[5], 255);
  EXPECT_TRUE(read_mask(dir, cam, "000004").empty());
  cam.width = 8;
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_mask(dir, cam, "000003"); }),
              AllOf(HasSubstr("000003.png"), HasSubstr("4x3"), HasSubstr("camera '01' is 8x3")));
}

namespace {

TEST(Keypoints, PersonPicksOneOfTwoPeople) {
  // A handover: two people, both with right hands; --person picks one.
  const std::string path = oakink::testing::temp_dir() + "/two.json";
  std::string a = "[", b = "[";
  for (int k = 0; k < 21; ++k) {
    if (k) a += ", ", b += ", ";
    a += std::to_string(10 + k) + ", 5, 0.9";
    b += std::to_string(400 + k) + ", 7, 0.8";
  }
  a += "]", b += "]";
  std::ofstream(path) << "{\"people\": [{\"hand_right_keypoints_2d\": " << a << "}, {\"hand_right_keypoints_2d\": " << b
                      << "}]}";
  using oakink::annotate::read_keypoints_file;
  EXPECT_EQ(read_keypoints_file(path, oakink::hand::Side::Right).uvc(0, 0), 10);
  EXPECT_EQ(read_keypoints_file(path, oakink::hand::Side::Right, oakink::annotate::KeypointFormat::Auto, 0).uvc(0, 0), 10);
  EXPECT_EQ(read_keypoints_file(path, oakink::hand::Side::Right, oakink::annotate::KeypointFormat::Auto, 1).uvc(3, 0), 403);
  EXPECT_FALSE(read_keypoints_file(path, oakink::hand::Side::Right, oakink::annotate::KeypointFormat::Auto, 2).any());
}

}  // namespace

// A number beyond double (found by fuzzing the keypoint reader, fuzz/fuzz_capture.cpp) made
// the JSON library throw out_of_range, which the readers did not catch: the library's raw
// exception escaped instead of a refusal naming the file. Every JSON reader of outside input
// now turns every JSON library error into an IOError naming the file.
TEST(CaptureFiles, NumbersBeyondDoubleAreARefusalNamingTheFile) {
  const std::string found = fixture("fuzz/keypoints-number-overflow.json");
  using oakink::IOError;
  EXPECT_THAT(error_of<IOError>([&] { read_keypoints_file(found, oakink::hand::Side::Right); }),
              AllOf(HasSubstr("keypoints-number-overflow.json"), HasSubstr("not valid JSON")));
  const std::string t = oakink::testing::temp_dir();
  write_text(t + "/cameras.json", "{\"cameras\": [{\"name\": \"a\", \"K\": [[1e999]]}]}");
  EXPECT_THAT(error_of<IOError>([&] { read_cameras_json(t + "/cameras.json"); }), HasSubstr(t + "/cameras.json"));
  // A whole float beyond int's range as an image size was converted to int (undefined).
  write_text(t + "/big.json",
             "{\"cameras\": [{\"name\": \"a\", \"K\": [[600, 0, 424], [0, 600, 240], [0, 0, 1]], "
             "\"T_cam_world\": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]], \"width\": 1e30, \"height\": 480}]}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_cameras_json(t + "/big.json"); }), HasSubstr("width must be a positive integer"));
  write_text(t + "/markers.json", "{\"markers\": [1e999]}");
  EXPECT_THAT(error_of<IOError>([&] { oakink::annotate::read_markers_json(t + "/markers.json"); }), HasSubstr(t + "/markers.json"));
  write_text(t + "/params.json", "{\"pose\": [1e999]}");
  const oakink::hand::HandModel hand = oakink::hand::open_hand();
  EXPECT_THAT(error_of<IOError>([&] { oakink::hand::read_hand_params(hand, t + "/params.json"); }), HasSubstr(t + "/params.json"));
  write_text(t + "/m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write_text(t + "/m.json", "{\"category\": \"mug\", \"scale\": 1e999}");
  EXPECT_THAT(error_of<IOError>([&] {
                oakink::repo::read_user_object(t + "/m.obj", t + "/m.json", oakink::oak::Vocabulary::builtin());
              }),
              HasSubstr(t + "/m.json"));
}
