// The BPS basis law (pinned bit for bit), loading a reference basis, the 'dists' feature and
// the object preprocessing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "geom/shapes.hpp"
#include "testing/npy_fixtures.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/gen/bps.hpp"
#include "testing/testing.hpp"

namespace oakink::gen {
namespace {

TEST(Bps, DefaultBasisIsPinnedBitForBit) {
  const geom::MatX3d& b = default_bps_basis();
  ASSERT_EQ(b.rows(), kBpsSize);
  // Any change to the law, the seed or the arithmetic changes these: the basis is part of
  // every network trained with it.
  EXPECT_EQ(bps_fingerprint(b), 0x4d2c472ebb6699dbULL);
  EXPECT_EQ(b(0, 0), -0x1.0005895c52612p-4);
  EXPECT_EQ(b(0, 1), -0x1.409394af49d53p-4);
  EXPECT_EQ(b(4095, 2), 0x1.26b67e7234223p-4);
  EXPECT_EQ(&default_bps_basis(), &b);  // built once
  EXPECT_EQ(bps_fingerprint(generate_bps_basis(kBpsSeed, kBpsSize, kBpsRadius_m)), bps_fingerprint(b));
  EXPECT_NE(bps_fingerprint(generate_bps_basis(kBpsSeed + 1, kBpsSize, kBpsRadius_m)), bps_fingerprint(b));
}

TEST(Bps, AnIndependentTranscriptionOfTheLawGivesTheSameBits) {
  // bps_law.py follows the law as bps.hpp documents it (mt19937_64 from the standard's
  // definition, Python's IEEE doubles): the documentation is enough to rebuild the basis.
  const auto py = test::find_python("import math");
  if (!py) GTEST_SKIP() << "python3 not found: the transcription of the basis law runs at test time";
  const std::string out = oakink::testing::temp_dir() + "/fingerprint.txt";
  const std::string cmd = "'" + *py + "' '" + oakink::testing::source_dir() + "/tests/gen/bps_law.py' " +
                          std::to_string(kBpsSeed) + " " + std::to_string(kBpsSize) + " 0.15 >'" + out + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  char expected[32];
  std::snprintf(expected, sizeof expected, "%#llx\n", static_cast<unsigned long long>(bps_fingerprint(default_bps_basis())));
  EXPECT_EQ(oakink::testing::read_text(out), expected);
}

TEST(Bps, DefaultBasisFollowsItsLaw) {
  const geom::MatX3d& b = default_bps_basis();
  std::vector<double> r(std::size_t(b.rows()));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < b.rows(); ++i) {
    r[std::size_t(i)] = b.row(i).norm();
    mean += b.row(i).transpose();
  }
  std::sort(r.begin(), r.end());
  EXPECT_LE(r.back(), kBpsRadius_m);
  EXPECT_GT(r.back(), 0.999 * kBpsRadius_m);
  // Kolmogorov-Smirnov distance to the radial CDF (r/R)^2 (the reference's measured law; a
  // uniform ball, (r/R)^3, is far from it). 1.36/sqrt(4096) = 0.021 is the 5 % critical value.
  double ks = 0, ks_ball = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double F = std::pow(r[i] / kBpsRadius_m, 2), G = std::pow(r[i] / kBpsRadius_m, 3);
    const double lo = double(i) / r.size(), hi = double(i + 1) / r.size();
    ks = std::max({ks, std::abs(F - lo), std::abs(F - hi)});
    ks_ball = std::max({ks_ball, std::abs(G - lo), std::abs(G - hi)});
  }
  EXPECT_LT(ks, 0.021);
  EXPECT_GT(ks_ball, 0.1);
  // Uniform directions: the centroid is near the centre (std of the mean ~ 0.15/sqrt(2*4096)).
  EXPECT_LT((mean / double(b.rows())).norm(), 0.006);
}

TEST(Bps, DistancesAreToTheNearestObjectPointInBasisOrder) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  geom::MatX3d pts(500, 3);
  for (Eigen::Index i = 0; i < pts.rows(); ++i) pts.row(i) << u(rng), u(rng), u(rng);
  const geom::MatX3d basis = generate_bps_basis(11, 300, kBpsRadius_m);
  const Eigen::VectorXd d = bps_distances(basis, pts);
  ASSERT_EQ(d.size(), 300);
  for (Eigen::Index j = 0; j < basis.rows(); ++j) {
    double best = INFINITY;
    for (Eigen::Index i = 0; i < pts.rows(); ++i) best = std::min(best, (pts.row(i) - basis.row(j)).norm());
    EXPECT_DOUBLE_EQ(d[j], best) << j;
  }
  EXPECT_THROW(bps_distances(basis, geom::MatX3d(0, 3)), InvalidInputError);
}

TEST(Bps, LoadsAReferenceBasisAndRefusesWrongShapes) {
  const std::string dir = oakink::testing::temp_dir();
  const geom::MatX3d& b = default_bps_basis();
  std::vector<double> values(b.data(), b.data() + b.size());
  test::Bytes data;
  test::append_values(data, values);
  test::write_file(dir + "/bps.npz", test::zip_stored({{"basis.npy", test::npy(test::header("<f8", "(4096, 3)"), data)}}));
  EXPECT_EQ(bps_fingerprint(load_bps_basis(dir + "/bps.npz")), bps_fingerprint(b));

  data.resize(data.size() - 24);
  test::write_file(dir + "/short.npz", test::zip_stored({{"basis.npy", test::npy(test::header("<f8", "(4095, 3)"), data)}}));
  try {
    load_bps_basis(dir + "/short.npz");
    FAIL() << "a 4095-point basis was accepted";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("expected shape (4096, 3), found (4095, 3)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("short.npz:basis"), std::string::npos) << e.what();
  }
  test::write_file(dir + "/nokey.npz", test::zip_stored({{"points.npy", test::npy(test::header("<f8", "(1,)"), test::Bytes(8, 0))}}));
  EXPECT_THROW(load_bps_basis(dir + "/nokey.npz"), IOError);
}


TEST(Bps, PrepareObjectCentresOnTheBoundingBoxAndSamplesTheSurface) {
  const geom::Mesh m = geom::shapes::make_box({0.2, 0.0, -0.1}, {0.3, 0.04, 0.1});
  const PreparedObject o = prepare_object(m, {.num_points = 1000, .seed = 4});
  EXPECT_TRUE(o.center_m.isApprox(geom::Vec3(0.25, 0.02, 0.0)));
  EXPECT_EQ(o.scale, 1);
  ASSERT_EQ(o.points.rows(), 1000);
  const Eigen::Vector3d half(0.05, 0.02, 0.1);
  for (Eigen::Index i = 0; i < o.points.rows(); ++i) {
    const Eigen::Vector3d p = o.points.row(i).transpose();
    EXPECT_TRUE((p.cwiseAbs().array() <= half.array() + 1e-12).all());
    // on the surface: one coordinate at its face
    EXPECT_NEAR(((p.cwiseAbs() - half).cwiseAbs()).minCoeff(), 0, 1e-12);
  }
  EXPECT_TRUE(o.to_input(o.to_object({0.21, 0.01, 0.05})).isApprox(geom::Vec3(0.21, 0.01, 0.05)));
  // The same seed gives the same samples.
  EXPECT_EQ(prepare_object(m, {.num_points = 1000, .seed = 4}).points, o.points);
}

TEST(Bps, PrepareObjectAppliesGrabNetsRescaleRuleOnTheRawVertices) {
  // max |v| = 0.5 m > 0.3 m: scaled by 0.08 / 0.5, then centred.
  const geom::Mesh m = geom::shapes::make_box({0.1, 0.1, 0.1}, {0.5, 0.2, 0.3});
  const PreparedObject o = prepare_object(m, {.num_points = 200, .rescale_above_m = 0.3, .rescaled_max_abs_m = 0.08});
  EXPECT_DOUBLE_EQ(o.scale, 0.16);
  EXPECT_TRUE(o.to_object({0.5, 0.2, 0.3}).isApprox(geom::Vec3(0.032, 0.008, 0.016)));
  const Eigen::Vector3d reach = o.points.cwiseAbs().colwise().maxCoeff().transpose();
  EXPECT_TRUE((reach.array() <= Eigen::Array3d(0.032, 0.008, 0.016) + 1e-12).all()) << reach.transpose();
  EXPECT_GT(reach.x(), 0.03);
  // Below the threshold nothing is scaled.
  EXPECT_EQ(prepare_object(geom::shapes::make_box({0, 0, 0}, {0.2, 0.1, 0.1}), {.num_points = 10, .rescale_above_m = 0.3}).scale, 1);
  EXPECT_THROW(prepare_object(m, {.num_points = 0}), InvalidInputError);
}

}  // namespace
}  // namespace oakink::gen
