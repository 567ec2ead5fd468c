// CoarseNet / RefineNet and their IntGen / HoverGen variants: parameter counts and names of
// the reference, state dicts written by PyTorch, and parity with a PyTorch transcription of
// the architectures (make_reference_nets.py, run at test time when python3 imports torch).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

#include "testing/npy_fixtures.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/gen/distances.hpp"
#include "oakink/gen/networks.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/hand/open_hand.hpp"
#include "testing/testing.hpp"

namespace oakink::gen {
namespace {

bool has(const std::vector<std::string>& keys, const std::string& k) {
  return std::find(keys.begin(), keys.end(), k) != keys.end();
}

TEST(Networks, ParameterCountsAreTheReferences) {
  // GENERATION.md section 1 "Parameter counts".
  const CoarseNet grasp;
  EXPECT_EQ(grasp.num_parameters(), 14039707);
  EXPECT_EQ(grasp.num_decoder_parameters(), 7036003);
  EXPECT_EQ(CoarseNet({.variant = Variant::IntGen, .num_intents = 2}).num_parameters(), 14088923);
  EXPECT_EQ(CoarseNet({.variant = Variant::HoverGen}).num_parameters(), 14076595);
  EXPECT_EQ(RefineNet().num_parameters(), 3261047);
  EXPECT_EQ(RefineNet({.variant = Variant::HoverGen}).num_parameters(), 5053559);
  EXPECT_THROW(RefineNet({.variant = Variant::IntGen}), InvalidInputError);
}

TEST(Networks, StateDictKeysAreTheReferenceNames) {
  const std::vector<std::string> c = CoarseNet().state_dict_keys();
  for (const char* k : {"enc_bn0.weight", "enc_bn1.running_mean", "enc_bn1.num_batches_tracked", "enc_rb1.fc1.weight",
                        "enc_rb1.bn1.bias", "enc_rb1.fc2.weight", "enc_rb1.bn2.running_var", "enc_rb1.fc3.bias",
                        "enc_rb2.fc3.weight", "enc_mu.weight", "enc_var.bias", "dec_bn1.weight", "dec_rb1.fc1.weight",
                        "dec_rb2.fc3.weight", "dec_pose.weight", "dec_trans.bias"})
    EXPECT_TRUE(has(c, k)) << k;
  EXPECT_EQ(c.size(), 3 * 5 /* BN: weight, bias + 3 buffers */ + 4 * (3 * 2 + 2 * 5) /* ResBlocks */ + 4 * 2);
  EXPECT_TRUE(has(CoarseNet({.variant = Variant::IntGen}).state_dict_keys(), "intent_embed.weight"));
  const std::vector<std::string> r = RefineNet().state_dict_keys();
  for (const char* k : {"bn1.running_mean", "rb1.fc1.weight", "rb3.fc3.bias", "out_p.weight", "out_t.bias"})
    EXPECT_TRUE(has(r, k)) << k;
}

TEST(Networks, ChecksInputShapes) {
  const CoarseNet net;
  EXPECT_THROW(net.decode(RowMatXd::Zero(2, 16), RowMatXd::Zero(2, 4095)), InvalidInputError);
  EXPECT_THROW(net.encode(RowMatXd::Zero(1, 4096), RowMatXd::Zero(1, 9), RowMatXd::Zero(2, 3)), InvalidInputError);
  const CoarseNet intent({.variant = Variant::IntGen});
  Condition out_of_range;
  out_of_range.intent = {2};  // rows 0 and 1 only
  EXPECT_THROW(intent.decode(RowMatXd::Zero(1, 16), RowMatXd::Zero(1, 4096), out_of_range), InvalidInputError);
  EXPECT_THROW(intent.decode(RowMatXd::Zero(1, 16), RowMatXd::Zero(1, 4096)), InvalidInputError);
  const RawPose out = net.decode(RowMatXd::Zero(2, 16), RowMatXd::Constant(2, 4096, 0.05));
  EXPECT_EQ(out.pose6d.rows(), 2);
  EXPECT_EQ(out.pose6d.cols(), 96);
  EXPECT_EQ(out.transl.cols(), 3);
}

// The PyTorch side, made at most once per process and part ("coarse": the three CoarseNets,
// "refine": the two RefineNets) into a temporary folder.
class Reference : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { python_ = test::find_python("import torch"); }
  static void TearDownTestSuite() {
    for (const auto& [part, dir] : dirs_) std::filesystem::remove_all(dir);
    dirs_.clear();
  }
  void SetUp() override {
    if (!python_) GTEST_SKIP() << "python3 with torch (Debian python3-torch) not found: the PyTorch reference is made at test time";
  }
  // Runs make_reference_nets.py for the part (once) and reads its reference.npz.
  static bool make(const std::string& part) {
    part_ = part;
    if (dirs_.count(part)) return arrays_.count(part) > 0;
    const std::string dir = oakink::testing::process_temp_dir("gen_ref_" + part);
    dirs_[part] = dir;
    const std::string cmd = "'" + *python_ + "' '" + oakink::testing::source_dir() + "/tests/gen/make_reference_nets.py' '" +
                            dir + "' " + part + " >'" + dir + "/log.txt' 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      ADD_FAILURE() << "make_reference_nets.py failed: " << oakink::testing::read_text(dir + "/log.txt");
      return false;
    }
    arrays_[part] = read_npz(dir + "/reference.npz");
    return true;
  }
  static RowMatXd mat(const std::string& key) {
    const NpyArray& a = arrays_.at(part_).at(key);
    const Eigen::Index rows = a.shape.empty() ? 1 : a.shape[0];
    RowMatXd m(rows, a.size() / rows);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = a.values[std::size_t(i)];
    return m;
  }
  static double scalar(const std::string& key) { return arrays_.at(part_).at(key).values.at(0); }
  static void expect_close(const RowMatXd& got, const std::string& key) {
    const RowMatXd want = mat(key);
    ASSERT_EQ(got.rows(), want.rows()) << key;
    ASSERT_EQ(got.cols(), want.cols()) << key;
    const double err = (got - want).cwiseAbs().maxCoeff();
    EXPECT_LE(err, 1e-5) << key << ": max |C++ - PyTorch| = " << err;
    EXPECT_GT(want.cwiseAbs().maxCoeff(), 1e-3) << key << " is too small to test anything";
  }
  static std::string path(const std::string& file) { return dirs_.at(part_) + "/" + file; }
  static Condition condition(Variant v) {
    Condition c;
    if (v == Variant::IntGen)
      for (double i : arrays_.at(part_).at("intent").values) c.intent.push_back(int(i));
    if (v == Variant::HoverGen) {
      c.giver_rotation = mat("giver_rot");
      c.giver_transl = mat("giver_transl");
    }
    return c;
  }

  static inline std::optional<std::string> python_;
  static inline std::map<std::string, std::string> dirs_;
  static inline std::map<std::string, std::map<std::string, NpyArray>> arrays_;
  static inline std::string part_;  // the part the current test reads
};

TEST_F(Reference, CoarseNetVariantsMatchPyTorch) {
  if (!make("coarse")) return;
  for (const auto& [variant, name] : {std::pair{Variant::GraspGen, "grasp"}, std::pair{Variant::IntGen, "intent"},
                                      std::pair{Variant::HoverGen, "handover"}}) {
    SCOPED_TRACE(name);
    const CoarseNet net = CoarseNet::load(path(std::string("coarse_") + name + ".pt"), {.variant = variant});
    EXPECT_EQ(double(net.num_parameters()), scalar(std::string("coarse_") + name + "_params"));
    const Condition c = condition(variant);
    const Posterior q = net.encode(mat("bps"), mat("rot"), mat("transl"), c);
    expect_close(q.mu, std::string("coarse_") + name + "_mu");
    expect_close(q.std, std::string("coarse_") + name + "_std");
    const RawPose out = net.decode(mat("z"), mat("bps"), c);
    expect_close(out.pose6d, std::string("coarse_") + name + "_pose");
    expect_close(out.transl, std::string("coarse_") + name + "_trans");
    if (variant == Variant::GraspGen) {
      // The 6D layout and Gram-Schmidt of CRot2rotmat, on the network's own output.
      RowMatXd R(out.pose6d.rows(), 16 * 9);
      const std::vector<HandParams> hands = decode_poses(out);
      for (std::size_t b = 0; b < hands.size(); ++b)
        for (int j = 0; j < 16; ++j)
          for (int k = 0; k < 9; ++k) R(Eigen::Index(b), 9 * j + k) = hands[b].rotations[std::size_t(j)](k / 3, k % 3);
      expect_close(R, "coarse_grasp_rotmat");
    }
  }
}

TEST_F(Reference, RefineNetsMatchPyTorch) {
  if (!make("refine")) return;
  for (const auto& [variant, name] : {std::pair{Variant::GraspGen, "grasp"}, std::pair{Variant::HoverGen, "handover"}}) {
    SCOPED_TRACE(name);
    // refine_grasp.pt carries a `rhm_train.betas` like GrabNet's trainer may save: ignored.
    const RefineNet net = RefineNet::load(path(std::string("refine_") + name + ".pt"), {.variant = variant});
    EXPECT_EQ(double(net.num_parameters()), scalar(std::string("refine_") + name + "_params"));
    const RawPose out = net.iterate(mat("h2o"), variant == Variant::HoverGen ? mat("h2h") : RowMatXd(), {mat("pose6d"), mat("transl")});
    expect_close(out.pose6d, std::string("refine_") + name + "_pose");
    expect_close(out.transl, std::string("refine_") + name + "_trans");
  }
  StateDict sd = read_state_dict(path("refine_grasp.pt"));
  ASSERT_TRUE(sd.count("rhm_train.betas"));
  sd["extra.weight"] = sd.at("out_t.bias");
  RefineNet plain;
  EXPECT_THROW(plain.load_state_dict(sd, "sd"), IOError);
  // Three iterations with distances between them (the decode, the raw 6D accumulation).
  // make_reference_nets.py's synthetic_h2o: |t_x + t_y + t_z| + 1e-4 v, for both h2o and h2h.
  const HandDistanceFn synthetic = [](int, const HandParams& h) {
    HandDistances d;
    d.to_object.resize(kHandVertices);
    const double s = std::abs(h.transl[0] + h.transl[1] + h.transl[2]);
    for (int v = 0; v < kHandVertices; ++v) d.to_object[v] = s + 1e-4 * v;
    d.to_giver = d.to_object;
    return d;
  };
  const RowMatXd aa = mat("start_aa"), transl = mat("transl");
  std::vector<HandParams> start(std::size_t(aa.rows()));
  for (Eigen::Index b = 0; b < aa.rows(); ++b) {
    start[std::size_t(b)].pose = aa.row(b).transpose();
    start[std::size_t(b)].transl = transl.row(b).transpose();
  }
  for (const auto& [variant, name] : {std::pair{Variant::GraspGen, "grasp"}, std::pair{Variant::HoverGen, "handover"}}) {
    SCOPED_TRACE(name);
    const RefineNet net = RefineNet::load(path(std::string("refine_") + name + ".pt"), {.variant = variant});
    RefineReport report;
    const std::vector<HandParams> out = net.refine(start, synthetic, &report);
    EXPECT_EQ(report.mean_h2o_m.size(), 3u);
    RowMatXd R(aa.rows(), 16 * 9), t(aa.rows(), 3);
    for (Eigen::Index b = 0; b < aa.rows(); ++b) {
      t.row(b) = out[std::size_t(b)].transl.transpose();
      for (int j = 0; j < 16; ++j)
        for (int k = 0; k < 9; ++k) R(b, 9 * j + k) = out[std::size_t(b)].rotations[std::size_t(j)](k / 3, k % 3);
    }
    expect_close(t, std::string("refine3_") + name + "_trans");
    expect_close(R, std::string("refine3_") + name + "_rotmat");
  }
}

TEST_F(Reference, MismatchedStateDictsAreReportedKeyByKey) {
  if (!make("coarse")) return;
  // A GraspGen checkpoint into the IntGen network: wider encoder/decoder, no intent_embed.
  try {
    CoarseNet::load(path("coarse_grasp.pt"), {.variant = Variant::IntGen});
    FAIL() << "loaded a GraspGen CoarseNet into IntGen";
  } catch (const IOError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("coarse_grasp.pt: the state dict does not fit CoarseNet (IntGen)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("missing keys: intent_embed.weight"), std::string::npos) << msg;
    EXPECT_NE(msg.find("enc_bn1.weight (file [4108], network [4124])"), std::string::npos) << msg;
  }
  // A CoarseNet checkpoint into a RefineNet: everything missing and unexpected, lists cut short.
  try {
    RefineNet::load(path("coarse_handover.pt"));
    FAIL();
  } catch (const IOError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("missing keys: bn1.weight"), std::string::npos) << msg;
    EXPECT_NE(msg.find("unexpected keys: dec_bn1."), std::string::npos) << msg;
    EXPECT_NE(msg.find("more)"), std::string::npos) << msg;
  }
  // rhm_train.* is ignored by RefineNet only, and only that prefix.
  StateDict sd = read_state_dict(path("coarse_grasp.pt"));
  sd["rhm_train.betas"] = sd.at("enc_mu.bias");
  CoarseNet net;
  EXPECT_THROW(net.load_state_dict(sd, "sd"), IOError);
  sd.erase("rhm_train.betas");
  EXPECT_NO_THROW(net.load_state_dict(sd, "sd"));
  sd["extra.weight"] = sd.at("enc_mu.bias");
  EXPECT_THROW(net.load_state_dict(sd, "sd"), IOError);
}

// A MANO-sized (778-vertex) model cut from the open hand: the hand layer's skinning with the
// vertex count the networks need (the real MANO_RIGHT.pkl is not shipped).
hand::HandModel mano_sized_hand() {
  hand::HandModel m = hand::open_hand();
  const int V = kHandVertices;
  m.name = "open-hand-cut-to-778";
  m.v_template = m.v_template.topRows(V).eval();
  m.shapedirs = m.shapedirs.topRows(3 * V).eval();
  m.posedirs = m.posedirs.topRows(3 * V).eval();
  m.weights = m.weights.topRows(V).eval();
  m.J_regressor = RowMatXd::Zero(16, V);
  for (int j = 0; j < 16; ++j) m.J_regressor(j, 40 * j) = 1;
  std::vector<Eigen::RowVector3i> faces;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    if (m.faces.row(f).maxCoeff() < V) faces.push_back(m.faces.row(f));
  m.faces.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) m.faces.row(Eigen::Index(f)) = faces[f];
  m.tip_vertex_ids = {0, 1, 2, 3, 4};
  m.vertex_regions.clear();
  m.anchor_vertices.clear();
  m.anchor_weights.clear();
  return m;
}

TEST(Distances, FollowTheTranslConvention) {
  const hand::HandLayer layer(mano_sized_hand());
  geom::MatX3d object(3, 3);
  object << 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.1, 0.0;
  HandParams h;
  h.pose[3 * 5 + 1] = 0.4;  // bend a finger joint
  h.transl << 0.01, -0.02, 0.03;
  const MeshHandDistances grab(layer, object, TranslConvention::GrabNet);
  const MeshHandDistances oak(layer, object, TranslConvention::OakInk, grab.vertices(h));
  hand::HandOutput out = layer.make_output();
  layer.forward(h.pose.data(), nullptr, nullptr, out);
  const geom::MatX3d vg = grab.vertices(h), vo = oak.vertices(h);
  EXPECT_TRUE(vg.row(100).isApprox(out.verts.row(100) + h.transl.transpose()));
  EXPECT_TRUE(vo.row(100).isApprox(out.verts.row(100) - out.joints.row(4) + h.transl.transpose()));
  const HandDistances d = oak(0, h);
  ASSERT_EQ(d.to_object.size(), kHandVertices);
  for (int v : {0, 123, 777}) {
    double best = INFINITY;
    for (int i = 0; i < 3; ++i) best = std::min(best, (vo.row(v) - object.row(i)).norm());
    EXPECT_DOUBLE_EQ(d.to_object[v], best);
  }
  // The giver is the GrabNet-placed copy of the same hand: offset by joint 4 everywhere.
  EXPECT_NEAR(d.to_giver.maxCoeff(), out.joints.row(4).norm(), 0.02);
  EXPECT_TRUE(grab(0, h).to_giver.size() == 0);

  // The giver must come from the same model.
  EXPECT_THROW(MeshHandDistances(layer, object, TranslConvention::GrabNet, geom::MatX3d::Zero(10, 3)), InvalidInputError);
}

TEST(Distances, TheVertexCountComesFromTheModel) {
  // The open hand (1,754 vertices): one distance per vertex, and a RefineNet sized for it.
  const hand::HandLayer open(hand::open_hand());
  ASSERT_EQ(open.num_vertices(), 1754);
  geom::MatX3d object(2, 3);
  object << 0.0, 0.0, 0.0, 0.1, 0.05, 0.0;
  HandParams h;
  h.pose[3 * 2 + 2] = 0.3;
  const MeshHandDistances grab(open, object, TranslConvention::GrabNet);
  const MeshHandDistances handover(open, object, TranslConvention::GrabNet, grab.vertices(h));
  EXPECT_EQ(grab.num_vertices(), 1754);
  const geom::MatX3d v = grab.vertices(h);
  ASSERT_EQ(v.rows(), 1754);
  const HandDistances d = handover(0, h);
  ASSERT_EQ(d.to_object.size(), 1754);
  ASSERT_EQ(d.to_giver.size(), 1754);
  EXPECT_EQ(d.to_giver.maxCoeff(), 0.0);  // the giver is this very hand
  for (int i : {0, 877, 1753})
    EXPECT_DOUBLE_EQ(d.to_object[i], std::min((v.row(i) - object.row(0)).norm(), (v.row(i) - object.row(1)).norm()));
  EXPECT_THROW(MeshHandDistances(open, object, TranslConvention::GrabNet, mano_sized_hand().v_template), InvalidInputError);

  // The reference RefineNet (778) refuses these distances with both counts named ...
  std::vector<HandParams> start(1, h);
  try {
    RefineNet().refine(start, grab);
    FAIL() << "1,754 distances were fed to a 778-vertex RefineNet";
  } catch (const InvalidInputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("778"), std::string::npos) << msg;
    EXPECT_NE(msg.find("1754"), std::string::npos) << msg;
  }
  // ... a RefineNet with hand_vertices = 1,754 reads them. Its size: bn1 2 V, rb1 768 in +
  // 133,888 with in = V + 99, rb2 = rb3 768 (in + 512) + 133,888, out_p 49,248, out_t 1,539,
  // i.e. 2,306 V + 1,466,979 (V = 778: the reference 3,261,047).
  const RefineNet open_net({.hand_vertices = 1754});
  EXPECT_EQ(open_net.num_parameters(), 2306LL * 1754 + 1466979);
  EXPECT_EQ(RefineNet({.hand_vertices = 778}).num_parameters(), 2306LL * 778 + 1466979);
  RefineReport report;
  const auto out = open_net.refine(start, grab, &report);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(report.mean_h2o_m.size(), 3u);
  EXPECT_NEAR(report.mean_h2o_m[0], d.to_object.mean(), 1e-12);
  EXPECT_THROW(open_net.iterate(RowMatXd::Zero(1, 778), {}, {RowMatXd::Zero(1, 96), RowMatXd::Zero(1, 3)}),
               InvalidInputError);
  EXPECT_THROW(RefineNet({.hand_vertices = 0}), InvalidInputError);
}

TEST(Distances, DriveTheRefinementLoop) {
  const hand::HandLayer layer(mano_sized_hand());
  geom::MatX3d object = geom::MatX3d::Random(200, 3) * 0.05;
  const MeshHandDistances dist(layer, object, TranslConvention::GrabNet);
  int calls = 0;
  const RefineNet net({.iterations = 3});
  std::vector<HandParams> start(2);
  start[1].transl << 0.0, 0.05, 0.0;
  RefineReport report;
  const auto out = net.refine(start, [&](int sample, const HandParams& h) {
    ++calls;
    EXPECT_TRUE(sample == 0 || sample == 1);
    return dist(sample, h);
  }, &report);
  EXPECT_EQ(calls, 3 * 2);  // before each of the 3 iterations, per sample
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(report.mean_h2o_m.size(), 3u);
  EXPECT_NE(report.summary().find("3 iterations"), std::string::npos);
  EXPECT_THROW(net.refine(start, [](int, const HandParams&) { return HandDistances{Eigen::VectorXd::Zero(10), {}}; }),
               InvalidInputError);
}

TEST(Networks, TimingOfOneSampleAtBatchOne) {
  // Reported, not asserted: one CoarseNet decode and three RefineNet iterations, one thread.
  const CoarseNet coarse;
  const RefineNet refine;
  const RowMatXd z = RowMatXd::Zero(1, 16), bps = RowMatXd::Constant(1, 4096, 0.05);
  const RowMatXd h2o = RowMatXd::Constant(1, kHandVertices, 0.01);
  coarse.decode(z, bps);  // warm-up
  const int reps = 5;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) coarse.decode(z, bps);
  const auto t1 = std::chrono::steady_clock::now();
  RawPose s = coarse.decode(z, bps);
  for (int r = 0; r < reps; ++r)
    for (int i = 0; i < 3; ++i) s = refine.iterate(h2o, {}, s);
  const auto t2 = std::chrono::steady_clock::now();
  const double dec = std::chrono::duration<double, std::milli>(t1 - t0).count() / reps;
  const double ref = std::chrono::duration<double, std::milli>(t2 - t1).count() / reps;
  std::printf("[timing] CoarseNet decode %.2f ms, 3 RefineNet iterations %.2f ms (batch 1, 1 thread, networks only)\n",
              dec, ref);
  EXPECT_GT(dec, 0);
}

}  // namespace
}  // namespace oakink::gen
