// MoCap object poses: marker sets, the long and Motive CSVs (mm read as metres, missing
// cells NaN), the rigid fit (exact recovery, outlier rejection, never a reflection), the
// MoCap-to-world transform and per-frame object poses.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "oakink/annotate/mocap.hpp"
#include "oakink/core/errors.hpp"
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

// SplitMix64 uniforms in [-1, 1): the same draws on every standard library.
struct Draws {
  std::uint64_t x;
  double next() {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return double(z >> 11) * 0x1.0p-52 - 1.0;
  }
  Eigen::Vector3d vec(double scale) { return scale * Eigen::Vector3d(next(), next(), next()); }
};

Eigen::Matrix4d rigid(const Eigen::Vector3d& rodrigues, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(rodrigues.norm(), rodrigues.normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

Eigen::Vector3d apply(const Eigen::Matrix4d& T, const Eigen::Vector3d& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

double max_abs(const Eigen::MatrixXd& a) { return a.cwiseAbs().maxCoeff(); }

// The fixtures' object pose in frame f (mm in the files, metres here).
Eigen::Matrix4d fixture_pose(int f) {
  return rigid(Eigen::Vector3d(0.1 * f, 0.2, -0.3 + 0.05 * f), Eigen::Vector3d(0.1 + 0.01 * f, -0.05, 0.7));
}

}  // namespace

// ---- Rigid fit ----

TEST(FitRigid, RecoversARandomTransformExactly) {
  Draws d{7};
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix4d truth = rigid(d.vec(3.0), d.vec(2.0));
    std::vector<Eigen::Vector3d> model, observed;
    std::vector<double> weights;
    for (int i = 0; i < 3 + trial % 6; ++i) {
      model.push_back(d.vec(0.1));
      observed.push_back(apply(truth, model.back()));
      weights.push_back(0.5 + 0.5 * d.next());
    }
    for (const auto& w : {std::vector<double>{}, weights}) {
      const RigidFit fit = fit_rigid(model, observed, w);
      ASSERT_TRUE(fit.ok) << fit.why;
      EXPECT_LT(max_abs(fit.T - truth), 1e-12) << "trial " << trial;
      EXPECT_LT(fit.rms_m, 1e-12);
      EXPECT_EQ(fit.inliers, int(model.size()));
    }
  }
}

TEST(FitRigid, DropsOneGrossOutlier) {
  Draws d{11};
  const Eigen::Matrix4d truth = rigid(Eigen::Vector3d(0.4, -1.1, 0.7), Eigen::Vector3d(0.3, 0.1, 1.2));
  std::vector<Eigen::Vector3d> model, observed;
  for (int i = 0; i < 8; ++i) {
    model.push_back(d.vec(0.08));
    observed.push_back(apply(truth, model.back()));
  }
  observed[3] += Eigen::Vector3d(0.05, -0.03, 0.02);  // a swapped or ghost marker, 6 cm off
  const RigidFit fit = fit_rigid(model, observed);
  ASSERT_TRUE(fit.ok) << fit.why;
  EXPECT_FALSE(fit.inlier[3]);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(fit.inlier[std::size_t(i)], i != 3) << i;
  EXPECT_EQ(fit.inliers, 7);
  EXPECT_LT(max_abs(fit.T - truth), 1e-9);
  EXPECT_LT(fit.rms_m, 1e-9);
}

TEST(FitRigid, TooFewMarkersSaysWhy) {
  const std::vector<Eigen::Vector3d> model = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}};
  std::vector<Eigen::Vector3d> observed = model;
  observed[1] = Eigen::Vector3d::Constant(std::nan(""));  // not seen
  const RigidFit fit = fit_rigid(model, observed);
  EXPECT_FALSE(fit.ok);
  EXPECT_THAT(fit.why, HasSubstr("2 usable markers, fewer than 3"));
  EXPECT_FALSE(fit.inlier[1]);
  EXPECT_FALSE(fit_rigid({model[0], model[2]}, {model[0], model[2]}).ok);
  EXPECT_FALSE(fit_rigid(model, model, {1, 0, 1}).ok);  // zero weight = skipped
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0, 0}};
  EXPECT_THAT(fit_rigid(line, line).why, HasSubstr("collinear"));
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { fit_rigid(model, line); }), HasSubstr("3 model points but 4"));
}

TEST(FitRigid, NeverAReflection) {
  Draws d{5};
  auto check_rotation = [](const RigidFit& fit) {
    const Eigen::Matrix3d R = fit.T.topLeftCorner<3, 3>();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT(max_abs(R.transpose() * R - Eigen::Matrix3d::Identity()), 1e-12);
  };
  // Mirrored: the observed points are the model's mirror image; the best rotation, not the mirror.
  std::vector<Eigen::Vector3d> model, mirrored;
  for (int i = 0; i < 6; ++i) {
    model.push_back(d.vec(0.1));
    mirrored.push_back(Eigen::Vector3d(model.back().x(), model.back().y(), -model.back().z()));
  }
  RigidFitOptions keep_all;
  keep_all.outlier_m = INFINITY;
  const RigidFit m = fit_rigid(model, mirrored, {}, keep_all);
  ASSERT_TRUE(m.ok) << m.why;
  check_rotation(m);
  EXPECT_GT(m.rms_m, 1e-3);  // a mirror image is not reachable by a rotation
  // Coplanar (z = 0): H has rank 2 and the uncorrected SVD answer can be a reflection; the
  // plain rotation and the in-plane mirror (= a half turn about y) are both recovered exactly.
  std::vector<Eigen::Vector3d> planar, moved, flipped;
  const Eigen::Matrix4d truth = rigid(Eigen::Vector3d(0.3, 0.9, -0.4), Eigen::Vector3d(0.2, 0.0, 0.8));
  for (int i = 0; i < 5; ++i) {
    planar.push_back(Eigen::Vector3d(0.1 * d.next(), 0.1 * d.next(), 0.0));
    moved.push_back(apply(truth, planar.back()));
    flipped.push_back(Eigen::Vector3d(-planar.back().x(), planar.back().y(), 0.0));
  }
  const RigidFit p = fit_rigid(planar, moved);
  ASSERT_TRUE(p.ok) << p.why;
  check_rotation(p);
  EXPECT_LT(max_abs(p.T - truth), 1e-12);
  const RigidFit f = fit_rigid(planar, flipped);
  ASSERT_TRUE(f.ok) << f.why;
  check_rotation(f);
  EXPECT_LT(f.rms_m, 1e-12);
}

// ---- Marker sets ----

TEST(Markers, JsonInMillimetresReadInMetresAndRoundTrip) {
  const MarkerSet set = read_markers_json(fixture("markers.json"));
  EXPECT_EQ(set.names, (std::vector<std::string>{"M1", "M2", "M3", "M4"}));  // the file's order
  EXPECT_EQ(set.object_m[0], Eigen::Vector3d(0.03, 0, 0.05));
  EXPECT_EQ(set.object_m[2], Eigen::Vector3d(0, -0.035, 0.11));
  MarkerSet odd;
  odd.names = {"z_last", "a_first"};
  odd.object_m = {Eigen::Vector3d(0.1 / 3, -0.2 / 7, 0.3 / 11), Eigen::Vector3d(1e-3 / 13, 0, -0.05)};
  const std::string path = oakink::testing::temp_dir() + "/markers.json";
  write_markers_json(path, odd);
  const MarkerSet back = read_markers_json(path);
  EXPECT_EQ(back.names, odd.names);
  EXPECT_EQ(back.object_m, odd.object_m);
  write_text(path, "{\"markers\": {\"M1\": [1, 2, 3]}}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_markers_json(path); }),
              AllOf(HasSubstr("markers.json"), HasSubstr("\"unit\"")));
  write_text(path, "{\"unit\": \"mm\", \"markers\": {\"M1\": [1, 2]}}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_markers_json(path); }),
              AllOf(HasSubstr("markers.json: markers.M1 has 2 values")));
}

// ---- Recordings ----

TEST(MocapCsv, LongFormInMillimetres) {
  const MocapRecording rec = read_mocap_csv(fixture("mocap_long.csv"));
  EXPECT_EQ(rec.frames, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(rec.marker_names, (std::vector<std::string>{"wand", "M1", "M2", "M3", "M4"}));
  ASSERT_EQ(rec.positions.size(), 4u);
  EXPECT_LT(max_abs(rec.positions[0][1] - Eigen::Vector3d(0.137855770986, -0.060290083837, 0.743139944108)), 1e-15);
  EXPECT_EQ(rec.positions[0][0], Eigen::Vector3d(1.5e-3, 2.5e-3, 3.5e-3));
  EXPECT_TRUE(rec.positions[1][0].array().isNaN().all());  // wand only in frame 0
  EXPECT_TRUE(rec.positions[1][2].array().isNaN().all());  // no row
  EXPECT_TRUE(rec.positions[2][4].array().isNaN().all());  // empty cells
  EXPECT_TRUE(rec.positions[3][3].array().isNaN().all());
}

TEST(MocapCsv, MotiveWideExportInMillimetres) {
  const MocapRecording rec = read_mocap_csv(fixture("motive_wide.csv"));
  EXPECT_EQ(rec.frames, (std::vector<int>{0, 1, 2, 3}));
  // The rigid body and its "Rigid Body Marker" columns (the solver's model) are skipped.
  EXPECT_EQ(rec.marker_names, (std::vector<std::string>{"mug:M1", "mug:M2", "mug:M3", "mug:M4", "Unlabeled 1001"}));
  EXPECT_LT(max_abs(rec.positions[0][0] - Eigen::Vector3d(0.137855771, -0.060290084, 0.743139944)), 1e-15);
  EXPECT_LT(max_abs(rec.positions[0][4] - Eigen::Vector3d(0.012345678, -0.0005, 1.00025)), 1e-15);
  EXPECT_TRUE(rec.positions[1][2].array().isNaN().all());  // empty cells
  EXPECT_TRUE(rec.positions[2][4].array().isNaN().all());  // the row ends early
  EXPECT_TRUE(rec.positions[3][1].array().isNaN().all());
  EXPECT_TRUE(rec.positions[3][0].allFinite());
}

TEST(MocapCsv, MotiveVariants) {
  const std::string dir = oakink::testing::temp_dir();
  // Labels in the first cells ("Type", "Name", "ID"), metres, no Position row.
  write_text(dir + "/labelled.csv",
             "Format Version,1.21,Take Name,t,Length Units,Meters\n\n"
             "Type,,Marker,Marker,Marker\nName,,a,a,a\nID,,1,1,1\nFrame,Time (Seconds),X,Y,Z\n"
             "0,0.0,0.25,0.5,0.75\n1,0.01,,,\n");
  const MocapRecording m = read_mocap_csv(dir + "/labelled.csv");
  EXPECT_EQ(m.marker_names, (std::vector<std::string>{"a"}));
  EXPECT_EQ(m.positions[0][0], Eigen::Vector3d(0.25, 0.5, 0.75));
  EXPECT_TRUE(m.positions[1][0].array().isNaN().all());
  write_text(dir + "/furlongs.csv",
             "Format Version,1.23,Length Units,Furlongs\n\n,,Marker,Marker,Marker\n"
             ",,a,a,a\n,,1,1,1\n,,Position,Position,Position\nFrame,Time,X,Y,Z\n0,0,1,2,3\n");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_mocap_csv(dir + "/furlongs.csv"); }),
              AllOf(HasSubstr("furlongs.csv"), HasSubstr("Length Units 'Furlongs'")));
  write_text(dir + "/bad_cell.csv",
             "Format Version,1.23,Length Units,Millimeters\n\n,,Marker,Marker,Marker\n"
             ",,a,a,a\n,,1,1,1\n,,Position,Position,Position\nFrame,Time,X,Y,Z\n0,0,1,two,3\n");
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_mocap_csv(dir + "/bad_cell.csv"); }),
              AllOf(HasSubstr("bad_cell.csv line 8"), HasSubstr("a Y is not a number ('two')")));
}

TEST(MocapCsv, LongFormErrorsNameTheLine) {
  const std::string dir = oakink::testing::temp_dir();
  write_text(dir + "/header.csv", "frame,name,x,y,z\n0,M1,1,2,3\n");
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_mocap_csv(dir + "/header.csv"); }),
              AllOf(HasSubstr("header.csv line 1"), HasSubstr("frame,marker,x,y,z")));
  write_text(dir + "/cell.csv", "# unit: mm\nframe,marker,x,y,z\n0,M1,1,2,3\n1,M1,1,z,3\n");
  EXPECT_THAT(error_of<oakink::IOError>([&] { read_mocap_csv(dir + "/cell.csv"); }),
              AllOf(HasSubstr("cell.csv line 4"), HasSubstr("y is not a number ('z')")));
  write_text(dir + "/twice.csv", "frame,marker,x,y,z\n0,M1,1,2,3\n0,M1,1,2,3\n");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_mocap_csv(dir + "/twice.csv"); }),
              AllOf(HasSubstr("twice.csv line 3"), HasSubstr("'M1' appears twice in frame 0")));
}

TEST(MocapCsv, WriteThenRead) {
  MocapRecording rec;
  rec.frames = {3, 4, 9, 10};
  rec.marker_names = {"obj:M1", "M2", "never_seen"};
  const Eigen::Vector3d gap = Eigen::Vector3d::Constant(std::nan(""));
  rec.positions = {{Eigen::Vector3d(0.1 / 3, -0.2 / 7, 1.0 / 11), gap, gap},
                   {Eigen::Vector3d(1e-5 / 3, 2.0, -3.0), Eigen::Vector3d(0.5, 0.25, 0.125), gap},
                   {gap, Eigen::Vector3d(-1.0 / 17, 0, 1e-9), gap},
                   {gap, gap, gap}};  // nothing seen: the frame is kept
  const std::string path = oakink::testing::temp_dir() + "/rec.csv";
  write_mocap_csv(path, rec);
  const MocapRecording back = read_mocap_csv(path);
  EXPECT_EQ(back.frames, rec.frames);
  EXPECT_EQ(back.marker_names, rec.marker_names);
  for (std::size_t f = 0; f < rec.frames.size(); ++f)
    for (std::size_t m = 0; m < 3; ++m) {
      if (rec.positions[f][m].allFinite())
        EXPECT_EQ(back.positions[f][m], rec.positions[f][m]);
      else
        EXPECT_TRUE(back.positions[f][m].array().isNaN().all());
    }
}

// ---- Transforms ----

TEST(Transforms, JsonFormsAndCalibrationPairs) {
  const std::string dir = oakink::testing::temp_dir();
  const Eigen::Matrix4d T = rigid(Eigen::Vector3d(0.1 / 3, -2.0 / 7, 1.0 / 11), Eigen::Vector3d(0.1 / 3, 1.5, -0.2));
  write_transform_json(dir + "/T.json", T, "MoCap to world, from the wand calibration");
  EXPECT_THAT(oakink::testing::read_text(dir + "/T.json"), HasSubstr("wand calibration"));
  EXPECT_EQ(read_transform_json(dir + "/T.json"), T);
  EXPECT_EQ(read_mocap_to_world(dir + "/T.json"), T);
  write_text(dir + "/Rt.json", "{\"R\": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], \"t\": [0.5, 0, 0.25]}");
  Eigen::Matrix4d Rt;
  Rt << 0, -1, 0, 0.5, 1, 0, 0, 0, 0, 0, 1, 0.25, 0, 0, 0, 1;
  EXPECT_EQ(read_transform_json(dir + "/Rt.json"), Rt);
  write_text(dir + "/scaled.json", "{\"T\": [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_transform_json(dir + "/scaled.json"); }),
              AllOf(HasSubstr("scaled.json: T"), HasSubstr("not a rotation")));
  // A calibration recording: points seen by both systems.
  Draws d{3};
  std::string pairs;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d p = d.vec(1.0), q = apply(T, p);
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s{\"mocap\": [%.17g, %.17g, %.17g], \"world\": [%.17g, %.17g, %.17g]}",
                  i ? ", " : "", p.x(), p.y(), p.z(), q.x(), q.y(), q.z());
    pairs += buf;
  }
  write_text(dir + "/calib.json", "{\"unit\": \"m\", \"pairs\": [" + pairs + "]}");
  EXPECT_LT(max_abs(read_mocap_to_world(dir + "/calib.json") - T), 1e-12);
  write_text(dir + "/T_mm.json",
             "{\"unit\": \"mm\", \"T\": [[1, 0, 0, 250], [0, 1, 0, 0], [0, 0, 1, -4], [0, 0, 0, 1]]}");
  EXPECT_EQ(read_mocap_to_world(dir + "/T_mm.json")(0, 3), 0.25);
  EXPECT_EQ(read_mocap_to_world(dir + "/T_mm.json")(2, 3), -0.004);
  write_text(dir + "/two.json",
             "{\"pairs\": [{\"mocap\": [0, 0, 0], \"world\": [0, 0, 0]}, "
             "{\"mocap\": [1, 0, 0], \"world\": [1, 0, 0]}]}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_mocap_to_world(dir + "/two.json"); }),
              AllOf(HasSubstr("two.json: pairs"), HasSubstr("2 usable markers")));
}

// ---- Object poses ----

TEST(ObjectPoses, FromTheLongCsv) {
  const Eigen::Matrix4d T_world_mocap = rigid(Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(-0.4, 0.3, 0.05));
  const auto poses = object_poses_from_mocap(read_markers_json(fixture("markers.json")),
                                             read_mocap_csv(fixture("mocap_long.csv")), T_world_mocap);
  ASSERT_EQ(poses.size(), 4u);
  const std::vector<int> used = {4, 3, 3, 2};
  for (int f = 0; f < 4; ++f) {
    EXPECT_EQ(poses[std::size_t(f)].frame, f);
    EXPECT_EQ(poses[std::size_t(f)].markers_used, used[std::size_t(f)]);
  }
  for (int f = 0; f < 3; ++f) {
    EXPECT_TRUE(poses[std::size_t(f)].ok);
    EXPECT_LT(max_abs(poses[std::size_t(f)].T_world_object - T_world_mocap * fixture_pose(f)), 1e-10)
        << f;  // 1e-9 mm in the file
    EXPECT_LT(poses[std::size_t(f)].rms_m, 1e-10);
  }
  EXPECT_FALSE(poses[3].ok);                                    // two markers
  EXPECT_EQ(poses[3].T_world_object, poses[2].T_world_object);  // the previous frame's pose
}

TEST(ObjectPoses, FromMotiveMatchingNamesAfterTheColon) {
  const auto poses = object_poses_from_mocap(read_markers_json(fixture("markers.json")),
                                             read_mocap_csv(fixture("motive_wide.csv")), Eigen::Matrix4d::Identity());
  ASSERT_EQ(poses.size(), 4u);
  for (int f = 0; f < 3; ++f) {
    EXPECT_TRUE(poses[std::size_t(f)].ok);
    EXPECT_LT(max_abs(poses[std::size_t(f)].T_world_object - fixture_pose(f)), 1e-7) << f;  // 1e-6 mm in the file
  }
  EXPECT_EQ(poses[1].markers_used, 3);
  EXPECT_FALSE(poses[3].ok);
}

TEST(ObjectPoses, NamesThatDoNotMatch) {
  MarkerSet set;
  set.names = {"X1", "X2", "X3"};
  set.object_m = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}};
  const MocapRecording rec = read_mocap_csv(fixture("mocap_long.csv"));
  EXPECT_THAT(
      error_of<oakink::InvalidInputError>([&] { object_poses_from_mocap(set, rec, Eigen::Matrix4d::Identity()); }),
      AllOf(HasSubstr("none of the marker set's markers (X1, X2, X3)"), HasSubstr("wand, M1")));
  MocapRecording two;
  two.frames = {0};
  two.marker_names = {"a:X1", "b:X1"};
  two.positions = {{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  EXPECT_THAT(
      error_of<oakink::InvalidInputError>([&] { object_poses_from_mocap(set, two, Eigen::Matrix4d::Identity()); }),
      HasSubstr("'X1' matches both 'a:X1' and 'b:X1'"));
}

TEST(ObjectPoses, JsonRoundTripAndBareList) {
  std::vector<ObjectPoseFrame> poses(2);
  poses[0].frame = 5;
  poses[0].T_world_object = rigid(Eigen::Vector3d(0.1 / 3, 0.2, -0.3), Eigen::Vector3d(1.0 / 7, 0, 0.5));
  poses[0].rms_m = 1e-4 / 3;
  poses[0].markers_used = 4;
  poses[0].ok = true;
  poses[1].frame = 6;
  poses[1].T_world_object = poses[0].T_world_object;
  poses[1].markers_used = 2;
  const std::string dir = oakink::testing::temp_dir();
  write_object_poses_json(dir + "/poses.json", poses);
  const auto back = read_object_poses_json(dir + "/poses.json");
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].frame, poses[i].frame);
    EXPECT_EQ(back[i].T_world_object, poses[i].T_world_object);
    EXPECT_EQ(back[i].rms_m, poses[i].rms_m);
    EXPECT_EQ(back[i].markers_used, poses[i].markers_used);
    EXPECT_EQ(back[i].ok, poses[i].ok);
  }
  write_text(dir + "/list.json",
             "[[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],"
             " [[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]]");
  const auto list = read_object_poses_json(dir + "/list.json");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[1].frame, 1);
  EXPECT_EQ(list[1].T_world_object(0, 3), 0.5);
  write_text(dir + "/bad.json",
             "{\"frames\": [{\"frame\": 0, \"T_world_object\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}]}");
  EXPECT_THAT(error_of<oakink::InvalidInputError>([&] { read_object_poses_json(dir + "/bad.json"); }),
              AllOf(HasSubstr("bad.json: frames[0].T_world_object"), HasSubstr("9 values, expected 4x4")));
}
