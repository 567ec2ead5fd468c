// The image benchmarks' metrics against exact cases and an independent numpy / scipy
// implementation (reference_metrics.py) on random data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/image/metrics.hpp"
#include "testing/testing.hpp"

using namespace oakink;
using namespace oakink::image;

namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> N(0, 1);
  Eigen::Quaterniond q(N(rng), N(rng), N(rng), N(rng));
  return q.normalized().toRotationMatrix();
}

Points random_points(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> U(-scale, scale);
  Points p(n, 3);
  for (int i = 0; i < 3 * n; ++i) p.data()[i] = U(rng);
  return p;
}

TEST(ImageMetrics, ProcrustesUndoesASimilarityAndAReflection) {
  std::mt19937 rng(1);
  for (int reflect = 0; reflect < 2; ++reflect) {
    const Points gt = random_points(rng, 21, 0.08);
    Eigen::Matrix3d R = random_rotation(rng);
    if (reflect) R.col(0) *= -1;  // scipy's orthogonal_procrustes allows reflections
    const double s = 1.7;
    const Eigen::RowVector3d t(0.1, -0.2, 0.6);
    const Points pred = ((gt * R.transpose()) * s).rowwise() + t;
    const Points aligned = align_similarity(pred, gt);
    // Not to rounding: the reference adds 1e-8 to both norms (FreiHAND's align_w_scale), which
    // leaves a relative error of about 1e-8 / |gt - centroid|.
    EXPECT_LT((aligned - gt).cwiseAbs().maxCoeff(), 1e-8) << "reflection " << reflect;
  }
}

TEST(ImageMetrics, ExactCasesOfTheCurveAndTheMeans) {
  HmrEvaluator e;
  Joints21 gt = Joints21::Zero(), pred = Joints21::Zero();
  for (int j = 0; j < 21; ++j) gt.row(j) << 0.01 * j, 0.002 * j * j, 0.5;
  e.add("same", gt, gt);
  HmrScores s = e.scores();
  EXPECT_NEAR(s.mpjpe_mm, 0, 1e-12);
  EXPECT_NEAR(s.auc, 1.0, 1e-12);  // d = 0 <= every threshold
  pred = gt;
  pred.col(0).array() += 0.1;  // 100 mm off: beyond the curve
  HmrEvaluator far;
  far.add("far", pred, gt);
  s = far.scores();
  EXPECT_NEAR(s.mpjpe_mm, 100, 1e-9);
  EXPECT_NEAR(s.auc, 0.0, 1e-12);
  EXPECT_NEAR(s.pa_mpjpe_mm, 0, 1e-5);  // a translation is undone by the alignment (to its 1e-8)
  EXPECT_EQ(s.pck_thresholds_m.size(), 20u);
  EXPECT_DOUBLE_EQ(s.pck_thresholds_m.back(), 0.05);
  // 10 mm off: PCK 0 below 10 mm and 1 from the threshold just above; invisible joints skipped.
  pred = gt;
  pred.col(2).array() += 0.01;
  std::array<bool, 21> visible{};
  visible.fill(true);
  HmrEvaluator half;
  half.add("a", pred, gt, nullptr, nullptr, visible.data());
  visible.fill(false);
  half.add("b", gt, gt, nullptr, nullptr, visible.data());  // counted in MPJPE, not in the curve
  s = half.scores();
  EXPECT_NEAR(s.mpjpe_mm, 5.0, 1e-9);
  const auto t = pck_thresholds(0.05, 20);
  double area = 0;
  for (std::size_t i = 1; i < t.size(); ++i) area += 0.5 * (t[i] - t[i - 1]) * ((t[i] >= 0.01) + (t[i - 1] >= 0.01));
  EXPECT_NEAR(s.auc, area / 0.05, 1e-12);
}

TEST(ImageMetrics, BoxCornersInTrimeshOrderAfterCentring) {
  geom::Mesh box;
  box.V.resize(2, 3);
  box.V << 1, 2, 3, 3, 6, 9;  // the AABB (1,2,3)-(3,6,9): half extents (1, 2, 3)
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topRightCorner<3, 1>() << 0, 0, 1;
  const Corners8 c = box_corners(box, T);
  Corners8 want;
  want << -1, -2, -2, 1, -2, -2, 1, 2, -2, -1, 2, -2, -1, -2, 4, 1, -2, 4, 1, 2, 4, -1, 2, 4;
  EXPECT_EQ(c, want);
}

TEST(ImageMetrics, RefusalsNameTheSample) {
  HmrEvaluator e;
  Joints21 gt = Joints21::Zero(), pred = Joints21::Zero();
  pred(3, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    e.add("A01001_0001_0000__1__0__7__2", pred, gt);
    FAIL() << "NaN accepted";
  } catch (const InvalidInputError& err) {
    EXPECT_NE(std::string(err.what()).find("A01001_0001_0000__1__0__7__2"), std::string::npos) << err.what();
  }
  const Points v1 = Points::Zero(778, 3), v2 = Points::Zero(777, 3);
  EXPECT_THROW(e.add("k", gt, gt, &v1, &v2), InvalidInputError);
  EXPECT_THROW(e.add("k", gt, gt, &v1, nullptr), InvalidInputError);
  EXPECT_EQ(parse_convention("dexycb"), Convention::DexYcb);
  EXPECT_THROW(parse_convention("freihand"), InvalidInputError);
}

// Random samples scored here and by numpy / scipy (reference_metrics.py).
TEST(ImageMetrics, MatchAnIndependentNumpyScipyImplementation) {
  if (std::system("/usr/bin/python3 -c 'import numpy, scipy.linalg' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3 with numpy and scipy is not installed (scripts/setup.sh installs them)";
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  const char* categories[] = {"mug", "knife", "camera"};
  HmrEvaluator oak(Convention::OakInk), dex(Convention::DexYcb);
  HopeEvaluator hope;
  nlohmann::json samples = nlohmann::json::array();
  auto rows = [](const auto& m) {
    nlohmann::json a = nlohmann::json::array();
    for (int i = 0; i < m.rows(); ++i) a.push_back({m(i, 0), m(i, 1), m(i, 2)});
    return a;
  };
  for (int n = 0; n < 60; ++n) {
    Joints21 gt = random_points(rng, 21, 0.08);
    gt.col(2).array() += 0.6;
    const Eigen::Matrix3d R = random_rotation(rng);
    // Predictions from near (mm) to far (a turned, scaled, shifted hand): every part of the curve.
    const double noise = 0.002 + 0.03 * U(rng);
    Joints21 pred = gt + random_points(rng, 21, noise);
    if (n % 4 == 0) pred = ((Points(pred) * R.transpose()) * 1.1).rowwise() + Eigen::RowVector3d(0.01, 0, 0.02);
    std::array<bool, 21> visible{};
    for (auto& v : visible) v = U(rng) > 0.2;
    const bool verts = n % 3 != 0;
    const Points gv = random_points(rng, 50, 0.08), pv = gv + random_points(rng, 50, noise);
    const Corners8 gc = random_points(rng, 8, 0.1), pc = gc + random_points(rng, 8, noise);
    const std::string key = "s" + std::to_string(n), category = categories[n % 3];
    oak.add(key, pred, gt, verts ? &pv : nullptr, verts ? &gv : nullptr, visible.data());
    dex.add(key, pred, gt);
    hope.add(key, category, pred, gt, pc, gc);
    nlohmann::json vis = nlohmann::json::array();
    for (bool v : visible) vis.push_back(v);
    samples.push_back({{"key", key},
                       {"pred_joints", rows(pred)},
                       {"gt_joints", rows(gt)},
                       {"pred_verts", verts ? rows(pv) : nlohmann::json()},
                       {"gt_verts", verts ? rows(gv) : nlohmann::json()},
                       {"visible", vis},
                       {"category", category},
                       {"pred_corners", rows(pc)},
                       {"gt_corners", rows(gc)}});
  }
  const std::string dir = oakink::testing::temp_dir();
  std::ofstream(dir + "/in.json") << nlohmann::json{{"samples", samples}}.dump();
  const std::string script = oakink::testing::source_dir() + "/tests/image/reference_metrics.py";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script + " " + dir + "/in.json " + dir + "/out.json").c_str()), 0);
  const nlohmann::json ref = nlohmann::json::parse(std::ifstream(dir + "/out.json"));
  const HmrScores so = oak.scores(), sd = dex.scores();
  const HopeScores sh = hope.scores();
  const double tol = 1e-9;
  EXPECT_NEAR(so.mpjpe_mm, ref["oakink"]["mpjpe_mm"].get<double>(), tol);
  EXPECT_NEAR(so.pa_mpjpe_mm, ref["oakink"]["pa_mpjpe_mm"].get<double>(), tol);
  EXPECT_NEAR(so.mpvpe_mm, ref["oakink"]["mpvpe_mm"].get<double>(), tol);
  EXPECT_NEAR(so.pa_mpvpe_mm, ref["oakink"]["pa_mpvpe_mm"].get<double>(), tol);
  EXPECT_NEAR(so.auc, ref["oakink"]["auc"].get<double>(), tol);
  ASSERT_EQ(so.pck.size(), ref["oakink"]["pck"].size());
  for (std::size_t i = 0; i < so.pck.size(); ++i) EXPECT_NEAR(so.pck[i], ref["oakink"]["pck"][i].get<double>(), tol) << i;
  EXPECT_NEAR(sd.mpjpe_mm, ref["dexycb"]["mpjpe_mm"].get<double>(), tol);
  EXPECT_NEAR(sd.rr_mpjpe_mm, ref["dexycb"]["rr_mpjpe_mm"].get<double>(), tol);
  EXPECT_NEAR(sd.pa_mpjpe_mm, ref["dexycb"]["pa_mpjpe_mm"].get<double>(), tol);
  EXPECT_NEAR(sd.auc, ref["dexycb"]["auc"].get<double>(), tol);
  EXPECT_NEAR(sd.auc_rr, ref["dexycb"]["auc_rr"].get<double>(), tol);
  EXPECT_NEAR(sd.auc_pa, ref["dexycb"]["auc_pa"].get<double>(), tol);
  EXPECT_NEAR(sh.mpcpe_mm, ref["hope"]["mpcpe_mm"].get<double>(), tol);
  EXPECT_NEAR(sh.mpjpe_mm, ref["hope"]["mpjpe_mm"].get<double>(), tol);
  ASSERT_EQ(sh.per_category.size(), 3u);
  for (const auto& [name, c] : sh.per_category) {
    EXPECT_EQ(c.samples, ref["hope"]["per_category"][name]["samples"].get<long>());
    EXPECT_NEAR(c.mpcpe_mm, ref["hope"]["per_category"][name]["mpcpe_mm"].get<double>(), tol) << name;
    EXPECT_NEAR(c.mpjpe_mm, ref["hope"]["per_category"][name]["mpjpe_mm"].get<double>(), tol) << name;
  }
  // The curve spans its range (the test exercises more than its ends).
  EXPECT_GT(so.auc, 0.1);
  EXPECT_LT(so.auc, 0.95);
}

}  // namespace
