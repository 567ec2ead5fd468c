// The annotation fit and its parts: camera projection and distortion, triangulation, the
// mask distance field, the smoother, the fit on synthetic labels, the evaluation's
// Procrustes and the OakInk-Image layout.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "oakink/annotate/camera.hpp"
#include "oakink/annotate/evaluate.hpp"
#include "oakink/annotate/fit.hpp"
#include "oakink/annotate/layout.hpp"
#include "oakink/annotate/silhouette.hpp"
#include "oakink/annotate/simulate.hpp"
#include "oakink/annotate/temporal.hpp"
#include "oakink/annotate/triangulate.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "testing/testing.hpp"

namespace oakink::annotate {
namespace {

const hand::HandLayer& open_layer() {
  static const hand::HandLayer layer(hand::open_hand());
  return layer;
}

TEST(CaptureCamera, ProjectionJacobianMatchesFiniteDifferences) {
  const auto cams = capture_rig(3);
  for (const auto& cam : cams) {
    ASSERT_TRUE(cam.has_distortion());
    const Vec3 X = cam.to_camera(Vec3(0.05, -0.03, 0.15));
    Eigen::Matrix<double, 2, 3> J;
    cam.project_camera(X, &J);
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d(k) = 1e-6;
      const Vec2 fd = (cam.project_camera(X + d) - cam.project_camera(X - d)) / 2e-6;
      EXPECT_NEAR((fd - J.col(k)).norm(), 0, 1e-3) << cam.name << " column " << k;
    }
  }
}

TEST(CaptureCamera, UndistortInvertsTheDistortion) {
  const auto cams = capture_rig(5);
  for (const auto& cam : cams)
    for (const Vec3& X : {Vec3(0, 0, 0.1), Vec3(0.3, 0.2, 0.0), Vec3(-0.3, 0.25, 0.3)}) {
      const Vec3 Xc = cam.to_camera(X);
      const Vec2 n = cam.undistort_normalized(cam.project_camera(Xc));
      EXPECT_NEAR((n - Xc.head<2>() / Xc.z()).norm(), 0, 1e-9) << cam.name;
    }
}

TEST(CaptureCamera, RenderCameraShiftsThePrincipalPointByHalfAPixel) {
  const CaptureCamera cam = capture_rig(1)[0];
  const render::Camera rc = cam.render_camera();
  EXPECT_DOUBLE_EQ(rc.intrinsics.cx, cam.K(0, 2) + 0.5);
  EXPECT_DOUBLE_EQ(rc.intrinsics.cy, cam.K(1, 2) + 0.5);
  CaptureCamera pin = cam;
  pin.dist = {};
  const Vec3 X(0.02, 0.01, 0.1);
  // The rasteriser's continuous coordinates are OpenCV's plus 0.5.
  EXPECT_NEAR((rc.project(X) - pin.project(X) - Vec2(0.5, 0.5)).norm(), 0, 1e-9);
}

TEST(CaptureCamera, RodriguesRoundTrip) {
  for (const Vec3& r : {Vec3(0.1, -0.2, 0.3), Vec3(0, 0, 0), Vec3(2.5, 0.3, -1.0)}) {
    EXPECT_NEAR((matrix_to_rodrigues(rodrigues_to_matrix(r)) - r).norm(), 0, 1e-12);
  }
}

// Labels of a known hand in every camera, optionally corrupted.
std::vector<HandKeypoints> labels(const std::vector<CaptureCamera>& cams, const hand::Mat21x3& J, double noise,
                                  std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  std::vector<HandKeypoints> views;
  for (const auto& c : cams) {
    HandKeypoints k;
    for (int j = 0; j < 21; ++j) {
      const Vec2 uv = c.project(J.row(j).transpose()) + noise * Vec2(n(rng), n(rng));
      k.uvc.row(j) << uv.x(), uv.y(), 0.9;
    }
    views.push_back(k);
  }
  return views;
}

hand::Mat21x3 posed_joints(const hand::Pose48& pose, const Vec3& tsl) {
  hand::HandOutput out = open_layer().make_output();
  open_layer().forward(pose.data(), nullptr, tsl.data(), out);
  return out.keypoints;
}

hand::Pose48 grasp_pose() {
  const hand::Anatomy anatomy(open_layer().model());
  hand::Pose48 p = 0.5 * anatomy.fist_pose();
  p.head<3>() = Vec3(0.3, -1.2, 0.4);
  return p;
}

TEST(Triangulate, ExactWithoutNoiseAndRejectsAnOutlierView) {
  const auto cams = capture_rig(2);
  std::mt19937 rng(1);
  const hand::Mat21x3 J = posed_joints(grasp_pose(), Vec3(0.01, 0.02, 0.12));
  auto views = labels(cams, J, 0, rng);
  TriangulatedHand t = triangulate_hand(cams, views);
  EXPECT_EQ(t.joints(), 21);
  EXPECT_LT((t.X - J).rowwise().norm().maxCoeff(), 1e-9);
  // Joint 8 in view 2 replaced by a point 40 px away: dropped, the joint still exact.
  views[2].uvc(8, 0) += 40;
  t = triangulate_hand(cams, views);
  EXPECT_EQ(t.dropped, 1);
  EXPECT_EQ(t.views(8), 3);
  EXPECT_LT((t.X.row(8) - J.row(8)).norm(), 1e-9);
  // Two outliers among four views (joint 5 in views 1 and 3): the consensus keeps the two
  // views that agree.
  views[2].uvc(8, 0) -= 40;
  views[1].uvc.row(5).head<2>() += Eigen::RowVector2d(35, -20);
  views[3].uvc.row(5).head<2>() += Eigen::RowVector2d(-30, 45);
  t = triangulate_hand(cams, views);
  EXPECT_EQ(t.views(5), 2);
  EXPECT_EQ(t.dropped, 2);
  EXPECT_LT((t.X.row(5) - J.row(5)).norm(), 1e-9);
  // Below the confidence threshold a view does not count; one view is not enough.
  for (int c = 1; c < 4; ++c) views[c].uvc(3, 2) = 0.1;
  t = triangulate_hand(cams, views);
  EXPECT_EQ(t.conf(3), 0);
}

TEST(DistanceField, ExactEuclideanAgainstBruteForce) {
  render::Image mask(37, 23, 1, 0);
  std::mt19937 rng(4);
  std::vector<Eigen::Vector2i> fg;
  for (int k = 0; k < 6; ++k) {
    const int u = int(rng() % 37), v = int(rng() % 23);
    mask.data[std::size_t(v) * 37 + u] = 255;
    fg.emplace_back(u, v);
  }
  const DistanceField d = outside_distance(mask);
  // A window of margin 5: exact within 5 px of the foreground, 5 beyond.
  const DistanceField win = outside_distance(mask, 5);
  for (int v = 0; v < 23; ++v)
    for (int u = 0; u < 37; ++u) {
      double best = 1e9;
      for (const auto& p : fg) best = std::min(best, std::hypot(double(p.x() - u), double(p.y() - v)));
      EXPECT_NEAR(d.at(u, v), best, 1e-4) << u << "," << v;
      EXPECT_NEAR(win.at(u, v), std::min(best, 5.0), 1e-4) << u << "," << v;
    }
  EXPECT_LT(win.d.size(), d.d.size());
  const DistanceField none = outside_distance(render::Image(20, 10, 1, 0), 7);
  EXPECT_EQ(none.at(3, 4), 7);
  // Bilinear sample: exact on pixel centres, gradient of a ramp, clamped beyond the cap.
  Vec2 g;
  EXPECT_NEAR(d.sample(Vec2(fg[0].x(), fg[0].y()), &g, 100), 0, 1e-6);
  EXPECT_EQ(d.sample(Vec2(500, 500), &g, 10), 10);
  EXPECT_EQ(g.norm(), 0);
}

TEST(Temporal, RtsSmootherFollowsMotionAndReducesNoise) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 0.003);
  const double dt = 1.0 / 30;
  std::vector<double> truth, x;
  for (int k = 0; k < 60; ++k) {
    truth.push_back(0.2 * std::sin(k * dt * 2));  // 0.8 m/s^2 at most
    x.push_back(truth.back() + n(rng));
  }
  double raw = 0, smooth = 0;
  std::vector<double> s = x;
  rts_smooth(s, dt, 0.003, 1.0);
  for (int k = 0; k < 60; ++k) raw += std::abs(x[k] - truth[k]), smooth += std::abs(s[k] - truth[k]);
  EXPECT_LT(smooth, 0.6 * raw);
  // A straight line at constant velocity is left where it is.
  std::vector<double> line;
  for (int k = 0; k < 30; ++k) line.push_back(0.1 + 0.5 * k * dt);
  std::vector<double> l2 = line;
  rts_smooth(l2, dt, 0.003, 1.0);
  for (int k = 0; k < 30; ++k) EXPECT_NEAR(l2[k], line[k], 2e-4);
}

// A sequence of labels of a moving hand: the fit recovers the joints within a few mm.
struct Sequence {
  std::vector<CaptureCamera> cams;
  FitInput input;
  std::vector<hand::Mat21x3> truth;
};

Sequence make_sequence(double noise, int frames, bool outlier) {
  Sequence s;
  s.cams = capture_rig(9);
  s.input.cameras = s.cams;
  for (const auto& c : s.cams) s.input.keypoints.cameras.push_back(c.name);
  std::mt19937 rng(11);
  const hand::Pose48 g = grasp_pose();
  for (int f = 0; f < frames; ++f) {
    const double t = double(f) / (frames - 1);
    hand::Pose48 p = g;
    p.tail<45>() *= t;
    const Vec3 tsl(0.05 - 0.05 * t, 0.02, 0.1 + 0.04 * t * t);
    s.truth.push_back(posed_joints(p, tsl));
    s.input.keypoints.frames.push_back(std::to_string(100 + f));
    auto views = labels(s.cams, s.truth.back(), noise, rng);
    if (outlier && f % 3 == 0) views[f % 4].uvc.row(f % 21).head<2>() += Vec2(35, -20).transpose();
    s.input.keypoints.views.push_back(views);
  }
  return s;
}

double mpjpe_mm(const SequenceFit& fit, const Sequence& s) {
  double sum = 0;
  for (std::size_t f = 0; f < s.truth.size(); ++f) sum += (fit.frames[f].joints - s.truth[f]).rowwise().norm().mean();
  return 1000 * sum / double(s.truth.size());
}

TEST(Fit, RecoversTheHandFromExactLabels) {
  const Sequence s = make_sequence(0, 8, false);
  FitOptions o;
  o.threads = 2;
  const SequenceFit fit = fit_sequence(open_layer(), s.input, o);
  ASSERT_EQ(fit.frames.size(), 8u);
  EXPECT_LT(mpjpe_mm(fit, s), 1.0);
  for (const auto& f : fit.frames) {
    EXPECT_FALSE(f.too_few_views);
    EXPECT_LT(f.terms.repj_px, 1.0) << f.frame;
    EXPECT_EQ(f.verts.rows(), open_layer().num_vertices());
  }
}

TEST(Fit, NoisyLabelsWithOutliersStayWithinFiveMillimetres) {
  const Sequence s = make_sequence(2, 12, true);
  for (const Temporal t : {Temporal::SecondDifference, Temporal::Rts, Temporal::None}) {
    FitOptions o;
    o.temporal = t;
    const SequenceFit fit = fit_sequence(open_layer(), s.input, o);
    EXPECT_LT(mpjpe_mm(fit, s), 5.0) << temporal_name(t);
  }
  FitOptions adam;
  adam.solver = Solver::Adam;
  adam.adam_iters = 150;
  EXPECT_LT(mpjpe_mm(fit_sequence(open_layer(), s.input, adam), s), 8.0);
}

TEST(Fit, LeftHandsWithTheMirroredModel) {
  const hand::HandLayer left(hand::mirror_model(hand::open_hand()));
  const auto cams = capture_rig(4);
  FitInput in;
  in.cameras = cams;
  std::mt19937 rng(2);
  std::vector<hand::Mat21x3> truth;
  hand::HandOutput out = left.make_output();
  for (int f = 0; f < 5; ++f) {
    const hand::Pose48 p = hand::mirror_pose(grasp_pose()) * (0.5 + 0.1 * f);
    const Vec3 tsl(-0.02 * f, 0.03, 0.1);
    left.forward(p.data(), nullptr, tsl.data(), out);
    truth.push_back(out.keypoints);
    in.keypoints.frames.push_back(std::to_string(f));
    in.keypoints.views.push_back(labels(cams, truth.back(), 0, rng));
  }
  const SequenceFit fit = fit_sequence(left, in);
  EXPECT_EQ(fit.side, "left");
  for (int f = 0; f < 5; ++f) EXPECT_LT((fit.frames[f].joints - truth[f]).rowwise().norm().mean(), 1e-3) << f;
}

TEST(Fit, FramesWithTooFewViewsAreInterpolatedAndFlagged) {
  Sequence s = make_sequence(0, 6, false);
  for (int c = 1; c < 4; ++c) s.input.keypoints.views[2][c] = HandKeypoints();
  const SequenceFit fit = fit_sequence(open_layer(), s.input);
  EXPECT_TRUE(fit.frames[2].too_few_views);
  EXPECT_TRUE(fit.frames[2].interpolated);
  EXPECT_FALSE(fit.frames[3].interpolated);
  EXPECT_EQ(fit.frames[2].views, 1);
  // Between its neighbours, so not far from the truth either.
  EXPECT_LT((fit.frames[2].joints - s.truth[2]).rowwise().norm().mean(), 0.02);
}

TEST(Fit, RefusesInconsistentInput) {
  Sequence s = make_sequence(0, 3, false);
  s.input.keypoints.views[1].pop_back();
  EXPECT_THROW(fit_sequence(open_layer(), s.input), oakink::InvalidInputError);
  Sequence t = make_sequence(0, 3, false);
  for (auto& v : t.input.keypoints.views)
    for (auto& k : v) k = HandKeypoints();
  EXPECT_THROW(fit_sequence(open_layer(), t.input), oakink::InvalidInputError);
}

TEST(Evaluate, ProcrustesRemovesASimilarityTransform) {
  Eigen::MatrixXd G = Eigen::MatrixXd::Random(21, 3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::MatrixXd P = ((1.3 * G * R.transpose()).rowwise() + Eigen::RowVector3d(0.1, -0.2, 0.3));
  // To the reference's 1e-8 on both norms (FreiHAND's align_w_scale, geom::align_similarity).
  EXPECT_NEAR(procrustes_error(P, G), 0, 1e-8);
  Eigen::MatrixXd Q = P;
  Q(4, 1) += 0.05;
  EXPECT_GT(procrustes_error(Q, G), 1e-4);
}

TEST(Layout, StemsAsTheToolkitBuildsThem) {
  EXPECT_EQ(sample_stem({"A01001_0001_0000", "2021-09-26-19-59-58", 0, 6, 1}),
            "A01001_0001_0000__2021-09-26-19-59-58__0__6__1");
}

TEST(Layout, PicklesRoundTripAndLoadInPython) {
  const std::string tmp = oakink::testing::temp_dir();
  const std::string dir = tmp + "/anno";
  ImageSampleAnno a;
  a.info = {"mug-1_0002_0001", "1970-01-01-00-00-00", 0, 3, 2};
  a.K << 600, 0, 424, 0, 601, 240, 0, 0, 1;
  a.T_cam_world.topRightCorner<3, 1>() = Vec3(0.1, 0.2, 0.9);
  a.joints_cam = posed_joints(grasp_pose(), Vec3(0, 0, 0.6));
  a.verts_cam = world_vertices(open_layer(), grasp_pose(), Eigen::VectorXd(), Vec3(0, 0, 0.6));
  a.hand_pose_quat = pose_quaternions(grasp_pose());
  a.hand_shape(2) = 0.5;
  a.hand_tsl = Vec3(0.01, 0.02, 0.03);
  a.T_world_object = Eigen::Matrix4d::Identity();
  a.object_aabb_center = Vec3(0.0, 0.01, 0.02);
  write_image_anno(dir, a);
  const std::string stem = sample_stem(a.info);
  const ImageSampleAnno b = read_image_anno(dir, stem);
  EXPECT_EQ(b.K, a.K);
  EXPECT_EQ(b.joints_cam, a.joints_cam);
  EXPECT_EQ(b.verts_cam, a.verts_cam);
  EXPECT_EQ(b.hand_pose_quat, a.hand_pose_quat);
  EXPECT_EQ(b.hand_shape, a.hand_shape);
  EXPECT_EQ(b.T_cam_world, a.T_cam_world);
  // obj_anno holds the pose of the AABB-centred mesh (the toolkit re-centres it).
  EXPECT_NEAR((b.T_world_object->topRightCorner<3, 1>() - a.object_aabb_center).norm(), 0, 1e-15);
  EXPECT_TRUE(std::filesystem::exists(dir + "/../anno_json/" + stem + ".json"));
  // Python: pickle.load with numpy, as oikit does (quaternion (w, x, y, z) of the root).
  const auto python = oakink::testing::find_python("import numpy");
  if (!python) GTEST_SKIP() << "python3 with numpy (Debian python3-numpy) not found";
  const std::string script = tmp + "/load.py";
  std::ofstream(script) << "import pickle, sys, numpy as np\n"
                           "d, s = sys.argv[1], sys.argv[2]\n"
                           "K = pickle.load(open(f'{d}/cam_intr/{s}.pkl', 'rb'))\n"
                           "j = pickle.load(open(f'{d}/hand_j/{s}.pkl', 'rb'))\n"
                           "v = pickle.load(open(f'{d}/hand_v/{s}.pkl', 'rb'))\n"
                           "T = pickle.load(open(f'{d}/obj_transf/{s}.pkl', 'rb'))\n"
                           "g = pickle.load(open(f'{d}/general_info/{s}.pkl', 'rb'))\n"
                           "assert K.shape == (3, 3) and j.shape == (21, 3) and T.shape == (4, 4), (K.shape, j.shape)\n"
                           "assert g['hand_anno']['hand_pose'].shape == (16, 4)\n"
                           "q = g['hand_anno']['hand_pose'][0]\n"
                           "assert abs(np.linalg.norm(q) - 1) < 1e-12\n"
                           "print(f'{K[0,0]:.1f} {j[0,2]:.6f} {v.shape[0]} {g[\"cam_extr\"][2,3]:.3f} "
                           "{g[\"hand_anno\"][\"hand_shape\"][2]:.2f}')\n";
  const std::string out = tmp + "/py.txt";
  ASSERT_EQ(std::system(("'" + *python + "' " + script + " " + dir + " " + stem + " > " + out).c_str()), 0);
  char expected[128];
  std::snprintf(expected, sizeof expected, "600.0 %.6f %d 0.900 0.50\n", a.joints_cam(0, 2), int(a.verts_cam.rows()));
  EXPECT_EQ(oakink::testing::read_text(out), expected);
}

}  // namespace
}  // namespace oakink::annotate
