// `oakink hand ...` run as a user would (export-open, forward, info, check, render) and
// `oakink render` on a posed hand written by `hand forward --ply`.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>

#include "oakink/geom/io.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/model_io.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/render/image.hpp"
#include "pickle_fixtures.hpp"
#include "testing/testing.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace oakink::hand;

using oakink::testing::CliRun;
using oakink::testing::run_oakink;
std::string slurp(const std::string& p) { return oakink::testing::read_text(p); }

json read_json(const std::string& path) { return json::parse(slurp(path)); }

std::vector<double> flat(const json& rows) {
  std::vector<double> v;
  for (const auto& r : rows)
    for (const auto& x : r) v.push_back(x.get<double>());
  return v;
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

// Unit quaternion (w, x, y, z) of an axis-angle vector, written independently of the layer.
std::array<double, 4> quaternion(const Eigen::Vector3d& r, double scale) {
  const double t = r.norm();
  const Eigen::Vector3d axis = t > 0 ? Eigen::Vector3d(r / t) : Eigen::Vector3d::UnitX();
  return {scale * std::cos(t / 2), scale * std::sin(t / 2) * axis.x(), scale * std::sin(t / 2) * axis.y(),
          scale * std::sin(t / 2) * axis.z()};
}

void expect_one_sentence_error(const CliRun& r, const std::string& needle) {
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  // One sentence on one line.
  EXPECT_LE(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace

TEST(CliHand, ExportOpenWritesBothHandsInBothFormats) {
  const std::string dir = oakink::testing::temp_dir() + "/open";
  const CliRun r = run_oakink("hand export-open --out " + dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const auto& [side, stem] : {std::pair{Side::Right, "open_hand_right"}, std::pair{Side::Left, "open_hand_left"}}) {
    const HandModel ref = open_hand(side);
    const HandModel pkl = load_model(dir + "/" + stem + ".pkl");
    const HandModel own = load_model(dir + "/" + stem + ".oakhand");
    EXPECT_EQ(pkl.side, side);
    EXPECT_EQ(own.side, side);
    EXPECT_EQ(pkl.num_vertices(), ref.num_vertices());
    EXPECT_EQ((own.v_template - ref.v_template).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((pkl.v_template - ref.v_template).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((pkl.shapedirs - ref.shapedirs).cwiseAbs().maxCoeff(), 0.0) << stem;  // left sign quirk undone on load
    EXPECT_EQ(own.vertex_regions, ref.vertex_regions);
    // The pickle carries no regions: the exported manotorch-layout assets do.
    const RegionAssets assets = load_region_assets(dir + "/" + stem + "_assets", ref.num_vertices());
    EXPECT_EQ(assets.vertex_regions, ref.vertex_regions);
    EXPECT_EQ(assets.anchor_vertices, ref.anchor_vertices);
    const oakink::geom::Mesh mesh = oakink::geom::read_mesh(dir + "/" + stem + ".ply");
    EXPECT_EQ(mesh.labels, ref.vertex_regions);
  }
  const CliRun missing = run_oakink("hand export-open");  // a usage error (CLI11's message)
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.err.find("--out"), std::string::npos) << missing.err;
}

TEST(CliHand, ForwardPoseQuatPcaAndTranslation) {
  const std::string dir = oakink::testing::temp_dir();
  const HandModel m = open_hand(Side::Right);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.6, 0.6);
  std::vector<double> pose(48), shape(10), pca(8);
  for (double& x : pose) x = U(rng);
  for (double& x : shape) x = U(rng);
  for (double& x : pca) x = U(rng);
  const std::vector<double> tsl{0.03, -0.02, 0.5};
  std::vector<double> quat;
  for (int j = 0; j < 16; ++j) {
    const auto q = quaternion(Eigen::Vector3d(pose[3 * j], pose[3 * j + 1], pose[3 * j + 2]), j % 2 ? -1.7 : 0.6);
    quat.insert(quat.end(), q.begin(), q.end());
  }
  json params = json::array();
  params.push_back({{"pose", pose}, {"shape", shape}});
  params.push_back({{"pose", pose}, {"shape", shape}, {"tsl", tsl}});
  params.push_back({{"quat", quat}, {"shape", shape}});
  params.push_back({{"pca", pca}, {"flat_hand_mean", false}});
  params.push_back({{"pose", std::vector<double>(48, 0.0)}});
  std::ofstream(dir + "/p.json") << params.dump();
  const CliRun r = run_oakink("hand forward --model open --params " + dir + "/p.json --out " + dir + "/out.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = read_json(dir + "/out.json");
  ASSERT_TRUE(out.is_array());
  ASSERT_EQ(out.size(), 5u);
  for (const auto& e : out) {
    EXPECT_EQ(e.at("verts_m").size(), std::size_t(m.num_vertices()));
    EXPECT_EQ(e.at("joints21_m").size(), 21u);
    EXPECT_EQ(e.at("anchors_m").size(), 32u);
  }
  // Translation is added to every output point.
  for (const char* key : {"verts_m", "joints21_m", "anchors_m"}) {
    const auto a = flat(out[0][key]), b = flat(out[1][key]);
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(b[i] - a[i] - tsl[i % 3]));
    EXPECT_LT(worst, 1e-12) << key;
  }
  // Quaternions (unnormalised, either sign) give the axis-angle result.
  EXPECT_LT(max_diff(flat(out[2]["verts_m"]), flat(out[0]["verts_m"])), 1e-9);
  // The zero pose is the flat rest hand (flat_hand_mean = true by default).
  EXPECT_LT(max_diff(flat(out[4]["verts_m"]),
                     std::vector<double>(m.v_template.data(), m.v_template.data() + m.v_template.size())),
            1e-12);
  // joints21_m: wrist first, thumb tip at index 4 (the model's tip vertex), little tip last.
  const auto v0 = out[0]["verts_m"], k0 = out[0]["joints21_m"];
  EXPECT_EQ(k0[4], v0[m.tip_vertex_ids[0]]);
  EXPECT_EQ(k0[8], v0[m.tip_vertex_ids[1]]);
  EXPECT_EQ(k0[20], v0[m.tip_vertex_ids[4]]);
  // PCA with the mean: pose = hands_mean + coeffs * components, checked in-process.
  Pose48 p = Pose48::Zero();
  p.tail<45>() = m.hands_mean;
  for (int i = 0; i < 8; ++i) p.tail<45>() += pca[i] * m.hands_components.row(i).transpose();
  const HandLayer layer(m);
  HandOutput o = layer.make_output();
  layer.forward(p.data(), nullptr, nullptr, o);
  EXPECT_LT(max_diff(flat(out[3]["verts_m"]), std::vector<double>(o.verts.data(), o.verts.data() + o.verts.size())),
            1e-9);
  // The wrist keypoint is the root joint.
  EXPECT_LT(std::abs(out[3]["joints21_m"][0][0].get<double>() - o.joints(0, 0)), 1e-12);
}

// --precision float32, and a file of more sets than one chunk (1,024): every set in order.
TEST(CliHand, ForwardInFloat32AndOverSeveralChunks) {
  const std::string dir = oakink::testing::temp_dir();
  const HandModel m = open_hand(Side::Right);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-0.6, 0.6);
  const int B = 1030;
  std::vector<std::vector<double>> poses(B, std::vector<double>(48));
  json params = json::array();
  for (auto& p : poses) {
    for (double& x : p) x = U(rng);
    params.push_back({{"pose", p}, {"tsl", {0.01, 0.02, 0.03}}});
  }
  std::ofstream(dir + "/p.json") << params.dump();
  CliRun r = run_oakink("hand forward --params " + dir + "/p.json --out " + dir + "/o32.json --precision float32");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("in float32"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/o32.json.tmp"));
  const json out = read_json(dir + "/o32.json");
  ASSERT_EQ(out.size(), std::size_t(B));
  const HandLayer layer(m);
  HandOutput o = layer.make_output();
  const double tsl[3] = {0.01, 0.02, 0.03};
  double worst = 0;
  for (int b : {0, 1, 1023, 1024, B - 1}) {
    layer.forward(poses[b].data(), nullptr, tsl, o);
    worst = std::max(worst, max_diff(flat(out[b]["verts_m"]), std::vector<double>(o.verts.data(), o.verts.data() + o.verts.size())));
    worst = std::max(worst, max_diff(flat(out[b]["joints21_m"]), std::vector<double>(o.keypoints.data(), o.keypoints.data() + 63)));
  }
  EXPECT_LT(worst, 1e-6);  // float32 rounding (about 1e-7 m), with every set in its place
  EXPECT_GT(worst, 0.0);   // and computed in float32, not float64
  r = run_oakink("hand forward --params " + dir + "/p.json --out " + dir + "/o.json --precision half");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("precision"), std::string::npos) << r.err;
  // A failure half-way (a PLY that cannot be written) leaves neither the output nor its .tmp.
  r = run_oakink("hand forward --params " + dir + "/p.json --out " + dir + "/o.json --ply " + dir + "/no/such/dir/h.ply");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/o.json"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/o.json.tmp"));
}

TEST(CliHand, ForwardOnAManoFileUsesManotorchTipsAndAssets) {
  OAKINK_REQUIRE_MANO_FIXTURES(mano);
  const std::string dir = oakink::testing::temp_dir();
  // A manotorch asset folder (anchor/face_vertex_idx.txt, ...) for 778 vertices.
  fs::create_directories(dir + "/assets/anchor");
  {
    std::ofstream fv(dir + "/assets/anchor/face_vertex_idx.txt"), aw(dir + "/assets/anchor/anchor_weight.txt"),
        ma(dir + "/assets/anchor/merged_vertex_assignment.txt");
    for (int a = 0; a < 32; ++a) {
      fv << 20 * a << " " << 20 * a + 7 << " " << 20 * a + 13 << "\n";
      aw << 0.25 << " " << 0.5 << "\n";
    }
    for (int v = 0; v < 778; ++v) ma << v % 17 << "\n";
  }
  std::vector<double> pose(48);
  for (int i = 0; i < 48; ++i) pose[i] = 0.3 * std::sin(1.7 * i);
  std::ofstream(dir + "/p.json") << json{{"pose", pose}, {"shape", std::vector<double>(10, 0.5)}}.dump();
  const std::string args = "hand forward --model " + mano + "/MANO_RIGHT.pkl --params " + dir + "/p.json --out " + dir +
                           "/out.json";
  CliRun r = run_oakink(args);
  ASSERT_EQ(r.code, 0) << r.err;
  json out = read_json(dir + "/out.json");
  ASSERT_EQ(out.size(), 1u);
  const json& v = out[0]["verts_m"];
  ASSERT_EQ(v.size(), 778u);
  const int tips[5] = {745, 317, 444, 556, 673};
  for (int t = 0; t < 5; ++t) EXPECT_EQ(out[0]["joints21_m"][4 + 4 * t], v[tips[t]]) << "tip " << t;
  EXPECT_FALSE(out[0].contains("anchors_m"));  // no assets: no anchors
  EXPECT_NE(r.err.find("--assets"), std::string::npos) << r.err;
  r = run_oakink(args + " --assets " + dir + "/assets");
  ASSERT_EQ(r.code, 0) << r.err;
  out = read_json(dir + "/out.json");
  ASSERT_EQ(out[0]["anchors_m"].size(), 32u);
  for (int a : {0, 17, 31}) {
    const auto p0 = out[0]["verts_m"][20 * a], p1 = out[0]["verts_m"][20 * a + 7], p2 = out[0]["verts_m"][20 * a + 13];
    for (int c = 0; c < 3; ++c) {
      const double x0 = p0[c], x1 = p1[c], x2 = p2[c];
      EXPECT_NEAR(out[0]["anchors_m"][a][c].get<double>(), x0 + 0.25 * (x1 - x0) + 0.5 * (x2 - x0), 1e-12);
    }
  }
  // The left file gives the left tips (445 for the middle finger).
  r = run_oakink("hand forward --model " + mano + "/MANO_LEFT.pkl --params " + dir + "/p.json --out " + dir +
                 "/left.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json left = read_json(dir + "/left.json");
  EXPECT_EQ(left[0]["joints21_m"][12], left[0]["verts_m"][445]);
}

// A left MANO file's shapedirs (issue 17): manotorch's values by default, smplx's sign with
// --left-shapedirs smplx (before or after the command name); at the rest pose the vertices are
// v_template + shapedirs beta, so the two differ in x by 2 shapedirs[:, 0, :] beta.
TEST(CliHand, LeftShapedirsConventionIsAnOption) {
  OAKINK_REQUIRE_MANO_FIXTURES(mano);
  const std::string dir = oakink::testing::temp_dir();
  std::vector<double> beta(10);
  for (int i = 0; i < 10; ++i) beta[i] = 0.8 * std::cos(1.3 * i);
  std::ofstream(dir + "/p.json") << json{{"pose", std::vector<double>(48, 0.0)}, {"shape", beta}}.dump();
  const std::string left = mano + "/MANO_LEFT.pkl";
  auto verts = [&](const std::string& args) {
    const CliRun r = run_oakink(args);
    EXPECT_EQ(r.code, 0) << r.err;
    return read_json(dir + "/o.json")[0]["verts_m"];
  };
  const std::string fwd = "hand forward --model " + left + " --params " + dir + "/p.json --out " + dir + "/o.json";
  const json a = verts(fwd), b = verts("--left-shapedirs smplx " + fwd), c = verts(fwd + " --left-shapedirs smplx");
  EXPECT_EQ(b, c);
  const HandModel file = load_model(left);  // the file's values
  ASSERT_FALSE(file.left_shapedirs_negated);
  double worst = 0, moved = 0;
  for (int v = 0; v < file.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) {
      const double sd_beta = file.shapedirs.row(3 * v + k).dot(Eigen::Map<const Eigen::VectorXd>(beta.data(), 10));
      const double want_a = file.v_template(v, k) + sd_beta, want_b = file.v_template(v, k) + (k == 0 ? -1 : 1) * sd_beta;
      worst = std::max({worst, std::abs(a[v][k].get<double>() - want_a), std::abs(b[v][k].get<double>() - want_b)});
      moved = std::max(moved, std::abs(a[v][k].get<double>() - b[v][k].get<double>()));
    }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(moved, 1e-4);  // the conventions differ visibly for this shape
  const CliRun info = run_oakink("hand info --left-shapedirs smplx --model " + left);
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_EQ(json::parse(info.out).at("left_shapedirs"), "smplx");
  EXPECT_EQ(json::parse(run_oakink("hand info --model " + left).out).at("left_shapedirs"), "manotorch");
  const CliRun bad = run_oakink("--left-shapedirs mano " + fwd);  // a usage error: exit 2, the choices named
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("manotorch,smplx"), std::string::npos) << bad.err;
}

TEST(CliHand, ForwardErrorsAreOneSentence) {
  const std::string dir = oakink::testing::temp_dir();
  std::ofstream(dir + "/short.json") << json::array({{{"pose", std::vector<double>(47, 0.0)}}}).dump();
  std::ofstream(dir + "/two.json") << json{{"pose", std::vector<double>(48, 0.0)}, {"quat", std::vector<double>(64, 1.0)}}.dump();
  std::ofstream(dir + "/bad.json") << "[{\"pose\": [1, 2,";
  std::ofstream(dir + "/pca.json") << json{{"pca", std::vector<double>(46, 0.0)}}.dump();
  const std::string out = " --out " + dir + "/o.json";
  expect_one_sentence_error(run_oakink("hand forward --params " + dir + "/short.json" + out),
                            "params[0]: pose has 47 values, expected 48.");
  expect_one_sentence_error(run_oakink("hand forward --params " + dir + "/two.json" + out), "exactly one of");
  expect_one_sentence_error(run_oakink("hand forward --params " + dir + "/bad.json" + out), "not valid JSON");
  expect_one_sentence_error(run_oakink("hand forward --params " + dir + "/pca.json" + out), "pca has 46 values");
  expect_one_sentence_error(run_oakink("hand forward --model " + dir + "/none.pkl --params " + dir + "/short.json" + out),
                            "does not exist");
  // Nested 100,000 deep (issue 17: a crash, signal 11) and absurd or non-finite values.
  {
    std::ofstream deep(dir + "/deep.json");
    deep << "{\"pose\": " << std::string(100000, '[') << "0" << std::string(100000, ']') << "}";
  }
  expect_one_sentence_error(run_oakink("hand forward --params " + dir + "/deep.json" + out), "nested deeper than 4 levels");
  std::vector<double> huge(48, 0.0);
  huge[7] = 1e308;
  std::ofstream(dir + "/huge.json") << json{{"pose", huge}}.dump();
  expect_one_sentence_error(run_oakink("hand forward --params " + dir + "/huge.json" + out), "pose[7] is 1e+308, outside");
  std::ofstream(dir + "/tsl.json") << json{{"pose", std::vector<double>(48, 0.0)}, {"tsl", {0.0, 5e3, 0.0}}}.dump();
  expect_one_sentence_error(run_oakink("hand forward --params " + dir + "/tsl.json" + out), "tsl[1] is 5000.0, outside");
  // A hostile pickle is refused, not run.
  expect_one_sentence_error(run_oakink("hand forward --model " + oakink::hand::test::fixture("forbidden_posix_system_p2.pkl") +
                                       " --params " + dir + "/short.json" + out),
                            "'posix.system'");
  EXPECT_FALSE(fs::exists(dir + "/o.json"));
}

TEST(CliHand, InfoDescribesManoFilesAndTheOpenHand) {
  OAKINK_REQUIRE_MANO_FIXTURES(mano);
  CliRun r = run_oakink("hand info --model " + mano + "/MANO_LEFT.pkl");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("format"), "mano-pickle");
  EXPECT_EQ(j.at("side"), "left");
  EXPECT_EQ(j.at("tip_vertex_ids"), json({745, 317, 445, 556, 673}));
  EXPECT_EQ(j.at("num_vertices"), 778);
  std::map<std::string, json> entries;
  for (const auto& e : j.at("entries")) entries[e.at("key")] = e;
  EXPECT_EQ(entries.at("shapedirs").at("type"), "chumpy Select");
  EXPECT_EQ(entries.at("J_regressor").at("type"), "scipy csc_matrix");
  EXPECT_EQ(entries.at("posedirs").at("shape"), json({778, 3, 135}));
  EXPECT_EQ(entries.at("bs_type").at("value"), "lrotmin");
  r = run_oakink("hand info --model open");
  ASSERT_EQ(r.code, 0) << r.err;
  const json o = json::parse(r.out);
  EXPECT_EQ(o.at("side"), "right");
  EXPECT_EQ(o.at("watertight"), true);
  EXPECT_EQ(o.at("shape_components").size(), 10u);
  const double L = o.at("wrist_to_middle_tip_cm");
  EXPECT_GT(L, 18.0);
  EXPECT_LT(L, 19.0);
  expect_one_sentence_error(run_oakink("hand info --model /nonexistent/MANO_RIGHT.pkl"), "does not exist");
  // A file that does not load: described on stdout, and refused (exit 1, the reason on stderr).
  r = run_oakink("hand info --model " + oakink::hand::test::fixture("forbidden_posix_system_p2.pkl"));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(json::parse(r.out).at("loads"), false);
  EXPECT_NE(r.err.find("'posix.system'"), std::string::npos) << r.err;
}

TEST(CliHand, CheckReportsJointLimitAndDegrees) {
  const std::string dir = oakink::testing::temp_dir();
  const Anatomy a(open_hand(Side::Right));
  Pose48 bad = a.fist_pose();
  bad.segment<3>(3 * 2) = a.rotation(2, 0, 0, -30 * M_PI / 180);  // index PIP hyper-extended by 30 degrees
  const Pose48 fist = a.fist_pose();
  json sets = json::array();
  sets.push_back(json{{"pose", std::vector<double>(fist.data(), fist.data() + 48)}});
  sets.push_back(json{{"pose", std::vector<double>(bad.data(), bad.data() + 48)}});
  std::ofstream(dir + "/p.json") << sets.dump();
  const CliRun r = run_oakink("hand check --model open --params " + dir + "/p.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0].at("ok"), true);
  EXPECT_EQ(j[1].at("ok"), false);
  ASSERT_EQ(j[1].at("violations").size(), 1u);
  const json& v = j[1]["violations"][0];
  EXPECT_EQ(v.at("joint"), 2);
  EXPECT_EQ(v.at("angle"), "bend");
  EXPECT_NEAR(v.at("excess_deg").get<double>(), 30.0, 1e-6);
}

TEST(CliHand, RenderDrawsAPosedHandColouredByRegion) {
  const std::string dir = oakink::testing::temp_dir();
  const Anatomy a(open_hand(Side::Right));
  const Pose48 fist = a.fist_pose();
  std::ofstream(dir + "/p.json") << json{{"pose", std::vector<double>(fist.data(), fist.data() + 48)}}.dump();
  CliRun r = run_oakink("hand forward --params " + dir + "/p.json --out " + dir + "/o.json --ply " + dir + "/fist.ply");
  ASSERT_EQ(r.code, 0) << r.err;
  const oakink::geom::Mesh mesh = oakink::geom::read_mesh(dir + "/fist.ply");
  EXPECT_EQ(mesh.labels, open_hand(Side::Right).vertex_regions);
  const json o = read_json(dir + "/o.json");
  EXPECT_LT(max_diff(flat(o[0]["verts_m"]), std::vector<double>(mesh.V.data(), mesh.V.data() + mesh.V.size())), 1e-12);
  // `oakink render` colours the PLY by its region labels: many distinct colours in the picture.
  r = run_oakink("render " + dir + "/fist.ply -o " + dir + "/fist.png --views 2 --size 128");
  ASSERT_EQ(r.code, 0) << r.err;
  const oakink::render::Image img = oakink::render::read_png(dir + "/fist.png");
  std::set<int> hues;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const auto c = img.get(x, y);
      const float mx = c.maxCoeff(), mn = c.minCoeff();
      if (mx - mn < 0.15f) continue;  // greys: background, text, shading
      const int h = int(std::atan2(std::sqrt(3.0) * (c[1] - c[2]), 2.0 * c[0] - c[1] - c[2]) * 6 / M_PI + 6) % 12;
      hues.insert(h);
    }
  EXPECT_GE(hues.size(), 6u);
  // `hand render` draws rest and fist pictures directly.
  r = run_oakink("hand render --pose fist --size 96 --out " + dir + "/h.png");
  ASSERT_EQ(r.code, 0) << r.err;
  const oakink::render::Image h = oakink::render::read_png(dir + "/h.png");
  EXPECT_GE(h.width, 4 * 96);  // four views side by side
  EXPECT_GE(h.height, 96);
}
