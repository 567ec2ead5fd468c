// What the gen module writes and reads back as a trained model: state dicts in torch.save's
// format (read back exactly here; loaded by PyTorch's torch.load + strict load_state_dict and
// run to the same outputs when python3-torch is installed), .npy files, the model folder
// (model.json + coarsenet.pt + refinenet.pt + bps_basis.npy, with its refusals), and sampling
// grasps of a mesh with a model (determinism by seed, the mesh's frame, intents).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <nlohmann/json.hpp>

#include "testing/npy_fixtures.hpp"
#include "geom/shapes.hpp"
#include "hand/pickle_fixtures.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/gen/model_dir.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/gen/random.hpp"
#include "oakink/gen/sample.hpp"
#include "oakink/gen/state_dict.hpp"
#include "oakink/core/zip.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/params_json.hpp"
#include "testing/testing.hpp"

namespace oakink::gen {
namespace {

namespace fs = std::filesystem;

// The test's own folder (testing::temp_dir, removed when the test passes).
struct TempDir {
  fs::path path = oakink::testing::temp_dir();
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

const hand::HandModel& small_hand() {
  static const hand::HandModel m = hand::build_open_hand({.subdivisions = 0, .pca_samples = 60});
  return m;
}

RowMatXd random_rows(int rows, int cols, double lo, double hi, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  RowMatXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(g);
  return m;
}

void write_rows(const std::string& path, const RowMatXd& m) {
  write_npy(path, {m.rows(), m.cols()}, std::vector<double>(m.data(), m.data() + m.size()));
}
RowMatXd read_rows(const std::string& path) {
  const NpyArray a = read_npy(path);
  RowMatXd m(a.shape.at(0), a.size() / a.shape.at(0));
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = a.values[std::size_t(i)];
  return m;
}

TEST(ZipWriter, ArchivesReadBackWithAlignedMembersAndNothingAfterFinish) {
  ZipWriter w(64);
  w.add("a/first", "hello");
  const std::string big(1000, 'x');
  w.add("a/data/0", big);
  w.add("a/empty", "");
  const std::vector<std::uint8_t> bytes = w.finish();
  EXPECT_THROW(w.add("late", "x"), IOError);
  const ZipArchive z(bytes, "memory");
  ASSERT_EQ(z.entries().size(), 3u);
  for (const ZipEntry& e : z.entries()) EXPECT_EQ(e.data_offset % 64, 0u) << e.name;
  const auto got = z.read(*z.find("a/data/0"));
  EXPECT_EQ(std::string(got.begin(), got.end()), big);
  EXPECT_TRUE(z.read(*z.find("a/empty")).empty());
  EXPECT_EQ(test::crc32(std::vector<std::uint8_t>(big.begin(), big.end())), z.find("a/data/0")->crc32);
}

TEST(Npy, WrittenFilesReadBackExactly) {
  TempDir t;
  const std::vector<double> v{1.5, -2.25, 1e-300, 3.141592653589793, 0, 7};
  write_npy(t / "a.npy", {2, 3}, v);
  const NpyArray a = read_npy(t / "a.npy");
  EXPECT_EQ(a.dtype, "<f8");
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(a.values, v);
  write_npy(t / "b.npy", {6}, v);
  EXPECT_EQ(read_npy(t / "b.npy").shape_str(), "(6,)");
  EXPECT_THROW(write_npy(t / "c.npy", {4}, v), IOError);
  EXPECT_FALSE(fs::exists(t / "c.npy"));
}

TEST(StateDictWriter, NetworksRoundTripExactlyInReferenceOrder) {
  TempDir t;
  const CoarseNet net(CoarseNetConfig{Variant::IntGen, 4, 1}, 5);
  write_state_dict(net.state_dict(), t / "c.pt", net.state_dict_keys());
  const StateDict back = read_state_dict(t / "c.pt");
  const StateDict want = net.state_dict();
  ASSERT_EQ(back.size(), want.size());
  for (const auto& [k, v] : want) {
    ASSERT_TRUE(back.count(k)) << k;
    EXPECT_EQ(back.at(k).dtype, v.dtype) << k;
    EXPECT_EQ(back.at(k).shape, v.shape) << k;
    EXPECT_EQ(back.at(k).values, v.values) << k;  // float32 values as double: exact
  }
  CoarseNet other(CoarseNetConfig{Variant::IntGen, 4, 1}, 6);
  other.load_state_dict(back, "c.pt");
  const RowMatXd z = random_rows(2, 16, -1, 1, 1), bps = random_rows(2, 4096, 0, 0.1, 2);
  Condition c;
  c.intent = {0, 3};
  EXPECT_EQ((net.decode(z, bps, c).pose6d - other.decode(z, bps, c).pose6d).cwiseAbs().maxCoeff(), 0.0);

  StateDict bad;
  bad["x"] = StateTensor{"float16", {1}, {1.0}};
  EXPECT_THROW(write_state_dict(bad, t / "bad.pt"), IOError);
  bad["x"] = StateTensor{"float32", {2}, {1.0}};
  EXPECT_THROW(write_state_dict(bad, t / "bad.pt"), IOError);
  bad["x"] = StateTensor{"int64", {1}, {0.5}};
  EXPECT_THROW(write_state_dict(bad, t / "bad.pt"), IOError);
}

// PyTorch reads what oakink writes: torch.load + strict load_state_dict into the independent
// Python networks of make_reference_nets.py, same outputs on the same inputs.
TEST(StateDictWriter, PyTorchLoadsTheFilesAndComputesTheSameOutputs) {
  const auto python = test::find_python("import torch");
  if (!python) GTEST_SKIP() << "python3 with torch (Debian python3-torch) not found";
  TempDir t;
  for (const auto& [variant, name, intents] :
       {std::tuple{Variant::GraspGen, "grasp", 2}, std::tuple{Variant::IntGen, "intent", 4}}) {
    SCOPED_TRACE(name);
    const CoarseNet coarse(CoarseNetConfig{variant, intents, 1}, 11);
    const RefineNet refine(RefineNetConfig{}, 12);
    write_state_dict(coarse.state_dict(), t / "coarsenet.pt", coarse.state_dict_keys());
    write_state_dict(refine.state_dict(), t / "refinenet.pt", refine.state_dict_keys());
    const RowMatXd z = random_rows(3, 16, -1.5, 1.5, 3), bps = random_rows(3, 4096, 0, 0.12, 4);
    const RowMatXd h2o = random_rows(3, 778, 0, 0.05, 5), pose = random_rows(3, 96, -1, 1, 6),
                   transl = random_rows(3, 3, -0.1, 0.1, 7);
    write_rows(t / "z.npy", z);
    write_rows(t / "bps.npy", bps);
    write_rows(t / "h2o.npy", h2o);
    write_rows(t / "pose6d.npy", pose);
    write_rows(t / "transl.npy", transl);
    Condition c;
    if (variant == Variant::IntGen) {
      c.intent = {0, 2, 3};
      write_rows(t / "intent.npy", RowMatXd{{0}, {2}, {3}});
    }
    const std::string cmd = "'" + *python + "' '" + oakink::testing::source_dir() +
                            "/tests/gen/check_written_state_dict.py' '" + t.path.string() + "' " + name + " " +
                            std::to_string(intents) + " >'" + (t / "log.txt") + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << oakink::testing::read_text(t / "log.txt");
    const RawPose cp = coarse.decode(z, bps, c);
    const RawPose rp = refine.iterate(h2o, RowMatXd(), RawPose{pose, transl});
    EXPECT_LE((cp.pose6d - read_rows(t / "coarse_pose.npy")).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LE((cp.transl - read_rows(t / "coarse_transl.npy")).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LE((rp.pose6d - read_rows(t / "refine_pose.npy")).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LE((rp.transl - read_rows(t / "refine_transl.npy")).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_GT(cp.pose6d.cwiseAbs().maxCoeff(), 1e-3);  // not trivially zero
    // The file's key order is the modules' registration order (as torch.save writes it).
    std::ifstream keys(t / "keys.txt");
    std::vector<std::string> got;
    for (std::string line; std::getline(keys, line);) got.push_back(line);
    EXPECT_EQ(got, coarse.state_dict_keys());
  }
}

ModelInfo small_info(Variant v, int intents = 0) {
  ModelInfo i;
  i.variant = v;
  i.num_intents = intents;
  i.refine_iterations = 3;
  i.hand_model = small_hand().name;
  i.hand_vertices = small_hand().num_vertices();
  i.basis_fingerprint = bps_fingerprint(default_bps_basis());
  i.train_points = 256;
  i.category = "mug";
  i.train_digest = "abc";
  i.val_digest = "def";
  i.train_grasps = 10;
  i.val_grasps = 2;
  i.epochs = 3;
  i.steps = 12;
  i.seed = 23;
  i.trainer_signature = R"({"variant": "GraspGen"})";
  i.has_val = true;
  i.coarse_val.total = 0.5;
  i.refine_val.total = 0.25;
  return i;
}

GenModel small_model(Variant v, int intents, std::uint64_t seed) {
  const ModelInfo info = small_info(v, intents);
  return GenModel{"memory", info, CoarseNet(CoarseNetConfig{v, v == Variant::IntGen ? intents : 2, 1}, seed),
                  RefineNet(RefineNetConfig{v == Variant::HoverGen ? Variant::HoverGen : Variant::GraspGen, 3, 1,
                                            small_hand().num_vertices()},
                            seed + 1),
                  default_bps_basis()};
}

TEST(ModelDir, SavesAndLoadsTheSameNetworksAndDescription) {
  TempDir t;
  const GenModel m = small_model(Variant::IntGen, 4, 3);
  save_model(t / "m", m.coarse, m.refine, m.info, m.basis);
  for (const char* f : {"model.json", "coarsenet.pt", "refinenet.pt", "bps_basis.npy"}) EXPECT_TRUE(fs::exists(t / ("m/" + std::string(f)))) << f;
  const GenModel back = load_model(t / "m", small_hand(), Variant::IntGen);
  EXPECT_EQ(back.info.variant, Variant::IntGen);
  EXPECT_EQ(back.info.num_intents, 4);
  EXPECT_EQ(back.info.hand_vertices, small_hand().num_vertices());
  EXPECT_EQ(back.info.train_digest, "abc");
  EXPECT_EQ(back.info.steps, 12);
  EXPECT_DOUBLE_EQ(back.info.refine_val.total, 0.25);
  EXPECT_FALSE(back.info.created.empty());
  EXPECT_EQ(back.basis, m.basis);
  const RowMatXd z = random_rows(2, 16, -1, 1, 9), bps = random_rows(2, 4096, 0, 0.1, 10);
  Condition c;
  c.intent = {1, 2};
  EXPECT_EQ((back.coarse.decode(z, bps, c).transl - m.coarse.decode(z, bps, c).transl).cwiseAbs().maxCoeff(), 0.0);
  const auto json = nlohmann::json::parse(oakink::testing::read_text(t / "m/model.json"));
  EXPECT_EQ(json.at("format"), "oakink-gen-model");
  EXPECT_EQ(json.at("task"), "intgen");
  EXPECT_EQ(json.at("data").at("split_law"), "md5(object id) mod 10: 0-7 train, 8 val, 9 test");
}

TEST(ModelDir, RefusesAnotherTaskAnotherHandAReplacedBasisAndNonModels) {
  TempDir t;
  const GenModel m = small_model(Variant::GraspGen, 0, 3);
  save_model(t / "m", m.coarse, m.refine, m.info, m.basis);
  try {
    load_model(t / "m", small_hand(), Variant::IntGen);
    FAIL() << "another task was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("graspgen, not intgen"), std::string::npos) << e.what();
  }
  hand::HandModel other = small_hand();
  other.name = "some-other-hand";
  try {
    load_model(t / "m", other);
    FAIL() << "another hand model was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("some-other-hand"), std::string::npos) << e.what();
  }
  geom::MatX3d shifted = m.basis;
  shifted(0, 0) += 1e-3;
  write_npy(t / "m/bps_basis.npy", {shifted.rows(), 3}, [&] {
    std::vector<double> v;
    for (Eigen::Index r = 0; r < shifted.rows(); ++r)
      for (int c = 0; c < 3; ++c) v.push_back(shifted(r, c));
    return v;
  }());
  EXPECT_THROW(load_model(t / "m", small_hand()), IOError);
  EXPECT_THROW(load_model(t.path.string(), small_hand()), IOError);  // no model.json
  EXPECT_THROW(save_model(t / "x", m.coarse, m.refine, small_info(Variant::IntGen, 4), m.basis), InvalidInputError);
  // A model.json of a newer format version.
  save_model(t / "n", m.coarse, m.refine, m.info, m.basis);
  auto j = nlohmann::json::parse(oakink::testing::read_text(t / "n/model.json"));
  j["version"] = kModelFormatVersion + 1;
  std::ofstream(t / "n/model.json") << j.dump();
  EXPECT_THROW(read_model_info(t / "n"), IOError);
}

geom::Mesh test_object(const geom::Vec3& offset) {
  return geom::shapes::make_box(offset + geom::Vec3(-0.03, -0.04, -0.05), offset + geom::Vec3(0.03, 0.04, 0.05));
}

TEST(Sample, SameSeedSameGraspsInTheMeshFrame) {
  const GenModel m = small_model(Variant::GraspGen, 0, 7);
  const hand::HandLayer layer(small_hand());
  SampleOptions o;
  o.count = 3;
  o.num_points = 300;
  o.seed = 4;
  const SampleResult a = sample_grasps(m, layer, test_object(geom::Vec3::Zero()), o);
  ASSERT_EQ(a.grasps.size(), 3u);
  EXPECT_EQ(a.refine.iterations, 3);
  EXPECT_EQ(a.refine.mean_h2o_m.size(), 3u);
  const SampleResult b = sample_grasps(m, layer, test_object(geom::Vec3::Zero()), o);
  EXPECT_EQ(a.grasps[2].pose, b.grasps[2].pose);
  EXPECT_EQ(a.grasps[2].tsl, b.grasps[2].tsl);
  EXPECT_NE(a.grasps[0].z, a.grasps[1].z);
  o.seed = 5;
  EXPECT_NE(sample_grasps(m, layer, test_object(geom::Vec3::Zero()), o).grasps[0].z, a.grasps[0].z);
  o.seed = 4;
  // The same object moved: the same grasps, moved with it (the networks see the centred object).
  const geom::Vec3 offset(0.3, -0.2, 0.1);
  const SampleResult moved = sample_grasps(m, layer, test_object(offset), o);
  EXPECT_LE((moved.center_m - a.center_m - offset).norm(), 1e-12);
  for (std::size_t g = 0; g < 3; ++g) {
    EXPECT_LE((moved.grasps[g].tsl - a.grasps[g].tsl - offset).norm(), 1e-5) << g;
    geom::MatX3d v = a.grasps[g].verts;
    v.rowwise() += offset.transpose();
    EXPECT_LE((moved.grasps[g].verts - v).cwiseAbs().maxCoeff(), 1e-5) << g;
  }
  // The vertices are what `hand forward` makes of pose / shape / tsl.
  hand::HandOutput out = layer.make_output();
  layer.forward(a.grasps[1].pose, a.grasps[1].shape, a.grasps[1].tsl, out);
  EXPECT_LE((out.verts - a.grasps[1].verts).cwiseAbs().maxCoeff(), 1e-12);
  // Left hands: what the mirrored model (as the repository poses left hands) makes of the
  // sampled parameters is the sampled mesh, and it is the right sample of the mirrored object
  // mirrored back.
  o.side = hand::Side::Left;
  const SampleResult l = sample_grasps(m, layer, test_object(offset), o);
  const hand::HandModel left_model = hand::mirror_model(small_hand());
  const hand::HandLayer left_layer(left_model);
  hand::HandOutput lo = left_layer.make_output();
  left_layer.forward(l.grasps[0].pose, l.grasps[0].shape, l.grasps[0].tsl, lo);
  EXPECT_LE((lo.verts - l.grasps[0].verts).cwiseAbs().maxCoeff(), 1e-9);
  o.side = hand::Side::Right;
  const SampleResult rm = sample_grasps(m, layer, mirror_mesh_x(test_object(offset)), o);
  geom::MatX3d back = rm.grasps[0].verts;
  back.col(0) *= -1;
  EXPECT_LE((back - l.grasps[0].verts).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((l.center_m - geom::Vec3(-rm.center_m.x(), rm.center_m.y(), rm.center_m.z())).norm(), 1e-12);
  // No refinement: CoarseNet's hands.
  o.refine_iterations = 0;
  EXPECT_EQ(sample_grasps(m, layer, test_object(geom::Vec3::Zero()), o).refine.iterations, 0);
}

TEST(Sample, IntentsAreRequiredByIntGenAndRefusedByGraspGen) {
  const hand::HandLayer layer(small_hand());
  SampleOptions o;
  o.count = 2;
  o.num_points = 200;
  const GenModel gg = small_model(Variant::GraspGen, 0, 7);
  o.intent = 0;
  EXPECT_THROW(sample_grasps(gg, layer, test_object(geom::Vec3::Zero()), o), InvalidInputError);
  const GenModel ig = small_model(Variant::IntGen, 4, 7);
  o.intent = -1;
  EXPECT_THROW(sample_grasps(ig, layer, test_object(geom::Vec3::Zero()), o), InvalidInputError);
  o.intent = 4;
  EXPECT_THROW(sample_grasps(ig, layer, test_object(geom::Vec3::Zero()), o), InvalidInputError);
  o.intent = 0;
  const SampleResult use = sample_grasps(ig, layer, test_object(geom::Vec3::Zero()), o);
  o.intent = 1;
  const SampleResult hold = sample_grasps(ig, layer, test_object(geom::Vec3::Zero()), o);
  EXPECT_EQ(use.grasps[0].z, hold.grasps[0].z);      // same seed, same latent code
  EXPECT_NE(use.grasps[0].pose, hold.grasps[0].pose);  // the intent changes the decoded hand
  hand::HandModel other = small_hand();
  other.name = "x";
  const hand::HandLayer other_layer(other);
  EXPECT_THROW(sample_grasps(gg, other_layer, test_object(geom::Vec3::Zero()), SampleOptions{}), InvalidInputError);
}

TEST(Sample, HoverGenSamplesReceiversForTheGiversHand) {
  const hand::HandLayer layer(small_hand());
  const GenModel hg = small_model(Variant::HoverGen, 0, 7);
  const geom::Vec3 offset(0.2, 0.1, -0.1);
  SampleOptions o;
  o.count = 2;
  o.num_points = 200;
  EXPECT_THROW(sample_grasps(hg, layer, test_object(offset), o), InvalidInputError);  // no giver
  GiverHand giver;
  giver.pose[0] = 0.3;
  giver.pose[10] = 0.2;
  giver.transl = offset + geom::Vec3(0.0, 0.09, 0.0);
  o.giver = giver;
  const SampleResult a = sample_grasps(hg, layer, test_object(offset), o);
  ASSERT_EQ(a.grasps.size(), 2u);
  EXPECT_EQ(a.refine.iterations, 3);
  EXPECT_EQ(sample_grasps(hg, layer, test_object(offset), o).grasps[1].pose, a.grasps[1].pose);  // same seed
  // The giver is an input of both networks: another giver, other receivers from the same z.
  GiverHand moved = giver;
  moved.transl += geom::Vec3(0.0, -0.18, 0.0);
  o.giver = moved;
  const SampleResult b = sample_grasps(hg, layer, test_object(offset), o);
  EXPECT_EQ(a.grasps[0].z, b.grasps[0].z);
  EXPECT_NE(a.grasps[0].pose, b.grasps[0].pose);
  // Both move with the object: the same scene shifted gives the same receivers shifted.
  o.giver = giver;
  o.giver->transl -= offset;
  const SampleResult c = sample_grasps(hg, layer, test_object(geom::Vec3::Zero()), o);
  EXPECT_LE((c.grasps[0].tsl + offset - a.grasps[0].tsl).norm(), 1e-5);
  // A giver is HoverGen's input only; HoverGen samples right receivers only.
  const GenModel gg = small_model(Variant::GraspGen, 0, 7);
  EXPECT_THROW(sample_grasps(gg, layer, test_object(offset), o), InvalidInputError);
  o.side = hand::Side::Left;
  EXPECT_THROW(sample_grasps(hg, layer, test_object(offset), o), InvalidInputError);
}

// numpy's legacy stream: np.random.seed(s); np.random.normal(0, 1, (3, 16)) printed by numpy
// itself, against NumpyRandomState; and sample_grasps' latent codes under numpy_z.
TEST(Sample, NumpyZIsNumpysLegacyNormalStream) {
  const auto py = test::find_python("import numpy");
  if (!py) GTEST_SKIP() << "python3 with numpy not found (python3-numpy)";
  TempDir t;
  for (std::uint32_t seed : {0u, 23u, 4294967295u}) {
    const std::string out = t / ("z" + std::to_string(seed) + ".txt");
    const std::string cmd = "'" + *py + "' -c 'import numpy as np; np.random.seed(" + std::to_string(seed) +
                            "); print(\" \".join(repr(float(v)) for v in np.random.normal(0.0, 1.0, size=(3, 16)).ravel()))' >'" +
                            out + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::istringstream in(oakink::testing::read_text(out));
    NumpyRandomState numpy(seed);
    for (int k = 0; k < 48; ++k) {
      double want = 0;
      ASSERT_TRUE(in >> want) << "value " << k;
      ASSERT_NEAR(numpy.gauss(), want, 1e-12) << "seed " << seed << " value " << k;
    }
    if (seed != 23u) continue;
    // The same codes as the latent samples of 3 grasps.
    const GenModel m = small_model(Variant::GraspGen, 0, 7);
    const hand::HandLayer layer(small_hand());
    SampleOptions o;
    o.count = 3;
    o.num_points = 200;
    o.seed = seed;
    o.numpy_z = true;
    const SampleResult r = sample_grasps(m, layer, test_object(geom::Vec3::Zero()), o);
    NumpyRandomState again(seed);
    for (const GeneratedGrasp& g : r.grasps)
      for (int k = 0; k < 16; ++k) ASSERT_EQ(g.z[k], again.gauss());
    o.seed = std::uint64_t(1) << 33;
    EXPECT_THROW(sample_grasps(m, layer, test_object(geom::Vec3::Zero()), o), InvalidInputError);
  }
}

// Reference networks (PyTorch state dicts with the reference names, written by
// make_reference_nets.py with random weights: MANO-sized RefineNet) imported with a
// MANO-structured hand (the full-size fixture of tests/hand), then sampled.
TEST(ImportModel, ReferenceStateDictsBecomeAModelFolderThatSamples) {
  const auto python = test::find_python("import torch");
  if (!python) GTEST_SKIP() << "python3 with torch (Debian python3-torch) not found";
  const auto mano = hand::test::mano_fixture_dir();
  if (!mano) GTEST_SKIP() << "python3 with numpy not found: no MANO-structured fixture";
  TempDir t;
  const std::string cmd = "'" + *python + "' '" + oakink::testing::source_dir() + "/tests/gen/make_reference_nets.py' '" +
                          t.path.string() + "' >'" + (t / "log.txt") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << oakink::testing::read_text(t / "log.txt");
  const hand::HandModel mano_hand = hand::model_from_spec(*mano + "/MANO_RIGHT.pkl");
  ASSERT_EQ(mano_hand.num_vertices(), 778);
  ImportOptions o;
  o.coarse_path = t / "coarse_grasp.pt";
  o.refine_path = t / "refine_grasp.pt";
  const ModelInfo info = import_model(t / "m", mano_hand, o);
  EXPECT_EQ(info.hand_vertices, 778);
  EXPECT_EQ(info.convention, TranslConvention::GrabNet);
  EXPECT_NE(info.imported_coarse.find("coarse_grasp.pt"), std::string::npos);
  const GenModel m = load_model(t / "m", mano_hand, Variant::GraspGen);
  // The same weights as the file.
  const CoarseNet direct = CoarseNet::load(t / "coarse_grasp.pt");
  const RowMatXd z = random_rows(2, 16, -1, 1, 21), bps = random_rows(2, 4096, 0, 0.1, 22);
  EXPECT_EQ((m.coarse.decode(z, bps).pose6d - direct.decode(z, bps).pose6d).cwiseAbs().maxCoeff(), 0.0);
  const hand::HandLayer layer(mano_hand);
  SampleOptions so;
  so.count = 2;
  so.num_points = 256;
  const SampleResult r = sample_grasps(m, layer, test_object(geom::Vec3(0.1, 0, 0)), so);
  ASSERT_EQ(r.grasps.size(), 2u);
  EXPECT_TRUE(r.grasps[0].verts.allFinite());
  EXPECT_EQ(r.grasps[0].verts.rows(), 778);
  // The open hand (1,754 vertices) does not fit a MANO-sized RefineNet: refused, saying why.
  try {
    import_model(t / "bad", hand::open_hand(), o);
    FAIL() << "a RefineNet for 778 vertices was imported for the open hand";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("refine_grasp.pt"), std::string::npos) << e.what();
  }
  o.variant = Variant::IntGen;  // a GraspGen CoarseNet is not an IntGen one
  EXPECT_THROW(import_model(t / "bad2", mano_hand, o), Error);
  // HoverGen's networks import, load and sample receivers for a giver.
  ImportOptions h;
  h.variant = Variant::HoverGen;
  h.coarse_path = t / "coarse_handover.pt";
  h.refine_path = t / "refine_handover.pt";
  h.convention = TranslConvention::OakInk;
  EXPECT_EQ(import_model(t / "h", mano_hand, h).variant, Variant::HoverGen);
  const GenModel hm = load_model(t / "h", mano_hand, Variant::HoverGen);
  so.giver = GiverHand{};
  so.giver->transl = geom::Vec3(0.1, 0.1, 0);
  const SampleResult hr = sample_grasps(hm, layer, test_object(geom::Vec3(0.1, 0, 0)), so);
  ASSERT_EQ(hr.grasps.size(), 2u);
  EXPECT_TRUE(hr.grasps[1].verts.allFinite());
  h.refine_path = t / "refine_grasp.pt";  // GraspGen's RefineNet lacks the h2h inputs
  EXPECT_THROW(import_model(t / "bad3", mano_hand, h), Error);
}

}  // namespace
}  // namespace oakink::gen
