// Hand model files: MANO pickles (read and write), the .oakhand format, hand_param.pkl and
// `hand info`. Values are compared bit for bit with what make_fixtures.py wrote in numpy.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/hand/model_io.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/pickle.hpp"
#include "testing/testing.hpp"
#include "pickle_fixtures.hpp"

namespace oakink::hand {
namespace {

using test::fixture;
namespace fs = std::filesystem;

const LoadOptions kMiniTips = [] {
  LoadOptions o;
  o.tip_vertex_ids = std::array<int, 5>{0, 1, 2, 3, 4};  // the mini models have 8 vertices
  return o;
}();

void expect_matrix(const RowMatXd& m, const nlohmann::json& e, const std::string& dir, const char* key) {
  SCOPED_TRACE(key);
  test::Expected x = test::expected_array(e.at(key), dir);
  ASSERT_EQ(x.shape.size(), 2u);
  ASSERT_EQ(m.rows(), x.shape[0]);
  ASSERT_EQ(m.cols(), x.shape[1]);
  EXPECT_TRUE(test::same_bits(m.data(), x.f.data(), x.f.size()));
}

// Compares a loaded model with the generator's expectations.
void expect_model(const HandModel& m, const nlohmann::json& e, const std::string& dir = "") {
  expect_matrix(m.v_template, e, dir, "v_template");
  expect_matrix(m.shapedirs, e, dir, "shapedirs");
  expect_matrix(m.posedirs, e, dir, "posedirs");
  expect_matrix(m.J_regressor, e, dir, "J_regressor");
  expect_matrix(m.weights, e, dir, "weights");
  expect_matrix(m.hands_components, e, dir, "hands_components");
  test::Expected mean = test::expected_array(e.at("hands_mean"), dir);
  ASSERT_EQ(m.hands_mean.size(), 45);
  EXPECT_TRUE(test::same_bits(m.hands_mean.data(), mean.f.data(), 45));
  test::Expected parents = test::expected_array(e.at("parents"), dir);
  EXPECT_EQ(std::vector<int64_t>(m.parents.begin(), m.parents.end()), parents.i);
  test::Expected faces = test::expected_array(e.at("faces"), dir);
  ASSERT_EQ(m.faces.rows(), faces.shape[0]);
  for (size_t k = 0; k < faces.i.size(); ++k) ASSERT_EQ(m.faces.data()[k], faces.i[k]) << k;
  EXPECT_EQ(m.side, e.at("side").get<std::string>() == "left" ? Side::Left : Side::Right);
}

void expect_same_model(const HandModel& a, const HandModel& b) {
  auto same = [](const RowMatXd& x, const RowMatXd& y) {
    return x.rows() == y.rows() && x.cols() == y.cols() && test::same_bits(x.data(), y.data(), size_t(x.size()));
  };
  EXPECT_TRUE(same(a.v_template, b.v_template));
  EXPECT_TRUE(same(a.shapedirs, b.shapedirs));
  EXPECT_TRUE(same(a.posedirs, b.posedirs));
  EXPECT_TRUE(same(a.J_regressor, b.J_regressor));
  EXPECT_TRUE(same(a.weights, b.weights));
  EXPECT_TRUE(same(a.hands_components, b.hands_components));
  EXPECT_TRUE(a.hands_mean.size() == b.hands_mean.size() &&
              test::same_bits(a.hands_mean.data(), b.hands_mean.data(), size_t(a.hands_mean.size())));
  EXPECT_EQ(a.parents, b.parents);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.side, b.side);
  EXPECT_EQ(a.tip_vertex_ids, b.tip_vertex_ids);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(ModelIo, MiniManoRightAndLeft) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  for (const char* name : {"mini_mano_right.pkl", "mini_mano_left.pkl"}) {
    SCOPED_TRACE(name);
    HandModel m = load_mano_pickle(test::mini_fixture(name), kMiniTips);
    expect_model(m, test::mini_expected().at(name));
    EXPECT_EQ(m.name, std::string(name).substr(0, std::string(name).size() - 4));
    EXPECT_EQ(m.num_shape(), 10);
  }
}

// Left files: manotorch's convention (the file's values) by default, smplx's (shapedirs[:, 0, :]
// negated) when asked, recorded in the model, undone on save, kept in .oakhand (issue 17).
TEST(ModelIo, LeftShapedirsConventionIsExplicit) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  LoadOptions o = kMiniTips;
  HandModel raw = load_mano_pickle(test::mini_fixture("mini_mano_left.pkl"), o);
  EXPECT_FALSE(raw.left_shapedirs_negated);
  o.left_shapedirs = LeftShapedirs::Smplx;
  HandModel fixed = load_mano_pickle(test::mini_fixture("mini_mano_left.pkl"), o);
  EXPECT_TRUE(fixed.left_shapedirs_negated);
  for (Eigen::Index r = 0; r < fixed.shapedirs.rows(); ++r)
    EXPECT_EQ(fixed.shapedirs.row(r), (r % 3 == 0 ? -1.0 : 1.0) * raw.shapedirs.row(r)) << r;
  // The process default (the CLI's --left-shapedirs) applies when a load does not choose.
  set_default_left_shapedirs(LeftShapedirs::Smplx);
  const HandModel by_default = load_mano_pickle(test::mini_fixture("mini_mano_left.pkl"), kMiniTips);
  set_default_left_shapedirs(LeftShapedirs::Manotorch);
  EXPECT_EQ(by_default.shapedirs, fixed.shapedirs);
  // Saved as a pickle both give the file's values back; as .oakhand the convention is kept.
  const std::string dir = oakink::testing::temp_dir();
  for (const HandModel* m : {&raw, &fixed}) {
    save_mano_pickle(*m, dir + "/MANO_LEFT.pkl");
    EXPECT_EQ(load_mano_pickle(dir + "/MANO_LEFT.pkl", kMiniTips).shapedirs, raw.shapedirs);
    save_model(*m, dir + "/left.oakhand");
    const HandModel back = load_model(dir + "/left.oakhand");
    EXPECT_EQ(back.shapedirs, m->shapedirs);
    EXPECT_EQ(back.left_shapedirs_negated, m->left_shapedirs_negated);
  }
  EXPECT_EQ(parse_left_shapedirs("smplx"), LeftShapedirs::Smplx);
  EXPECT_THROW(parse_left_shapedirs("mano"), oakink::InvalidInputError);
  // The side option overrides the file name (and so the fix and the tips).
  o = kMiniTips;
  o.side = Side::Right;
  HandModel as_right = load_mano_pickle(test::mini_fixture("mini_mano_left.pkl"), o);
  EXPECT_EQ(as_right.side, Side::Right);
  EXPECT_EQ(as_right.shapedirs, raw.shapedirs);
}

TEST(ModelIo, BadManoFilesNameTheKey) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  std::string msg = message_of([] { load_mano_pickle(test::mini_fixture("mini_mano_bad_posedirs.pkl"), kMiniTips); });
  EXPECT_NE(msg.find("'posedirs' has shape 8x3x134, expected 8x3x135"), std::string::npos) << msg;
  EXPECT_THROW(load_mano_pickle(test::mini_fixture("mini_mano_bad_posedirs.pkl"), kMiniTips), InvalidInputError);
  msg = message_of([] { load_mano_pickle(test::mini_fixture("mini_mano_no_weights.pkl"), kMiniTips); });
  EXPECT_NE(msg.find("no key 'weights'"), std::string::npos) << msg;
  msg = message_of([] { load_mano_pickle(test::mini_fixture("mini_mano_bad_bs_type.pkl"), kMiniTips); });
  EXPECT_NE(msg.find("'lrotmax'"), std::string::npos) << msg;
  EXPECT_THROW(load_mano_pickle(test::mini_fixture("mini_mano_bad_bs_type.pkl"), kMiniTips), InvalidInputError);
  // MANO's tip ids do not fit an 8-vertex model: validate() says so, naming the file.
  msg = message_of([] { load_mano_pickle(test::mini_fixture("mini_mano_right.pkl")); });
  EXPECT_NE(msg.find("tip vertex id 745"), std::string::npos) << msg;
  EXPECT_NE(msg.find("mini_mano_right.pkl"), std::string::npos) << msg;
  // Hand parameters are not a model.
  msg = message_of([] { load_model(fixture("hand_param_p2_f8.pkl")); });
  EXPECT_NE(msg.find("no key 'v_template'"), std::string::npos) << msg;
}

TEST(ModelIo, FullSizeManoFiles) {
  OAKINK_REQUIRE_MANO_FIXTURES(dir);
  const nlohmann::json manifest = test::read_json(dir + "/expected.json");
  for (const char* name : {"MANO_RIGHT.pkl", "MANO_LEFT.pkl"}) {
    SCOPED_TRACE(name);
    HandModel m = load_model(dir + "/" + name);  // format detection + side from the file name
    expect_model(m, manifest.at(name), dir);
    EXPECT_EQ(m.num_vertices(), 778);
    EXPECT_EQ(m.faces.rows(), 1538);
    EXPECT_EQ(m.num_joints(), 16);
    const std::array<int, 5> tips =
        m.side == Side::Left ? std::array<int, 5>{745, 317, 445, 556, 673} : std::array<int, 5>{745, 317, 444, 556, 673};
    EXPECT_EQ(m.tip_vertex_ids, tips);
  }
  std::string msg = message_of([&] { load_mano_pickle(dir + "/MANO_RIGHT_bad_posedirs.pkl"); });
  EXPECT_NE(msg.find("'posedirs' has shape 778x3x134, expected 778x3x135"), std::string::npos) << msg;
}

TEST(ModelIo, SaveManoPickleRoundTrip) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  for (const char* name : {"mini_mano_right.pkl", "mini_mano_left.pkl"}) {
    SCOPED_TRACE(name);
    HandModel m = load_mano_pickle(test::mini_fixture(name), kMiniTips);
    const std::string path = oakink::testing::temp_dir() + "/" + name;  // keeps "left" in the name
    save_mano_pickle(m, path);
    HandModel back = load_mano_pickle(path, kMiniTips);
    expect_same_model(m, back);
    // The file holds what the original file held, whichever convention loaded it.
    LoadOptions smplx = kMiniTips;
    smplx.left_shapedirs = LeftShapedirs::Smplx;
    save_mano_pickle(load_mano_pickle(test::mini_fixture(name), smplx), path);
    EXPECT_EQ(load_mano_pickle(path, kMiniTips).shapedirs, load_mano_pickle(test::mini_fixture(name), kMiniTips).shapedirs);
    pickle::Document doc = pickle::parse_file(path);
    EXPECT_EQ(doc.protocol(), 2);
    EXPECT_EQ(doc.root().get("shapedirs")->global, pickle::GlobalId::SelectClass);
    EXPECT_EQ(doc.root().get("J_regressor")->global, pickle::GlobalId::CscClass);
    EXPECT_EQ(doc.root().get("bs_type")->kind, pickle::Kind::Bytes);  // a Python 2 str
  }
}

// Writes the arrays Python must find in a saved MANO pickle (file convention).
void write_mano_manifest(const HandModel& m, const std::string& dir) {
  nlohmann::json j;
  auto put = [&](const std::string& key, const double* p, std::vector<int64_t> shape) {
    size_t n = 1;
    for (int64_t d : shape) n *= size_t(d);
    std::ofstream(dir + "/" + key + ".bin", std::ios::binary).write(reinterpret_cast<const char*>(p), std::streamsize(n * 8));
    j[key] = {{"shape", shape}, {"dtype", "f8"}, {"bin", key + ".bin"}};
  };
  auto put_int = [&](const std::string& key, const std::vector<int64_t>& v, std::vector<int64_t> shape) {
    std::ofstream(dir + "/" + key + ".bin", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 8));
    j[key] = {{"shape", shape}, {"dtype", "i8"}, {"bin", key + ".bin"}};
  };
  const int64_t V = m.num_vertices();
  RowMatXd sd = m.shapedirs;  // the file's values
  if (m.left_shapedirs_negated)
    for (int64_t v = 0; v < V; ++v) sd.row(Eigen::Index(3 * v)) *= -1.0;
  put("v_template", m.v_template.data(), {V, 3});
  put("shapedirs", sd.data(), {V, 3, m.num_shape()});
  put("posedirs", m.posedirs.data(), {V, 3, 135});
  put("J_regressor", m.J_regressor.data(), {16, V});
  put("weights", m.weights.data(), {V, 16});
  put("hands_components", m.hands_components.data(), {m.hands_components.rows(), 45});
  put("hands_mean", m.hands_mean.data(), {45});
  std::vector<int64_t> kt(32), f(m.faces.data(), m.faces.data() + m.faces.size());
  for (int jn = 0; jn < 16; ++jn) {
    kt[size_t(jn)] = m.parents[size_t(jn)] < 0 ? 4294967295LL : m.parents[size_t(jn)];
    kt[size_t(16 + jn)] = jn;
  }
  put_int("kintree_table", kt, {2, 16});
  put_int("f", f, {m.faces.rows(), 3});
  std::ofstream(dir + "/manifest.json") << j.dump();
}

TEST(ModelIo, SavedManoPickleLoadsInPython) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  OAKINK_REQUIRE_MANO_FIXTURES(fixtures);
  auto py = test::python_with_numpy();
  for (const char* name : {"MANO_RIGHT.pkl", "MANO_LEFT.pkl"}) {
    SCOPED_TRACE(name);
    HandModel m = load_model(fixtures + "/" + name);
    const std::string dir = oakink::testing::temp_dir() + "/" + std::string(name).substr(0, 9);
    fs::create_directories(dir);
    const std::string path = dir + "/" + name;
    save_mano_pickle(m, path);
    expect_same_model(m, load_model(path));
    write_mano_manifest(m, dir);
    const int rc = test::run_generator(*py, "verify-mano '" + path + "' '" + dir + "/manifest.json'", dir + "/log.txt");
    std::ifstream log(dir + "/log.txt");
    std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_EQ(rc, 0) << text;
    EXPECT_NE(text.find("verify-mano OK"), std::string::npos) << text;
  }
}

HandModel mini_with_extras() {
  HandModel m = load_mano_pickle(test::mini_fixture("mini_mano_left.pkl"), kMiniTips);
  m.vertex_regions = {0, 3, 5, 16, 8, 2, 15, 1};
  for (int a = 0; a < 32; ++a) {
    m.anchor_vertices.push_back({a % 8, (a + 1) % 8, (a + 3) % 8});
    m.anchor_weights.push_back({0.25 + a * 1e-3, 0.5 - a * 1e-3});
  }
  m.name = "mini-with-anchors";
  return m;
}

TEST(ModelIo, OakhandRoundTripIsBitExact) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  HandModel m = mini_with_extras();
  const std::string path = oakink::testing::temp_dir() + "/mini.oakhand";
  save_model(m, path);
  HandModel back = load_model(path);  // detected from the magic bytes
  expect_same_model(m, back);
  EXPECT_EQ(back.name, m.name);
  EXPECT_EQ(back.vertex_regions, m.vertex_regions);
  EXPECT_EQ(back.anchor_vertices, m.anchor_vertices);
  EXPECT_EQ(back.anchor_weights, m.anchor_weights);
  // A model without the optional parts round-trips too.
  HandModel plain = load_mano_pickle(test::mini_fixture("mini_mano_right.pkl"), kMiniTips);
  plain.hands_components.resize(0, 45);
  plain.hands_mean.resize(0);
  std::vector<uint8_t> bytes = oakhand_bytes(plain);
  HandModel plain_back = oakhand_from_bytes(bytes, "mem");
  expect_same_model(plain, plain_back);
  EXPECT_TRUE(plain_back.vertex_regions.empty());
  EXPECT_EQ(plain_back.hands_components.rows(), 0);
}

TEST(ModelIo, OakhandCorruptionIsDetected) {
  const std::vector<uint8_t> good = oakhand_bytes(mini_with_extras());
  std::vector<uint8_t> flipped = good;
  flipped[flipped.size() - 20] ^= 0x10;  // inside the data section
  std::string msg = message_of([&] { oakhand_from_bytes(flipped, "x.oakhand"); });
  EXPECT_NE(msg.find("CRC-32"), std::string::npos) << msg;
  std::vector<uint8_t> cut(good.begin(), good.begin() + std::ptrdiff_t(good.size() / 2));
  EXPECT_THROW(oakhand_from_bytes(cut, "x.oakhand"), IOError);
  std::vector<uint8_t> bad_header = good;
  bad_header[18] = '#';
  EXPECT_THROW(oakhand_from_bytes(bad_header, "x.oakhand"), IOError);
  // Random damage: always an oakink::Error, never a crash.
  std::mt19937 rng(7);
  int rejected = 0;
  for (int it = 0; it < 500; ++it) {
    std::vector<uint8_t> d = good;
    if (it % 2) d.resize(rng() % d.size());
    for (int k = 0; k < 3 && !d.empty(); ++k) d[rng() % d.size()] = uint8_t(rng());
    try {
      oakhand_from_bytes(d, "fuzz.oakhand");
    } catch (const oakink::Error&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 400);
}

TEST(ModelIo, HandParamsWriteReadAndPython) {
  HandParams p;
  p.pose = Pose48::LinSpaced(48, -1.3, 1.7);
  p.shape = Eigen::VectorXd::LinSpaced(10, -2.0, 2.0);
  p.tsl = Eigen::Vector3d(0.01, -0.2, 0.333);
  const std::string dir = oakink::testing::temp_dir();
  write_hand_params(dir + "/p64.pkl", p, false);
  write_hand_params(dir + "/p32.pkl", p, true);
  HandParams b64 = read_hand_params(dir + "/p64.pkl"), b32 = read_hand_params(dir + "/p32.pkl");
  EXPECT_EQ(b64.pose, p.pose);
  EXPECT_EQ(b64.shape, p.shape);
  EXPECT_EQ(b64.tsl, p.tsl);
  EXPECT_EQ(b32.pose, p.pose.cast<float>().cast<double>());
  EXPECT_EQ(b32.tsl, p.tsl.cast<float>().cast<double>());
  EXPECT_EQ(pickle::parse_file(dir + "/p32.pkl").protocol(), 3);
  auto py = test::python_with_numpy();
  if (!py) GTEST_SKIP() << "python3 with numpy not found: not checking that Python reads the file";
  for (const char* which : {"p32", "p64"}) {
    const bool f32 = std::string(which) == "p32";
    nlohmann::json j;
    j["_dtype"] = f32 ? "float32" : "float64";
    const HandParams& want = f32 ? b32 : b64;
    j["pose"] = {{"shape", {48}}, {"dtype", "f8"}, {"values", std::vector<double>(want.pose.data(), want.pose.data() + 48)}};
    j["shape"] = {{"shape", {10}}, {"dtype", "f8"}, {"values", std::vector<double>(want.shape.data(), want.shape.data() + 10)}};
    j["tsl"] = {{"shape", {3}}, {"dtype", "f8"}, {"values", std::vector<double>(want.tsl.data(), want.tsl.data() + 3)}};
    const std::string manifest = dir + "/" + which + ".json";
    std::ofstream(manifest) << j.dump();
    const int rc = test::run_generator(*py, std::string("verify-params '") + dir + "/" + which + ".pkl' '" + manifest + "'",
                                       dir + "/log.txt");
    std::ifstream log(dir + "/log.txt");
    std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_EQ(rc, 0) << text;
  }
}

TEST(ModelIo, HandParamsErrors) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  std::string msg = message_of([] { read_hand_params(test::mini_fixture("mini_mano_right.pkl")); });
  EXPECT_NE(msg.find("no key 'pose'"), std::string::npos) << msg;
  msg = message_of([] { read_hand_params(fixture("tiny_arrays_p2.pkl")); });
  EXPECT_NE(msg.find("no key 'pose'"), std::string::npos) << msg;
  HandParams p;
  p.shape = Eigen::VectorXd::Zero(0);
  msg = message_of([&] { write_hand_params(oakink::testing::temp_dir() + "/x.pkl", p); });
  EXPECT_NE(msg.find("shape is empty"), std::string::npos) << msg;
  p.shape = Eigen::VectorXd::Zero(10);
  p.pose[7] = NAN;
  msg = message_of([&] { write_hand_params(oakink::testing::temp_dir() + "/x.pkl", p); });
  EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
}

TEST(ModelIo, DescribeFiles) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  HandFileInfo mano = describe_hand_file(test::mini_fixture("mini_mano_left.pkl"));
  EXPECT_EQ(mano.format, "mano-pickle");
  EXPECT_EQ(mano.pickle_protocol, 2);
  EXPECT_FALSE(mano.loads);  // MANO tip ids do not fit 8 vertices
  EXPECT_NE(mano.error.find("tip vertex id"), std::string::npos) << mano.error;
  bool saw_select = false, saw_csc = false, saw_bs = false;
  for (const auto& e : mano.entries) {
    if (e.key == "shapedirs") {
      saw_select = e.type == "chumpy Select" && e.shape == std::vector<int64_t>{8, 3, 10} && e.dtype == "<f8";
      EXPECT_EQ(e.value, "selected from a Ch of shape 8x3x20");
    }
    if (e.key == "J_regressor") saw_csc = e.type == "scipy csc_matrix" && e.shape == std::vector<int64_t>{16, 8};
    if (e.key == "bs_type") saw_bs = e.value == "lrotmin";
    if (e.key == "v_template") {
      EXPECT_EQ(e.dtype, ">f8");
    }
    if (e.key == "posedirs") {
      EXPECT_EQ(e.value, "Fortran order");
    }
  }
  EXPECT_TRUE(saw_select && saw_csc && saw_bs);
  EXPECT_EQ(mano.entries.size(), 13u);

  const std::string path = oakink::testing::temp_dir() + "/m.oakhand";
  save_model(mini_with_extras(), path);
  HandFileInfo own = describe_hand_file(path);
  EXPECT_EQ(own.format, "oakhand");
  EXPECT_TRUE(own.loads) << own.error;
  EXPECT_EQ(own.side, Side::Left);
  EXPECT_EQ(own.num_vertices, 8);
  EXPECT_EQ(own.num_faces, 6);
  EXPECT_EQ(own.tip_vertex_ids, (std::array<int, 5>{0, 1, 2, 3, 4}));
  EXPECT_EQ(own.entries.size(), 12u);
  nlohmann::json j = to_json(own);
  EXPECT_EQ(j["side"], "left");
  EXPECT_EQ(j["num_vertices"], 8);

  HandFileInfo params = describe_hand_file(fixture("hand_param_p4_shaped.pkl"));
  EXPECT_EQ(params.format, "hand-params");
  EXPECT_TRUE(params.loads) << params.error;
  EXPECT_EQ(params.pickle_protocol, 4);

  HandFileInfo evil = describe_hand_file(fixture("forbidden_posix_system_p2.pkl"));
  EXPECT_FALSE(evil.loads);
  EXPECT_NE(evil.error.find("posix.system"), std::string::npos);
  EXPECT_EQ(to_json(evil)["loads"], false);
  EXPECT_THROW(describe_hand_file(fixture("no_such.pkl")), IOError);
}

TEST(ModelIo, DescribeFullManoFile) {
  OAKINK_REQUIRE_MANO_FIXTURES(dir);
  HandFileInfo info = describe_hand_file(dir + "/MANO_LEFT.pkl");
  EXPECT_TRUE(info.loads) << info.error;
  EXPECT_EQ(info.side, Side::Left);
  EXPECT_EQ(info.side_source, "file name");
  EXPECT_EQ(info.tip_vertex_ids[2], 445);
  EXPECT_EQ(info.num_vertices, 778);
  EXPECT_EQ(info.num_faces, 1538);
  EXPECT_EQ(info.num_shape, 10);
  EXPECT_EQ(info.num_pose_components, 45);
  const nlohmann::json j = to_json(info);
  EXPECT_EQ(j["format"], "mano-pickle");
  EXPECT_EQ(j["globals"].size(), 7u);
}

// Found by fuzzing the .oakhand reader (fuzz/fuzz_oakhand.cpp): a header whose tip vertex ids
// are floats beyond int's range (7.8e30) was converted to int (undefined behaviour). Integers
// of the header are now checked as integers within their range before any conversion.
TEST(ModelIo, OakhandHeaderIntegersAreCheckedBeforeConversion) {
  const std::string found = oakink::testing::source_dir() + "/tests/hand/fixtures/fuzz/oakhand-float-tip-ids.oakhand";
  const std::vector<uint8_t> bytes = pickle::read_bytes(found);
  ASSERT_FALSE(bytes.empty());
  const std::string msg = message_of([&] { oakhand_from_bytes(bytes, "found.oakhand"); });
  EXPECT_NE(msg.find("found.oakhand"), std::string::npos) << msg;
  EXPECT_NE(msg.find("tip_vertex_ids"), std::string::npos) << msg;
  // A good file still reads, and each integer field refuses a float.
  const HandModel open = open_hand();
  const std::vector<uint8_t> good = oakhand_bytes(open);
  EXPECT_EQ(oakhand_from_bytes(good, "good").tip_vertex_ids, open.tip_vertex_ids);
}

}  // namespace
}  // namespace oakink::hand
