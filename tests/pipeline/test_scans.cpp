// A user's folder of scans: listing (sidecars, the stem mapping, clear refusals) and a build on
// a folder whose scan has no parts: labelled by transfer, grasped, transferred to, reported.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/oak/taxonomy.hpp"
#include "oakink/pipeline/build_repo.hpp"
#include "oakink/pipeline/report.hpp"
#include "oakink/pipeline/scans.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using namespace oakink;
using namespace oakink::pipeline;

namespace {

// A mug of another seed than the library's, written without parts: a "scan" of a mug.
std::string write_scan(const std::string& dir, const std::string& stem) {
  fs::create_directories(dir);
  const oak::Object o = oak::generate_object("mug", 987654321);
  geom::Mesh m = o.mesh;
  m.labels.clear();
  const std::string path = dir + "/" + stem + ".obj";
  geom::write_obj(path, m);
  return path;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Scans, CategoryFromSidecarOrMappingAndClearRefusals) {
  const oak::Taxonomy tax = oak::Taxonomy::builtin();
  const std::string dir = oakink::testing::temp_dir() + "/scans";
  write_scan(dir, "b_cup");
  write_scan(dir, "a_mug");
  std::ofstream(dir + "/a_mug.json") << R"({"category": "mug", "id": "my-mug"})";
  std::ofstream(dir + "/notes.txt") << "not a mesh";

  // b_cup has neither a sidecar nor a mapping: the error names it, and only it.
  const std::string e = error_of([&] { list_scans(dir, {}, tax); });
  EXPECT_NE(e.find("no category for b_cup.obj"), std::string::npos) << e;
  EXPECT_EQ(e.find("a_mug.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("--scan-category"), std::string::npos) << e;

  const auto scans = list_scans(dir, {{"b_cup", "Mug"}}, tax);
  ASSERT_EQ(scans.size(), 2u);  // sorted by name, the .txt ignored
  EXPECT_EQ(scans[0].id, "my-mug");
  EXPECT_EQ(scans[0].category, "mug");
  EXPECT_FALSE(scans[0].sidecar.empty());
  EXPECT_FALSE(scans[0].has_parts);
  EXPECT_EQ(scans[1].id, "b_cup");
  EXPECT_EQ(scans[1].category, "mug");  // canonical name

  EXPECT_NE(error_of([&] { list_scans(dir, {{"b_cup", "teacup-ish"}}, tax); }).find("unknown category for b_cup.obj"),
            std::string::npos);
  EXPECT_NE(error_of([&] { list_scans(dir, {{"b_cup", "mug"}, {"c_typo", "mug"}}, tax); }).find("c_typo"),
            std::string::npos);
  const std::string empty = oakink::testing::temp_dir() + "/empty";
  fs::create_directories(empty);
  EXPECT_NE(error_of([&] { list_scans(empty, {}, tax); }).find("holds no .obj or .ply"), std::string::npos);
  EXPECT_THROW(list_scans(empty + "/absent", {}, tax), InvalidInputError);
}

TEST(Scans, BuildOptionsTakeTheScansCategories) {
  const std::string dir = oakink::testing::temp_dir() + "/scans";
  write_scan(dir, "cup");
  BuildOptions o;
  o.repo_dir = "x";
  o.objects_from = dir;
  o.object_categories = {{"cup", "mug"}};
  EXPECT_EQ(resolve_build_options(o).categories, std::vector<std::string>{"mug"});
  o.categories = {"knife"};
  EXPECT_EQ(resolve_build_options(o).categories, (std::vector<std::string>{"knife", "mug"}));
  o.objects_from.clear();
  EXPECT_THROW(resolve_build_options(o), InvalidInputError);  // a mapping without a folder
}

// The smallest build with a scan: the scan gets parts by label transfer (a handle among them),
// grasps synthesised on it, the source object's grasps transferred to it, its own report rows.
TEST(Scans, ABuildRunsEveryStageOnAScanWithoutParts) {
  const std::string tmp = oakink::testing::temp_dir();
  write_scan(tmp + "/scans", "scan_mug");
  BuildOptions o;
  o.repo_dir = tmp + "/repo";
  o.size = BuildSize::Quick;
  o.categories = {"mug"};
  o.objects_per_category = 3;
  o.grasps_per_intent = 1;
  o.intents = {"hold"};
  o.synthesis_pitch_mm = 4;
  o.deepsdf_steps = 80;
  o.deepsdf_width = 64;
  o.deepsdf_depth = 4;
  o.deepsdf_code = 16;
  o.sdf_samples = 5000;
  o.path_count = 2;
  o.path_resolution = 24;
  o.progress = false;
  o.objects_from = tmp + "/scans";
  o.object_categories = {{"scan_mug", "mug"}};
  o.label_sources = 2;
  const BuildReport b = run_build(o);
  EXPECT_EQ(b.stages[0].counts.value("scans_added", -1), 1) << b.stages[0].counts.dump();

  const repo::Repository r = repo::Repository::open(o.repo_dir);
  const auto scan = r.find_object("scan_mug");
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan->source, oak::Source::User);
  bool handle = false;
  for (const auto& p : scan->parts) handle = handle || (p.name == "handle" && p.vertex_count > 50);
  EXPECT_TRUE(handle) << "the scan's parts should include its handle";

  repo::InteractionQuery q;
  q.object_id = "scan_mug";
  int own = 0, transferred = 0;
  for (const auto& x : r.find_interactions(q))
    (x.provenance.kind == ink::ProvenanceKind::Transferred ? transferred : own)++;
  EXPECT_GE(transferred, 1) << "the source object's grasp should be transferred to the scan";
  const ReportData d = summarise_repository(r);
  EXPECT_EQ(d.scan_transferred.interactions, transferred);
  EXPECT_EQ(d.scan_source.interactions, own);
  EXPECT_GE(own, 1) << "the synthesis should have stored a grasp (or its rejection) on the scan";
  std::ifstream md(o.repo_dir + "/report/README.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("transferred to scans"), std::string::npos);

  // Built again: nothing to do; the scan is not added twice.
  const BuildReport again = run_build(o);
  for (const auto& s : again.stages) EXPECT_TRUE(s.skipped) << s.name;
}
