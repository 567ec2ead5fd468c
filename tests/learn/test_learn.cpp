// DeepSDF auto-decoder, SDF samples, reconstruction and the interpolation path, on analytic
// spheres whose radii are known. Networks are tiny and runs short so the suite stays fast.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <utility>

#include "geom/shapes.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/learn/learn.hpp"
#include "testing/testing.hpp"

namespace oakink::learn {
namespace {

geom::Mesh sphere(double r) { return geom::shapes::make_uv_sphere(geom::Vec3::Zero(), r, 24, 48); }

// Mean distance of the mesh's vertices from the origin (m): the radius of a decoded sphere.
double mean_radius(const geom::Mesh& m) {
  double s = 0;
  for (int i = 0; i < m.num_vertices(); ++i) s += m.vertex(i).norm();
  return s / m.num_vertices();
}

DecoderOptions tiny() {
  DecoderOptions o;
  o.depth = 4;
  o.width = 48;
  o.code_size = 8;
  return o;
}

TrainOptions short_run(int steps) {
  TrainOptions t;
  t.steps = steps;
  t.samples_per_shape = 1024;
  t.lr_decay_every = 0;
  t.decoder_lr = 3e-3;
  t.code_lr = 1e-2;
  t.progress = false;
  t.seed = 7;
  t.threads = 1;  // tiny networks: a second thread only adds synchronisation
  return t;
}

SampleOptions few(int count, std::uint64_t seed = 1) {
  SampleOptions s;
  s.count = count;
  s.seed = seed;
  return s;
}

// Two spheres (radii 30 and 50 mm) under one category normalisation, and a model trained on them.
struct Spheres {
  geom::Mesh small = sphere(0.03), large = sphere(0.05);
  Normalization norm = category_normalization({&small, &large});
  std::vector<SdfSamples> samples = {sample_sdf(small, norm, few(10000, 1), "small"),
                                     sample_sdf(large, norm, few(10000, 2), "large")};
};

class LearnTrainedSpheres : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new Spheres();
    model_ = new DeepSdf(tiny(), 3);
    TrainOptions t = short_run(300);
    t.samples_per_shape = 512;
    report_ = new TrainReport(model_->train(data_->samples, data_->norm, t));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete model_;
    delete data_;
  }
  static Spheres* data_;
  static DeepSdf* model_;
  static TrainReport* report_;
};
Spheres* LearnTrainedSpheres::data_ = nullptr;
DeepSdf* LearnTrainedSpheres::model_ = nullptr;
TrainReport* LearnTrainedSpheres::report_ = nullptr;

TEST(LearnSamples, CategoryNormalizationIsSharedAndKeepsRelativeSize) {
  const geom::Mesh a = sphere(0.02), b = sphere(0.04);
  const Normalization n = category_normalization({&a, &b});
  EXPECT_NEAR(n.centre_m.norm(), 0.0, 1e-12);
  // The farthest vertex of the category (radius 40 mm) lands at 1 / 1.03.
  EXPECT_NEAR(n.scale_per_m, 1.0 / (1.03 * 0.04), 1e-9);
  EXPECT_NEAR(n.to_unit(geom::Vec3(0.02, 0, 0)).x(), 0.5 / 1.03, 1e-9);
  EXPECT_NEAR(n.to_metres(n.to_unit(geom::Vec3(0.01, -0.02, 0.03))).y(), -0.02, 1e-12);
  EXPECT_THROW(category_normalization({}), InvalidInputError);
}

TEST(LearnSamples, CountsNoiseLevelsAndDistancesMatchDeepSdf) {
  const double r = 0.04;
  const geom::Mesh m = sphere(r);
  const Normalization n = category_normalization({&m});
  const SdfSamples s = sample_sdf(m, n, few(10000), "ball");
  ASSERT_EQ(s.size(), 10000);
  ASSERT_EQ(s.points.size(), 30000u);
  const int near = 9400;  // 47/50
  double sum2_first = 0, sum2_second = 0;
  for (int i = 0; i < s.size(); ++i) {
    const geom::Vec3 p(s.points[3 * i], s.points[3 * i + 1], s.points[3 * i + 2]);
    // Distance to an analytic sphere of radius r in normalised units; the UV sphere's facets
    // sit at most r (1 - cos(pi / 24)) ~ 0.35 mm inside it.
    const double analytic = p.norm() - r * n.scale_per_m;
    EXPECT_NEAR(s.sdf[i], analytic, 0.0004 * n.scale_per_m) << i;
    if (i < near) (i % 2 == 0 ? sum2_first : sum2_second) += analytic * analytic;
    else EXPECT_LE(p.cwiseAbs().maxCoeff(), 1.0) << i;
  }
  // The radial offset of a 3D Gaussian perturbation has variance ~ the per-axis variance.
  EXPECT_NEAR(sum2_first / (near / 2), 0.005, 0.0008);
  EXPECT_NEAR(sum2_second / (near / 2), 0.0005, 0.0001);
  // Deterministic for a seed.
  EXPECT_EQ(sample_sdf(m, n, few(500), "ball").sdf, sample_sdf(m, n, few(500), "ball").sdf);
}

TEST(LearnSamples, BadInputsAreRefused) {
  geom::Mesh open = geom::shapes::make_box(geom::Vec3(-1, -1, -1) * 0.02, geom::Vec3(1, 1, 1) * 0.02);
  const Normalization n = category_normalization({&open});
  open.F.conservativeResize(open.F.rows() - 1, 3);
  try {
    sample_sdf(open, n, few(100), "open-box");
    FAIL() << "an open mesh was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("not watertight"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("open-box"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sample_sdf(sphere(0.02), n, few(0)), InvalidInputError);
  SampleOptions bad = few(100);
  bad.near_surface_fraction = 1.5;
  EXPECT_THROW(sample_sdf(sphere(0.02), n, bad), InvalidInputError);
  EXPECT_THROW(sample_sdf(geom::Mesh{}, n, few(100)), InvalidInputError);
}

TEST(LearnDecoder, ReferenceSizeConstructsAndTrainsOneStep) {
  const DecoderOptions ref = DecoderOptions::reference();
  DeepSdf model(ref);
  // 8 hidden layers with weight norm (v, g, b), layer 3 narrowed to 512 - 259 so layer 4 takes
  // [h, code, x] = 512 inputs (upstream DeepSDF), then 512 -> 1.
  const std::int64_t c = 259, w = 512, n3 = w - c;
  const std::int64_t expected = (c * w + 2 * w) + 2 * (w * w + 2 * w) + (w * n3 + 2 * n3) + 4 * (w * w + 2 * w) + (w + 1);
  EXPECT_EQ(model.num_parameters(), expected);
  const geom::Mesh m = sphere(0.03);
  const Normalization n = category_normalization({&m});
  TrainOptions t = short_run(1);
  t.samples_per_shape = 256;
  const TrainReport r = model.train({sample_sdf(m, n, few(2000))}, n, t);
  EXPECT_EQ(r.steps_done, 1);
  EXPECT_TRUE(std::isfinite(r.final_loss));
  EXPECT_GT(r.final_loss, 0);
  EXPECT_EQ(model.code(0).size(), 256u);
}

TEST(LearnDecoder, BadOptionsAndInputsGiveClearErrors) {
  DecoderOptions o = tiny();
  o.width = 10;  // <= code_size + 3 = 11
  try {
    DeepSdf bad(o);
    FAIL() << "accepted a width too small for the skip connection";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("code_size + 3"), std::string::npos) << e.what();
  }
  o = tiny();
  o.depth = 1;
  EXPECT_THROW(DeepSdf{o}, InvalidInputError);
  o = tiny();
  o.dropout = 1.0;
  EXPECT_THROW(DeepSdf{o}, InvalidInputError);

  DeepSdf model(tiny());
  EXPECT_THROW(model.decode(std::vector<float>(3, 0.f), {0, 0, 0}), InvalidInputError);
  EXPECT_THROW(model.decode(std::vector<float>(8, 0.f), {0, 0}), InvalidInputError);
  EXPECT_THROW(model.code(0), InvalidInputError);
  const Normalization n;
  EXPECT_THROW(model.train({}, n, short_run(1)), InvalidInputError);
  SdfSamples broken;
  broken.points = {0, 0, 0, 1, 1, 1};
  broken.sdf = {0.1f};
  EXPECT_THROW(model.train({broken}, n, short_run(1)), InvalidInputError);
  broken.points.resize(3);
  broken.sdf = {NAN};
  EXPECT_THROW(model.train({broken}, n, short_run(1)), InvalidInputError);
  EXPECT_THROW(reconstruct_mesh(model, std::vector<float>(8, 0.f), {.resolution = 4}), InvalidInputError);
}

TEST_F(LearnTrainedSpheres, TrainingDecreasesTheLoss) {
  EXPECT_EQ(report_->steps_done, 300);
  EXPECT_LT(report_->final_loss, 0.3 * report_->first_loss) << report_->summary();
  EXPECT_EQ(model_->num_codes(), 2);
  EXPECT_EQ(model_->find_code("large"), 1);
  EXPECT_EQ(model_->find_code("none"), -1);
}

TEST_F(LearnTrainedSpheres, ReconstructionsAreTheSpheresInMetres) {
  for (int i = 0; i < 2; ++i) {
    const double r = i == 0 ? 0.03 : 0.05;
    const geom::Mesh rec = reconstruct_mesh(*model_, model_->code(i), {.resolution = 32, .coarse_step = 2, .threads = 1});
    ASSERT_FALSE(rec.empty());
    EXPECT_TRUE(geom::check_topology(rec).watertight);
    EXPECT_NEAR(mean_radius(rec), r, 0.004) << model_->code_id(i);
    const ChamferResult cd = chamfer_distance(rec, i == 0 ? data_->small : data_->large, 4000);
    EXPECT_LT(cd.chamfer_mm, 3.0) << model_->code_id(i);
  }
}

TEST_F(LearnTrainedSpheres, CoarseToFineDecodingGivesTheDenseSurface) {
  // 33 nodes per axis from 9 (step 4), and 65 from 33 (step 2, the default step).
  for (const auto& [resolution, step] : {std::pair{33, 4}, std::pair{65, 2}}) {
    for (int shape = 0; shape < 2; ++shape) {
      const geom::Mesh dense =
          reconstruct_mesh(*model_, model_->code(shape), {.resolution = resolution, .coarse_step = 1, .threads = 1});
      const geom::Mesh fast =
          reconstruct_mesh(*model_, model_->code(shape), {.resolution = resolution, .coarse_step = step, .threads = 1});
      ASSERT_EQ(dense.num_vertices(), fast.num_vertices()) << resolution << " " << shape;
      EXPECT_EQ(dense.F, fast.F) << resolution << " " << shape;
      EXPECT_LT((dense.V - fast.V).cwiseAbs().maxCoeff(), 1e-6) << resolution << " " << shape;
    }
  }
}

TEST_F(LearnTrainedSpheres, InterpolationPathIsTheSameOnTwoThreads) {
  PathOptions o;
  o.count = 3;
  o.reconstruct.resolution = 24;
  o.reconstruct.threads = 1;
  const ShapePath one = interpolation_path(*model_, model_->code(0), model_->code(1), o);
  o.reconstruct.threads = 2;
  const ShapePath two = interpolation_path(*model_, model_->code(0), model_->code(1), o);
  EXPECT_EQ(one.key, two.key);  // the thread count is not part of the cache key
  ASSERT_EQ(two.meshes.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(one.meshes[i].V, two.meshes[i].V) << i;
    EXPECT_EQ(one.meshes[i].F, two.meshes[i].F) << i;
  }
  o.reconstruct.threads = 0;
  EXPECT_THROW(interpolation_path(*model_, model_->code(0), model_->code(1), o), InvalidInputError);
}

TEST_F(LearnTrainedSpheres, InterpolationPathHasMonotoneRadiiAndIsCached) {
  const std::string cache = oakink::testing::temp_dir();
  PathOptions o;
  o.count = 4;
  o.reconstruct.resolution = 24;
  o.reconstruct.threads = 1;
  o.cache_dir = cache;
  const ShapePath p = interpolation_path(*model_, model_->code(0), model_->code(1), o);
  ASSERT_EQ(p.meshes.size(), 4u);
  EXPECT_FALSE(p.from_cache);
  const std::vector<double> w = {0.2, 0.4, 0.6, 0.8};
  double previous = 0.03 - 0.003;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(p.weights[i], w[i], 1e-12);
    const double r = mean_radius(p.meshes[i]);
    EXPECT_GT(r, previous + 1e-4) << "shape " << i;
    previous = r;
  }
  EXPECT_LT(previous, 0.05 + 0.003);
  const ShapePath again = interpolation_path(*model_, model_->code(0), model_->code(1), o);
  EXPECT_TRUE(again.from_cache);
  EXPECT_EQ(again.key, p.key);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(again.meshes[i].V, p.meshes[i].V);
  // Another count is another key.
  o.count = 2;
  EXPECT_FALSE(interpolation_path(*model_, model_->code(0), model_->code(1), o).from_cache);
  EXPECT_THROW(interpolation_path(*model_, model_->code(0), {1.f}, o), InvalidInputError);
  o.count = 0;
  EXPECT_THROW(interpolation_path(*model_, model_->code(0), model_->code(1), o), InvalidInputError);
}

TEST_F(LearnTrainedSpheres, CodeOfANewShapeByAutoDecoding) {
  // A 40 mm sphere, never seen in training, lies between the two training spheres.
  const SdfSamples s = sample_sdf(sphere(0.04), data_->norm, few(20000, 9), "mid");
  FitReport r;
  FitOptions f;
  f.iterations = 150;
  f.samples_per_iteration = 2000;
  f.threads = 1;
  const std::vector<float> code = model_->fit_code(s, f, &r);
  EXPECT_LT(r.final_loss, r.first_loss);
  const geom::Mesh rec = reconstruct_mesh(*model_, code, {.resolution = 32, .coarse_step = 2, .threads = 1});
  EXPECT_NEAR(mean_radius(rec), 0.04, 0.004);
}

TEST_F(LearnTrainedSpheres, SaveAndLoadKeepTheModel) {
  const std::string dir = oakink::testing::temp_dir();
  const std::string path = dir + "/spheres.pt";
  model_->save(path);
  const DeepSdf back = DeepSdf::load(path);
  EXPECT_EQ(back.fingerprint(), model_->fingerprint());
  EXPECT_EQ(back.code_id(0), "small");
  EXPECT_DOUBLE_EQ(back.normalization().scale_per_m, data_->norm.scale_per_m);
  const std::vector<float> pts = {0, 0, 0, 0.5f, 0.1f, -0.2f};
  EXPECT_EQ(back.decode(back.code(1), pts), model_->decode(model_->code(1), pts));
  EXPECT_THROW(DeepSdf::load(dir + "/missing.pt"), IOError);
  std::ofstream(dir + "/junk.pt") << "not a model";
  EXPECT_THROW(DeepSdf::load(dir + "/junk.pt"), IOError);
}

TEST(LearnCheckpoint, KilledAndResumedRunEqualsUninterruptedRun) {
  const Spheres d;
  const std::string dir = oakink::testing::temp_dir();
  TrainOptions t = short_run(20);
  t.samples_per_shape = 256;
  t.checkpoint_every = 5;
  t.lr_decay_every = 8;  // the schedule must continue, too

  DeepSdf straight(tiny(), 3);
  const TrainReport a = straight.train(d.samples, d.norm, t);

  t.checkpoint_path = dir + "/run.ckpt";
  TrainOptions killed = t;
  killed.on_step = [](int step, double) { return step < 12; };  // dies after step 12, last checkpoint at 10
  DeepSdf first(tiny(), 3);
  const TrainReport k = first.train(d.samples, d.norm, killed);
  EXPECT_EQ(k.steps_done, 12);
  DeepSdf resumed(tiny(), 3);
  const TrainReport b = resumed.train(d.samples, d.norm, t);
  EXPECT_EQ(b.resumed_from_step, 10);
  EXPECT_EQ(b.steps_done, 20);
  EXPECT_EQ(b.final_loss, a.final_loss);
  EXPECT_EQ(resumed.fingerprint(), straight.fingerprint());

  // A checkpoint of another run is refused, not silently continued.
  TrainOptions other = t;
  other.seed = 8;
  DeepSdf wrong(tiny(), 3);
  EXPECT_THROW(wrong.train(d.samples, d.norm, other), InvalidInputError);
  std::ofstream(dir + "/junk.ckpt") << "garbage";
  other = t;
  other.checkpoint_path = dir + "/junk.ckpt";
  EXPECT_THROW(wrong.train(d.samples, d.norm, other), IOError);
}

TEST(LearnChamfer, ConcentricSpheresAreTheirRadiusDifferenceApart) {
  // Two independent uniform samplings of one surface: the mean nearest-neighbour distance of a
  // planar Poisson process of density n / A, 1 / (2 sqrt(n / A)).
  const geom::Mesh s = sphere(0.03);
  const ChamferResult same = chamfer_distance(s, s, 5000);
  EXPECT_NEAR(same.chamfer_mm, 1e3 * 0.5 * std::sqrt(geom::surface_area(s) / 5000), 0.08);
  const ChamferResult cd = chamfer_distance(sphere(0.03), sphere(0.035), 5000);
  EXPECT_NEAR(cd.a_to_b_mm, 5.0, 0.4);
  EXPECT_NEAR(cd.b_to_a_mm, 5.0, 0.4);
  EXPECT_THROW(chamfer_distance(geom::Mesh{}, sphere(0.03)), InvalidInputError);
}

}  // namespace
}  // namespace oakink::learn
