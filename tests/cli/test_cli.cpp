// The `oakink` program run as a user would: exit codes, stdout, stderr, files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/render/image.hpp"
#include "testing/testing.hpp"

namespace {

using oakink::testing::CliRun;
using oakink::testing::run_oakink;

// A 2 cm cube centred at the origin, written as OBJ with a quad per side.
std::string write_cube(const std::string& dir) {
  std::string path = dir + "/cube.obj";
  std::ofstream o(path);
  o << "# cube\nmtllib missing.mtl\n";
  for (int i = 0; i < 8; ++i)
    o << "v " << ((i & 1) ? 0.01 : -0.01) << " " << ((i & 2) ? 0.01 : -0.01) << " " << ((i & 4) ? 0.01 : -0.01) << "\n";
  // Outward quads (1-based).
  o << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  return path;
}

}  // namespace

TEST(Cli, VersionAndHelp) {
  CliRun r = run_oakink("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("oakink "), std::string::npos);
  r = run_oakink("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* group : {"mesh", "render", "demo"}) EXPECT_NE(r.out.find(group), std::string::npos) << group;
}

TEST(Cli, UsageErrorsExitTwo) {
  CliRun r = run_oakink("mesh info --no-such-flag x.obj");
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(r.err.empty());
  r = run_oakink("render --color-by nonsense -o /dev/null x.obj");
  EXPECT_EQ(r.code, 2);
  r = run_oakink("");  // a subcommand is required
  EXPECT_EQ(r.code, 2);
}

TEST(Cli, MeshInfoJsonOfCube) {
  std::string dir = oakink::testing::temp_dir();
  std::string cube = write_cube(dir);
  CliRun r = run_oakink("mesh info --json " + cube);
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["vertices"], 8);
  EXPECT_EQ(j["faces"], 12);
  EXPECT_EQ(j["watertight"], true);
  EXPECT_NEAR(j["volume_m3"].get<double>(), 8e-6, 1e-12);
  EXPECT_NEAR(j["bbox_min_m"][0].get<double>(), -0.01, 1e-12);
  EXPECT_NEAR(j["bbox_max_m"][2].get<double>(), 0.01, 1e-12);
}

TEST(Cli, MissingFileIsOneSentenceAndNonZero) {
  CliRun r = run_oakink("mesh info /nonexistent/thing.obj");
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("thing.obj"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// A directory where a file is expected (issue 17: std::bad_alloc or a raw stream error):
// every reader goes through core's read_file, so every command says so in one sentence.
TEST(Cli, DirectoryWhereAFileIsExpectedIsOneSentence) {
  const std::string dir = oakink::testing::temp_dir();
  for (const char* name : {"x.obj", "p.json", "m.pkl", "c.json"}) std::filesystem::create_directories(dir + "/" + name);
  const std::string cube = write_cube(dir);
  const std::string d = dir + "/";
  for (const std::string& args :
       {"mesh info " + d + "x.obj", "mesh sdf " + cube + " --points " + d + "p.json",
        "hand forward --params " + d + "p.json --out " + d + "o.json", "hand info --model " + d + "m.pkl",
        "hand forward --model " + d + "m.pkl --params " + d + "p.json --out " + d + "o.json",
        "metrics grasp --object " + d + "x.obj --params " + d + "p.json"}) {
    SCOPED_TRACE(args);
    const CliRun r = run_oakink(args);
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("is a directory, not a file"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("unexpected"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(Cli, TruncatedFileNamesTheLine) {
  std::string dir = oakink::testing::temp_dir();
  std::ofstream(dir + "/bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n";
  CliRun r = run_oakink("mesh info " + dir + "/bad.obj");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("bad.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("4"), std::string::npos) << r.err;  // line 4
}

TEST(Cli, MeshSdfMatchesCubeDistances) {
  std::string dir = oakink::testing::temp_dir();
  std::string cube = write_cube(dir);
  std::ofstream(dir + "/pts.txt") << "0 0 0\n0.03 0 0\n# comment\n\n0 0.005 0\n";
  CliRun r = run_oakink("mesh sdf " + cube + " --points " + dir + "/pts.txt");
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream in(r.out);
  double a, b, c;
  in >> a >> b >> c;
  EXPECT_NEAR(a, -0.01, 1e-9);
  EXPECT_NEAR(b, 0.02, 1e-9);
  EXPECT_NEAR(c, -0.005, 1e-9);
  std::ofstream(dir + "/bad.txt") << "0 0\n";
  r = run_oakink("mesh sdf " + cube + " --points " + dir + "/bad.txt");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("bad.txt:1"), std::string::npos) << r.err;
}

TEST(Cli, WatertightWritesClosedMesh) {
  std::string dir = oakink::testing::temp_dir();
  std::string cube = write_cube(dir);
  CliRun r = run_oakink("mesh watertight " + cube + " " + dir + "/closed.ply --pitch-mm 1");
  ASSERT_EQ(r.code, 0) << r.err;
  auto mesh = oakink::geom::read_mesh(dir + "/closed.ply");
  auto topo = oakink::geom::check_topology(mesh);
  EXPECT_TRUE(topo.watertight);
  EXPECT_NEAR(oakink::geom::signed_volume(mesh), 8e-6, 1e-6);
}

TEST(Cli, RenderWritesPicture) {
  std::string dir = oakink::testing::temp_dir();
  std::string cube = write_cube(dir);
  CliRun r = run_oakink("render " + cube + " -o " + dir + "/cube.png --views 2 --size 64");
  ASSERT_EQ(r.code, 0) << r.err;
  auto img = oakink::render::read_png(dir + "/cube.png");
  EXPECT_GE(img.width, 128);
  // Something non-white was drawn.
  int dark = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) dark += img.get(u, v).sum() < 2.5f;
  EXPECT_GT(dark, 500);
}

TEST(Cli, MeshInfoOfYcbScan) {
  OAKINK_REQUIRE_YCB(path, "011_banana.obj");
  CliRun r = run_oakink("mesh info --json --weld " + path);
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["faces"], 15728);
  EXPECT_GT(j["bbox_size_m"][0].get<double>(), 0.15);
}

// `oak render --views 2` shows two different sides, for long thin objects too (their view is
// chosen by their shape; the second view turns from there).
TEST(Cli, OakRenderViewsDiffer) {
  std::string dir = oakink::testing::temp_dir();
  ASSERT_EQ(run_oakink("oak build --out lib --per-category 1 --categories knife --no-progress", dir).code, 0);
  CliRun r = run_oakink("oak render proc-knife-s0-0000 --repo lib -o knife.png --views 2 --size 96", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto img = oakink::render::read_png(dir + "/knife.png");
  ASSERT_GE(img.width, 2 * 96);
  // The two view tiles (side by side, a 2 px gap) differ in many pixels.
  int differ = 0;
  for (int v = 0; v < 96; ++v)
    for (int u = 0; u < 96; ++u) differ += (img.get(u, v) - img.get(u + 96 + 2, v)).cwiseAbs().sum() > 0.3f;
  EXPECT_GT(differ, 200) << "the two views look the same";
}
