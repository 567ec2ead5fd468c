// Importers: the procedural library, user meshes with JSON sidecars (folder or file, labels
// from the sidecar or a PLY label property), the released OakBase layout with its metadata;
// each all-or-nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/repo/importers.hpp"
#include "repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
namespace oak = oakink::oak;
namespace geom = oakink::geom;
namespace repo = oakink::repo;
using repo_testing::snapshot;
using repo_testing::write_text;

TEST(ImportProcedural, BuildsTheRequestedInstancesDeterministically) {
  std::string base = oakink::testing::temp_dir();
  auto r = repo::Repository::open(base + "/r", repo::OpenMode::Create);
  repo::ProceduralImport p;
  p.per_category = 2;
  p.seed = 9;
  p.categories = {"donut", "Box"};
  auto report = repo::import_procedural(r, p);
  EXPECT_EQ(report.added, 4u);
  EXPECT_EQ(report.per_category.at("box"), 2u);
  EXPECT_EQ(report.ids, (std::vector<std::string>{"proc-donut-s9-0000", "proc-donut-s9-0001", "proc-box-s9-0000", "proc-box-s9-0001"}));
  EXPECT_NE(report.summary().find("imported 4 objects"), std::string::npos);
  oak::Object o = r.load_object("proc-donut-s9-0001");
  EXPECT_EQ(o.provenance.seed, oak::instance_seed(9, "donut", 1));
  EXPECT_EQ(o.mesh.V, oak::generate_object("donut", o.provenance.seed).mesh.V);
  EXPECT_TRUE(geom::check_topology(o.mesh).watertight);
  // The same build again extends: every instance is there already and is kept, the store
  // unchanged; another seed adds.
  const auto before = snapshot(base + "/r");
  const auto again = repo::import_procedural(r, p);
  EXPECT_EQ(again.added, 0u);
  EXPECT_EQ(again.already_present, 4u);
  EXPECT_EQ(r.count_objects(), 4u);
  EXPECT_EQ(repo_testing::differences(before, snapshot(base + "/r")), "");
  p.seed = 10;
  p.categories = {"box"};
  EXPECT_EQ(repo::import_procedural(r, p).added, 2u);
  p.categories = {"spatula"};  // every taxonomy category has a generator; this is none
  EXPECT_THROW(repo::import_procedural(r, p), oakink::InvalidInputError);
  EXPECT_EQ(r.count_objects(), 6u);
}

namespace {

// Three user meshes in a folder: a PLY whose labels give the parts, an OBJ with explicit vertex
// lists (in millimetres), a PLY without labels and a single part.
std::string user_folder(const std::string& base) {
  std::string dir = base + "/meshes_in";
  fs::create_directories(dir);
  geom::Mesh a = repo_testing::labelled_box(0.06);
  geom::write_ply(dir + "/a_box.ply", a);
  write_text(dir + "/a_box.json", R"({"name": "tea box", "category": "box",
    "parts": [{"name": "body", "phrases": ["contain_sth", "held_by_hand"]},
              {"name": "lid", "label": 1, "phrases": ["cover sth"]}]})");
  geom::Mesh b = repo_testing::labelled_box(40.0);  // mm
  b.labels.clear();
  geom::write_obj(dir + "/b_knife.obj", b);
  write_text(dir + "/b_knife.json", R"({"id": "my-knife", "category": "knife", "scale": 0.001, "source": "ycb",
    "parts": [{"name": "blade", "phrases": ["cut sth", "stab sth"], "vertices": [0, 1, 2, 3]},
              {"name": "handle", "phrases": ["handled by sth"], "vertices": [4, 5, 6, 7]}]})");
  geom::Mesh c = repo_testing::labelled_box(0.07);
  c.labels.clear();
  geom::write_ply(dir + "/c_apple.ply", c);
  write_text(dir + "/c_apple.json", R"({"category": "apple", "recenter": false, "parts": [{"name": "body", "phrases": ["no function"]}]})");
  return dir;
}

}  // namespace

TEST(ImportMeshes, ReadsAFolderWithSidecars) {
  std::string base = oakink::testing::temp_dir();
  std::string dir = user_folder(base);
  auto r = repo::Repository::open(base + "/r", repo::OpenMode::Create);
  auto report = repo::import_meshes(r, dir, {});
  ASSERT_EQ(report.added, 3u);
  EXPECT_EQ(report.ids, (std::vector<std::string>{"user-a_box", "my-knife", "user-c_apple"}));
  oak::Object a = r.load_object("user-a_box");
  EXPECT_EQ(a.name, "tea box");
  EXPECT_EQ(a.parts[1].vertices, (std::vector<int>{4, 5, 6, 7}));
  EXPECT_EQ(a.parts[0].phrases, (std::vector<std::string>{"contain sth", "hold by sth"}));
  EXPECT_NEAR(geom::bounding_box(a.mesh).center().norm(), 0, 1e-12);  // recentred
  oak::Object k = r.load_object("my-knife");
  EXPECT_EQ(k.source, oak::Source::YCB);
  EXPECT_NEAR(geom::bounding_box(k.mesh).extent().x(), 0.04, 1e-12);  // mm -> m
  EXPECT_DOUBLE_EQ(k.scale, 0.001);
  EXPECT_EQ(k.parts[0].vertices, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_NE(k.provenance.imported_from.find("b_knife.obj"), std::string::npos);
  oak::Object c = r.load_object("user-c_apple");
  EXPECT_EQ(c.parts[0].vertex_count, 8);
  EXPECT_NEAR(geom::bounding_box(c.mesh).min.norm(), 0, 1e-12);  // not recentred
}

TEST(ImportMeshes, ABadFileAtPositionKImportsNothing) {
  std::string base = oakink::testing::temp_dir();
  std::string dir = user_folder(base);
  repo::Repository::open(base + "/r", repo::OpenMode::Create).add_object(oak::generate_object("box", 1));
  const auto before = snapshot(base + "/r");
  struct Case {
    const char* file;
    std::string text;
  };
  // Each breaks the second file (b_knife) in another way; a and c are fine.
  std::vector<Case> cases = {
      {"b_knife.json", R"({"category": "knife", "parts": [{"name": "blade", "phrases": ["slice sth"]}]})"},
      {"b_knife.json", R"({"category": "knife", "parts": [{"name": "blade", "phrases": ["cut sth"], "vertices": [0, 8]}]})"},
      {"b_knife.json", R"({"category": "kitchen thing", "parts": [{"name": "blade", "phrases": ["cut sth"]}]})"},
      {"b_knife.json", R"({"parts": [{"name": "blade", "phrases": ["cut sth"]}]})"},
      {"b_knife.json", R"({"category": "knife", "parts": [{"name": "a", "phrases": ["cut sth"]}, {"name": "b", "phrases": ["cut sth"]}]})"},
      {"b_knife.json", "{not json"},
      {"b_knife.obj", "v 0 0 0\nf 1 2 3\n"},
  };
  for (const auto& cs : cases) {
    std::string keep_json = user_folder(base);  // restore all three
    write_text(dir + "/" + cs.file, cs.text);
    {
      auto r = repo::Repository::open(base + "/r", repo::OpenMode::ReadWrite);
      try {
        repo::import_meshes(r, dir, {});
        ADD_FAILURE() << "imported despite " << cs.text;
      } catch (const oakink::Error& e) {
        EXPECT_NE(std::string(e.what()).find("file 2 of 3"), std::string::npos) << e.what();
      }
      EXPECT_EQ(r.count_objects(), 1u);
    }
    EXPECT_EQ(repo_testing::differences(before, snapshot(base + "/r")), "") << cs.text;
  }
  // A mesh without a sidecar is refused with a message that says what to add.
  user_folder(base);
  fs::remove(dir + "/c_apple.json");
  auto r = repo::Repository::open(base + "/r", repo::OpenMode::ReadWrite);
  try {
    repo::import_meshes(r, dir, {});
    ADD_FAILURE();
  } catch (const oakink::IOError& e) {
    EXPECT_NE(std::string(e.what()).find("has no sidecar"), std::string::npos) << e.what();
  }
  // A single file with an explicit sidecar.
  repo::MeshImport one;
  one.sidecar = dir + "/a_box.json";
  EXPECT_EQ(repo::import_meshes(r, dir + "/a_box.ply", one).added, 1u);
}

namespace {

// A released-layout fixture: two OakBase instances with part point files (ASCII and binary),
// their object meshes in OakInkObjectsV2/<name>/align/ found through metadata/object_id.json
// and virtual_object_id.json, all in a raw frame offset from the origin.
struct OakBaseFixture {
  std::string root, oakbase, meta, objects, virtual_objects;
  oak::Object sprayer, mug;
  geom::Vec3 offset{0.3, -0.2, 0.05};
};

OakBaseFixture make_oakbase(const std::string& base) {
  OakBaseFixture f;
  f.root = base + "/release";
  f.oakbase = f.root + "/OakBase";
  f.meta = f.root + "/shape/metaV2";
  f.objects = f.root + "/shape/OakInkObjectsV2";
  f.virtual_objects = f.root + "/shape/OakInkVirtualObjectsV2";
  static const oak::Object sprayer = oak::generate_object("trigger sprayer", 21), mug = oak::generate_object("mug", 22);
  f.sprayer = sprayer;
  f.mug = mug;
  const std::vector<std::vector<std::string>> sprayer_attrs = {
      {"contain_sth", "held_by_hand"}, {"held_by_hand"}, {"trigger_sth", "pressed/unpressed_by_hand"}, {"spray_sth"}};
  const std::vector<std::vector<std::string>> mug_attrs = {{"contain_sth", "held_by_hand"}, {"held_by_hand"}};
  auto write_instance = [&](const oak::Object& o, const std::string& folder, const std::string& id,
                            const std::vector<std::vector<std::string>>& attrs, const std::string& mesh_dir,
                            const std::string& name) {
    geom::Mesh raw = o.mesh;
    raw.V.rowwise() += f.offset.transpose();
    for (std::size_t p = 0; p < o.parts.size(); ++p) {
      // Every second vertex of the part, as the released part point clouds are subsampled.
      std::vector<int> keep;
      for (std::size_t i = 0; i < o.parts[p].vertices.size(); i += 2) keep.push_back(o.parts[p].vertices[i]);
      geom::MatX3d P(long(keep.size()), 3);
      for (std::size_t i = 0; i < keep.size(); ++i) P.row(long(i)) = raw.V.row(keep[i]);
      char stem[32];
      std::snprintf(stem, sizeof stem, "part_%02zu", p);
      fs::path dir = fs::path(f.oakbase) / folder / id;
      repo_testing::write_points_ply(dir / (std::string(stem) + ".ply"), P, p % 2 == 1);
      nlohmann::json j = {{"name", o.parts[p].name}, {"attr", attrs[p]}};
      write_text(dir / (std::string(stem) + ".json"), j.dump());
    }
    raw.labels.clear();
    fs::create_directories(mesh_dir + "/" + name + "/align");
    geom::write_obj(mesh_dir + "/" + name + "/align/" + name + "_align.obj", raw);
    write_text(mesh_dir + "/" + name + "/align/" + name + "_raw_scan.obj", "v 0 0 0\n");  // not the align mesh
  };
  write_instance(f.sprayer, "trigger_sprayer", "S10001", sprayer_attrs, f.objects, "sprayer_blue");
  write_instance(f.mug, "mug", "C22001", mug_attrs, f.virtual_objects, "mug_virtual_7");
  write_text(f.meta + "/object_id.json", R"({"S10001": {"name": "sprayer_blue"}})");
  write_text(f.meta + "/virtual_object_id.json", R"({"C22001": {"name": "mug_virtual_7"}})");
  return f;
}

repo::OakBaseImport oakbase_options(const OakBaseFixture& f) {
  repo::OakBaseImport o;
  o.metadata_dir = f.meta;
  o.mesh_roots = {f.objects, f.virtual_objects};
  return o;
}

double label_agreement(const oak::Object& got, const oak::Object& truth) {
  // Vertex order may differ (the OBJ is welded on read): compare by nearest position.
  int agree = 0;
  for (int v = 0; v < got.mesh.num_vertices(); ++v) {
    int best = 0;
    double bd = 1e9;
    for (int w = 0; w < truth.mesh.num_vertices(); ++w) {
      double d = (got.mesh.vertex(v) - truth.mesh.vertex(w)).squaredNorm();
      if (d < bd) bd = d, best = w;
    }
    agree += got.parts[std::size_t(got.mesh.labels[std::size_t(v)])].name ==
             truth.parts[std::size_t(truth.mesh.labels[std::size_t(best)])].name;
  }
  return double(agree) / got.mesh.num_vertices();
}

}  // namespace

TEST(ImportOakBase, ReadsTheReleasedLayoutWithMetadata) {
  std::string base = oakink::testing::temp_dir();
  OakBaseFixture f = make_oakbase(base);
  auto r = repo::Repository::open(base + "/r", repo::OpenMode::Create);
  auto report = repo::import_oakbase(r, f.oakbase, oakbase_options(f));
  ASSERT_EQ(report.added, 2u) << report.summary();
  EXPECT_EQ(report.per_category.at("trigger sprayer"), 1u);
  oak::Object s = r.load_object("S10001");
  EXPECT_EQ(s.name, "sprayer_blue");
  EXPECT_EQ(s.category, "trigger sprayer");
  ASSERT_EQ(s.parts.size(), 4u);
  EXPECT_EQ(s.parts[2].name, "trigger");
  EXPECT_EQ(s.parts[2].phrases, (std::vector<std::string>{"trigger sth", "pressed by sth"}));
  EXPECT_EQ(s.parts[0].phrases, (std::vector<std::string>{"contain sth", "hold by sth"}));
  EXPECT_NE(s.provenance.imported_from.find("sprayer_blue_align.obj"), std::string::npos);
  // Centred on the bounding box: the raw offset is undone.
  EXPECT_LT((geom::bounding_box(s.mesh).center()).norm(), 1e-6);
  EXPECT_NEAR(s.provenance.params.at("offset_x_m"), -f.offset.x(), 1e-3);
  EXPECT_GT(label_agreement(s, f.sprayer), 0.97);
  oak::Object m = r.load_object("C22001");
  EXPECT_EQ(m.name, "mug_virtual_7");
  EXPECT_GT(label_agreement(m, f.mug), 0.97);
  EXPECT_TRUE(geom::check_topology(m.mesh).watertight);
  // The intents follow from the imported phrases.
  auto intents = r.knowledge().intents("S10001");
  EXPECT_EQ(intents[0].part, "trigger");
}

TEST(ImportOakBase, RefusesBrokenReleasesAndImportsNothing) {
  std::string base = oakink::testing::temp_dir();
  repo::Repository::open(base + "/r", repo::OpenMode::Create).add_object(oak::generate_object("box", 2));
  const auto before = snapshot(base + "/r");
  auto expect_refused = [&](const OakBaseFixture& f, const repo::OakBaseImport& o, const char* needle) {
    {
      auto r = repo::Repository::open(base + "/r", repo::OpenMode::ReadWrite);
      try {
        repo::import_oakbase(r, f.oakbase, o);
        ADD_FAILURE() << "imported despite: " << needle;
      } catch (const oakink::Error& e) {
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      }
    }
    EXPECT_EQ(repo_testing::differences(before, snapshot(base + "/r")), "") << needle;
  };
  {
    OakBaseFixture f = make_oakbase(base + "/1");
    write_text(f.oakbase + "/mug/C22001/part_01.json", R"({"name": "handle", "attr": ["levitate_sth"]})");
    expect_refused(f, oakbase_options(f), "levitate_sth");
  }
  {
    OakBaseFixture f = make_oakbase(base + "/2");
    fs::create_directories(f.oakbase + "/toaster/T1");
    expect_refused(f, oakbase_options(f), "toaster");
  }
  {
    OakBaseFixture f = make_oakbase(base + "/3");
    expect_refused(f, repo::OakBaseImport{}, "no object mesh");  // meshes not given
  }
  {
    OakBaseFixture f = make_oakbase(base + "/4");
    // The mug's mesh in another frame than its parts (e.g. millimetres).
    geom::Mesh m = f.mug.mesh;
    m.V *= 1000.0;
    m.labels.clear();
    geom::write_obj(f.virtual_objects + "/mug_virtual_7/align/mug_virtual_7_align.obj", m);
    expect_refused(f, oakbase_options(f), "different frames or units");
  }
  {
    OakBaseFixture f = make_oakbase(base + "/5");
    fs::remove(f.oakbase + "/trigger_sprayer/S10001/part_03.json");
    expect_refused(f, oakbase_options(f), "part_03.json");
  }
}

TEST(ImportOakBase, ConcatenatesPartMeshesWhenThereIsNoObjectMesh) {
  std::string base = oakink::testing::temp_dir();
  geom::Mesh lower = repo_testing::labelled_box(0.04), upper = repo_testing::labelled_box(0.04);
  lower.labels.clear();
  upper.labels.clear();
  upper.V.col(2).array() += 0.05;
  fs::create_directories(base + "/OakBase/power_drill/D1");
  geom::write_ply(base + "/OakBase/power_drill/D1/part_00.ply", lower);
  geom::write_ply(base + "/OakBase/power_drill/D1/part_01.ply", upper);
  write_text(base + "/OakBase/power_drill/D1/part_00.json", R"({"name": "handle", "attr": ["held_by_hand"]})");
  write_text(base + "/OakBase/power_drill/D1/part_01.json", R"({"name": "trigger", "attr": ["trigger_sth", "pressed/unpressed_by_hand"]})");
  auto r = repo::Repository::open(base + "/r", repo::OpenMode::Create);
  auto report = repo::import_oakbase(r, base + "/OakBase", {});
  ASSERT_EQ(report.added, 1u);
  oak::Object d = r.load_object("D1");
  EXPECT_EQ(d.category, "drill");
  EXPECT_EQ(d.num_vertices, 16);
  EXPECT_EQ(d.parts[0].vertex_count, 8);
  EXPECT_EQ(d.parts[1].vertex_count, 8);
}
