// `oakink metrics grasp` run as a user would: the open hand posed by a parameter file against
// object files, with answers known from the geometry (a box around the fingertips, a far hand
// in free fall) and the error messages of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "oakink/geom/io.hpp"
#include "oakink/metrics/simulation.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using oakink::testing::CliRun;
using oakink::testing::oakink_exe;
std::string slurp(const std::string& p) { return oakink::testing::read_text(p); }
CliRun run_oakink(const std::string& args, const std::string& dir) { return oakink::testing::run_oakink(args, dir); }

#define REQUIRE_OAKINK()                                                                   \
  ASSERT_TRUE(fs::exists(oakink_exe())) << "the oakink program is not built: " << oakink_exe()

// An axis-aligned box as an 8-vertex OBJ.
void write_box(const std::string& path, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::ofstream o(path);
  o.precision(17);
  for (int i = 0; i < 8; ++i)
    o << "v " << ((i & 1) ? hi.x() : lo.x()) << " " << ((i & 2) ? hi.y() : lo.y()) << " " << ((i & 4) ? hi.z() : lo.z())
      << "\n";
  o << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
}

std::string zeros(int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += i ? ",0" : "0";
  return s + "]";
}

// Parameter file: flat pose, zero shape, one translation per grasp.
void write_params(const std::string& path, const std::vector<Eigen::Vector3d>& tsls) {
  json list = json::array();
  for (const auto& t : tsls)
    list.push_back({{"pose", json::parse(zeros(48))}, {"shape", json::parse(zeros(10))}, {"tsl", {t.x(), t.y(), t.z()}}});
  std::ofstream(path) << list.dump();
}

// The open hand's vertices (m) at the flat pose and zero translation, from `hand forward`.
Eigen::MatrixXd rest_vertices(const std::string& dir) {
  write_params(dir + "/rest.json", {Eigen::Vector3d::Zero()});
  const CliRun r = run_oakink("hand forward --model open --params " + dir + "/rest.json --out " + dir + "/rest_out.json", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(dir + "/rest_out.json"));
  const auto& v = j.at(0).at("verts_m");
  Eigen::MatrixXd V(v.size(), 3);
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int c = 0; c < 3; ++c) V(Eigen::Index(i), c) = v[i][std::size_t(c)].get<double>();
  return V;
}

TEST(CliMetrics, BoxAroundTheFingertipsAndAFarHand) {
  REQUIRE_OAKINK();
  const std::string dir = oakink::testing::temp_dir();
  const Eigen::MatrixXd V = rest_vertices(dir);
  ASSERT_GT(V.rows(), 100);
  // The fingers point to -x: a box reaching 1 cm past the fingertips' extreme x, far wider
  // than the hand in y and z and 10 cm deep. Every hand vertex inside it is nearest to its
  // +x face, so the deepest is the extreme one at exactly 1 cm.
  const double tip_x = V.col(0).minCoeff();
  const Eigen::Vector3d lo(tip_x - 0.10, -0.15, -0.15), hi(tip_x + 0.01, 0.15, 0.15);
  ASSERT_LT(V.rightCols(2).cwiseAbs().maxCoeff(), 0.13);
  write_box(dir + "/box.obj", lo, hi);
  // OakInk's variant: the largest, over the inside vertices, of the distance to the nearest
  // of the box's 8 corners.
  double oakink_depth = 0;
  int inside = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Vector3d p = V.row(i).transpose();
    if ((p.array() <= lo.array()).any() || (p.array() >= hi.array()).any()) continue;
    ++inside;
    double nearest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d c((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
      nearest = std::min(nearest, (p - c).norm());
    }
    oakink_depth = std::max(oakink_depth, nearest);
  }
  ASSERT_GT(inside, 0);
  // Grasp 0 at the origin; grasp 1 moved 1 m away along +x.
  write_params(dir + "/p.json", {Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0)});
  const std::string common =
      "metrics grasp --object " + dir + "/box.obj --model open --params " + dir + "/p.json --json --volume-resolution 64";
  const CliRun r = run_oakink(common, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 2u);
  const json& in = j[0];
  EXPECT_NEAR(in.at("penetration_depth_cm").get<double>(), 1.0, 1e-6);
  EXPECT_EQ(in.at("inside_vertices").get<int>(), inside);
  EXPECT_TRUE(in.at("in_contact").get<bool>());
  EXPECT_GT(in.at("intersection_volume_cm3").get<double>(), 0.1);
  EXPECT_TRUE(in.at("sim_displacement_cm").is_number());
  // The far hand: nothing, and the box falls freely for 35 steps of 1/240 s.
  const json& far = j[1];
  EXPECT_EQ(far.at("penetration_depth_cm").get<double>(), 0.0);
  EXPECT_EQ(far.at("intersection_volume_cm3").get<double>(), 0.0);
  EXPECT_FALSE(far.at("in_contact").get<bool>());
  EXPECT_NEAR(far.at("sim_displacement_cm").get<double>(), oakink::metrics::free_fall_displacement_cm(), 1e-6);

  const CliRun v = run_oakink(common + " --penetration oakink-vertex --no-sim", dir);
  ASSERT_EQ(v.code, 0) << v.err;
  const json jv = json::parse(v.out);
  EXPECT_NEAR(jv[0].at("penetration_depth_cm").get<double>(), 100 * oakink_depth, 1e-6);
  EXPECT_TRUE(jv[0].at("sim_displacement_cm").is_null());
  EXPECT_EQ(jv[1].at("penetration_depth_cm").get<double>(), 0.0);

  // Text output: a line per grasp and the summary with the contact ratio.
  const CliRun t = run_oakink("metrics grasp --object " + dir + "/box.obj --params " + dir + "/p.json --no-sim", dir);
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("grasp 1:"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("contact ratio 0.500"), std::string::npos) << t.out;
}

TEST(CliMetrics, OpenScanObject) {
  REQUIRE_OAKINK();
  OAKINK_REQUIRE_YCB(scan, "005_tomato_soup_can.obj");
  const std::string dir = oakink::testing::temp_dir();
  // The YCB can (closed once welded at its texture seams) with one triangle taken out of its
  // side: an open scan, which the evaluator makes watertight for the volume and simulation.
  oakink::geom::ReadOptions ro;
  ro.weld = true;
  const oakink::geom::Mesh can = oakink::geom::read_mesh(scan, ro);
  Eigen::Index hole = 0;
  Eigen::VectorXd x(can.num_faces());
  for (int f = 0; f < can.num_faces(); ++f) x[f] = can.V(can.F(f, 0), 0) + can.V(can.F(f, 1), 0) + can.V(can.F(f, 2), 0);
  x.minCoeff(&hole);
  oakink::geom::Mesh open = can;
  open.F.resize(can.num_faces() - 1, 3);
  for (int f = 0, r = 0; f < can.num_faces(); ++f)
    if (f != hole) open.F.row(r++) = can.F.row(f);
  oakink::geom::write_mesh(dir + "/open_can.obj", open);
  // A hand 1 m away from the can (which stands at the origin): nothing, and free fall.
  write_params(dir + "/p.json", {Eigen::Vector3d(1, 1, 1)});
  const CliRun r = run_oakink("metrics grasp --object " + dir + "/open_can.obj --params " + dir +
                                  "/p.json --json --gravity 0,0,-9.8 --volume-resolution 64",
                              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0].at("penetration_depth_cm").get<double>(), 0.0);
  EXPECT_EQ(j[0].at("intersection_volume_cm3").get<double>(), 0.0);
  EXPECT_FALSE(j[0].at("in_contact").get<bool>());
  EXPECT_NEAR(j[0].at("sim_displacement_cm").get<double>(), oakink::metrics::free_fall_displacement_cm(), 1e-6);
  EXPECT_NE(r.err.find("made watertight"), std::string::npos) << r.err;
}

TEST(CliMetrics, ErrorsAreOneSentence) {
  REQUIRE_OAKINK();
  const std::string dir = oakink::testing::temp_dir();
  write_box(dir + "/box.obj", Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.05));
  std::ofstream(dir + "/short.json") << "[{\"pose\": " << zeros(47) << "}]";
  write_params(dir + "/p.json", {Eigen::Vector3d::Zero()});
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases{
      {"--object " + dir + "/missing.obj --params " + dir + "/p.json", "missing.obj does not exist"},
      {"--object " + dir + "/box.obj --params " + dir + "/short.json", "params[0]: pose has 47 values, expected 48."},
      {"--object " + dir + "/box.obj --params " + dir + "/p.json --model " + dir + "/no.pkl", "does not exist"},
      {"--object " + dir + "/box.obj --params " + dir + "/p.json --penetration deepest", "--penetration must be"},
      {"--object " + dir + "/box.obj --params " + dir + "/p.json --gravity 0,1", "gravity"},
  };
  for (const auto& c : cases) {
    const CliRun r = run_oakink("metrics grasp " + c.args, dir);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

}  // namespace
