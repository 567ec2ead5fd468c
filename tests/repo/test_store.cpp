// The repository store: creation and refusal of foreign directories, round trips of objects
// and provenance, queries, byte-for-byte unchanged stores after refused or interrupted writes,
// WAL readers during a write, persisted extensions, export.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"
#include "repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
namespace oak = oakink::oak;
namespace repo = oakink::repo;
using repo_testing::snapshot;

namespace {

using repo_testing::box_object;

void sql(const std::string& db_path, const std::string& statement) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, statement.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

std::string sql_text(const std::string& db_path, const std::string& query) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, query.c_str(), -1, &s, nullptr);
  std::string out;
  if (sqlite3_step(s) == SQLITE_ROW) out = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

}  // namespace

TEST(Store, CreatesAVersionedWalRepository) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::Create);
    EXPECT_EQ(r.schema_version(), repo::latest_schema_version());
    EXPECT_TRUE(r.writable());
    EXPECT_EQ(r.count_objects(), 0u);
  }
  EXPECT_TRUE(fs::exists(dir + "/oakink.sqlite"));
  EXPECT_TRUE(fs::is_directory(dir + "/meshes"));
  std::string db = dir + "/oakink.sqlite";
  EXPECT_EQ(sql_text(db, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(std::stoll(sql_text(db, "PRAGMA application_id")), repo::kApplicationId);
  EXPECT_EQ(std::stoi(sql_text(db, "PRAGMA user_version")), repo::latest_schema_version());
  // Opening an existing repository with Create is fine; read-only refuses writes.
  auto again = repo::Repository::open(dir, repo::OpenMode::Create);
  auto ro = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
  EXPECT_FALSE(ro.writable());
  EXPECT_THROW(ro.add_object(box_object("b1")), oakink::InvalidInputError);
}

TEST(Store, RefusesDirectoriesThatAreNotRepositoriesAndLeavesThemUntouched) {
  std::string base = oakink::testing::temp_dir();
  // Absent directory, read-only or read-write: refused, not created.
  EXPECT_THROW(repo::Repository::open(base + "/absent"), oakink::ConsistencyError);
  EXPECT_THROW(repo::Repository::open(base + "/absent", repo::OpenMode::ReadWrite), oakink::ConsistencyError);
  EXPECT_FALSE(fs::exists(base + "/absent"));
  // A non-empty folder without a database.
  repo_testing::write_text(base + "/photos/cat.jpg", "not a repository");
  auto before = snapshot(base + "/photos");
  EXPECT_THROW(repo::Repository::open(base + "/photos", repo::OpenMode::Create), oakink::ConsistencyError);
  EXPECT_THROW(repo::Repository::open(base + "/photos"), oakink::ConsistencyError);
  EXPECT_EQ(repo_testing::differences(before, snapshot(base + "/photos")), "");
  // A regular file.
  repo_testing::write_text(base + "/file", "x");
  EXPECT_THROW(repo::Repository::open(base + "/file", repo::OpenMode::Create), oakink::ConsistencyError);
  // Another application's SQLite database.
  fs::create_directories(base + "/other");
  sql(base + "/other/oakink.sqlite", "PRAGMA application_id = 1234; CREATE TABLE t (x); INSERT INTO t VALUES (1);");
  before = snapshot(base + "/other");
  try {
    repo::Repository::open(base + "/other", repo::OpenMode::Create);
    ADD_FAILURE() << "opened a foreign database";
  } catch (const oakink::ConsistencyError& e) {
    EXPECT_NE(std::string(e.what()).find("application_id"), std::string::npos) << e.what();
  }
  EXPECT_EQ(repo_testing::differences(before, snapshot(base + "/other")), "");
  // A newer schema than this build knows.
  std::string newer = base + "/newer";
  repo::Repository::open(newer, repo::OpenMode::Create);
  sql(newer + "/oakink.sqlite", "PRAGMA user_version = " + std::to_string(repo::latest_schema_version() + 1));
  before = snapshot(newer);
  EXPECT_THROW(repo::Repository::open(newer, repo::OpenMode::ReadWrite), oakink::ConsistencyError);
  EXPECT_THROW(repo::Repository::open(newer), oakink::ConsistencyError);
  EXPECT_EQ(repo_testing::differences(before, snapshot(newer)), "");
  // Not an SQLite file at all, and an empty one.
  repo_testing::write_text(base + "/garbage/oakink.sqlite", std::string(4096, 'g'));
  before = snapshot(base + "/garbage");
  EXPECT_THROW(repo::Repository::open(base + "/garbage", repo::OpenMode::ReadWrite), oakink::ConsistencyError);
  EXPECT_EQ(repo_testing::differences(before, snapshot(base + "/garbage")), "");
  repo_testing::write_text(base + "/empty/oakink.sqlite", "");
  EXPECT_THROW(repo::Repository::open(base + "/empty", repo::OpenMode::ReadWrite), oakink::ConsistencyError);
  EXPECT_EQ(fs::file_size(base + "/empty/oakink.sqlite"), 0u);
}

TEST(Store, RoundTripsObjectsPartsAndProvenance) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  oak::Object donut = oak::generate_object("donut", 0xF123456789ABCDEFull);  // seed above 2^63
  r.add_object(donut);
  r.add_object(box_object("b1"));
  EXPECT_EQ(r.count_objects(), 2u);
  EXPECT_TRUE(r.contains(donut.id));
  EXPECT_FALSE(r.contains("nope"));
  oak::Object back = r.load_object(donut.id);
  EXPECT_EQ(back.mesh.V, donut.mesh.V);
  EXPECT_EQ(back.mesh.F, donut.mesh.F);
  EXPECT_EQ(back.mesh.labels, donut.mesh.labels);
  ASSERT_EQ(back.parts.size(), donut.parts.size());
  for (std::size_t i = 0; i < back.parts.size(); ++i) {
    EXPECT_EQ(back.parts[i].name, donut.parts[i].name);
    EXPECT_EQ(back.parts[i].phrases, donut.parts[i].phrases);
    EXPECT_EQ(back.parts[i].vertices, donut.parts[i].vertices);
  }
  EXPECT_EQ(back.category, "donut");
  EXPECT_EQ(back.source, oak::Source::Procedural);
  EXPECT_EQ(back.provenance.generator, "oakink.procedural.donut/1");
  EXPECT_EQ(back.provenance.seed, 0xF123456789ABCDEFull);
  EXPECT_EQ(back.provenance.params, donut.provenance.params);
  EXPECT_FALSE(back.provenance.created_at.empty());
  // The same seed regenerates the stored mesh exactly.
  EXPECT_EQ(oak::generate_object("donut", back.provenance.seed).mesh.V, back.mesh.V);
  // Canonical phrases were stored for the toolkit spellings.
  auto b1 = r.find_object("b1");
  ASSERT_TRUE(b1);
  EXPECT_EQ(b1->parts[0].phrases, (std::vector<std::string>{"contain sth", "hold by sth"}));
  EXPECT_EQ(b1->parts[1].vertex_count, 4);
  EXPECT_EQ(b1->num_vertices, 8);
  EXPECT_THROW(r.load_object("nope"), oakink::ConsistencyError);
  // A missing mesh file is an IOError naming it.
  fs::remove(r.mesh_path("b1"));
  EXPECT_THROW(r.load_object("b1"), oakink::IOError);
}

TEST(Store, AnswersQueriesLikeTheKnowledgeBase) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  repo::ProceduralImport p;
  p.per_category = 2;
  p.seed = 3;
  p.categories = {"box", "donut", "banana"};
  repo::import_procedural(r, p);
  r.add_object(box_object("b1"));
  r.add_object(box_object("k1", "knife"));
  EXPECT_EQ(r.count_objects(), 8u);
  auto by_cat = r.find_objects({"box", "", "", "", 0});
  ASSERT_EQ(by_cat.size(), 3u);
  EXPECT_EQ(by_cat[0].id, "proc-box-s3-0000");
  EXPECT_EQ(by_cat[2].id, "b1");
  EXPECT_EQ(r.find_objects({"", "functool", "", "", 0}).size(), 4u);  // donuts and bananas
  EXPECT_EQ(r.find_objects({"", "", "cover_sth", "", 0}).size(), 4u);  // boxes' lids and the knife-box
  EXPECT_EQ(r.find_objects({"", "", "", "procedural", 0}).size(), 6u);
  EXPECT_EQ(r.find_objects({"", "", "", "", 5}).size(), 5u);
  EXPECT_EQ(r.find_objects({"box", "", "no function", "", 0}).size(), 0u);
  EXPECT_THROW(r.find_objects({"toaster", "", "", "", 0}), oakink::ConsistencyError);
  EXPECT_THROW(r.find_objects({"", "", "levitate sth", "", 0}), oakink::ConsistencyError);
  // Records carry parts; the graph built from them answers like one built by hand.
  oak::KnowledgeBase kb = r.knowledge();
  EXPECT_EQ(kb.size(), 8u);
  for (const auto* o : kb.objects()) {
    auto a = r.similar(o->id, 5), b = kb.similar(o->id, 5);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].id, b[i].id);
      EXPECT_DOUBLE_EQ(a[i].similarity, b[i].similarity);
    }
  }
  EXPECT_EQ(kb.intents("b1")[0].supported, true);
}

TEST(Store, RefusedAdditionsLeaveTheStoreByteForByteUnchanged) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  repo::Repository::open(dir, repo::OpenMode::Create).add_object(box_object("b1"));
  const auto before = snapshot(dir);
  auto refuse = [&](const oak::Object& o, const char* what) {
    {
      auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
      EXPECT_THROW(r.add_object(o), oakink::Error) << what;
      EXPECT_EQ(r.count_objects(), 1u) << what;
    }
    EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "") << what;
  };
  refuse(box_object("b1"), "duplicate id");
  oak::Object o = box_object("b2");
  o.parts[0].phrases = {"juggle sth"};
  refuse(o, "unknown phrase");
  o = box_object("b3");
  o.parts[0].vertices = {0, 1, 99};
  refuse(o, "vertex out of range");
  refuse(box_object("b4", "toaster"), "unknown category");
  refuse(box_object("b5", ""), "no category");
  o = box_object("b6");
  o.mesh = oakink::geom::Mesh{};
  refuse(o, "no mesh");
  o = box_object("b7");
  o.mesh.labels = {0, 0, 0, 0, 1, 1, 1, 2};
  refuse(o, "label beyond the parts");
}

TEST(Store, InterruptedTransactionsLeaveTheStoreUnchanged) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  repo::Repository::open(dir, repo::OpenMode::Create).add_object(box_object("b0"));
  const auto before = snapshot(dir);
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    repo::Transaction t(r);
    t.after_mesh_written = [](std::size_t k) {
      if (k == 2) throw oakink::IOError("simulated interruption after the third mesh");
    };
    t.add_object(box_object("b1"));
    t.add_object(box_object("b2"));
    EXPECT_THROW(t.add_object(box_object("b3")), oakink::IOError);
    // Written meshes are not visible until commit.
    EXPECT_FALSE(fs::exists(r.mesh_path("b1")));
  }  // abandoned: rolled back
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    EXPECT_EQ(r.count_objects(), 1u);
    repo::Transaction t(r);
    t.add_object(box_object("b1"));
    t.rollback();
    EXPECT_EQ(r.count_objects(), 1u);
  }
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
  // The importers run in one transaction: a failure at object k undoes objects 0..k-1.
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    repo::ProceduralImport p;
    p.per_category = 3;
    p.categories = {"box", "donut"};
    p.after_mesh_written = [](std::size_t k) {
      if (k == 4) throw oakink::IOError("simulated interruption");
    };
    EXPECT_THROW(repo::import_procedural(r, p), oakink::IOError);
    EXPECT_EQ(r.count_objects(), 1u);
  }
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
}

TEST(Store, ReadersSeeTheLastCommitWhileAWriterWorks) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  auto writer = repo::Repository::open(dir, repo::OpenMode::Create);
  writer.add_object(box_object("b0"));
  auto reader = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
  {
    repo::Transaction t(writer);
    t.add_object(box_object("b1"));
    t.add_object(box_object("b2"));
    EXPECT_EQ(reader.count_objects(), 1u);  // WAL: not blocked, sees the committed state
    EXPECT_FALSE(reader.contains("b1"));
    // A second writer cannot start while this one holds the lock.
    auto other = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    other.set_busy_timeout_ms(50);
    EXPECT_THROW(repo::Transaction t2{other}, oakink::IOError);
    t.commit();
  }
  EXPECT_EQ(reader.count_objects(), 3u);
  EXPECT_EQ(reader.load_object("b2").mesh.num_vertices(), 8);
}

TEST(Store, PersistsTaxonomyAndVocabularyExtensions) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::Create);
    r.add_category({"Spatula", oak::TopClass::Maniptool, "spatula.n.02", "a turner with a broad flat blade", {"turner"}, oak::Origin::User});
    r.add_phrase({"flip sth", oak::PhraseKind::Function, oak::Origin::User, "flip_sth", {}});
    EXPECT_THROW(r.add_category({"mug", oak::TopClass::Maniptool, "mug.n.04", "dup", {}, oak::Origin::User}), oakink::ConsistencyError);
    EXPECT_THROW(r.add_phrase({"cut_sth", oak::PhraseKind::Function, oak::Origin::User, "", {}}), oakink::ConsistencyError);
  }
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  EXPECT_EQ(r.taxonomy().at("turner").name, "spatula");
  EXPECT_EQ(r.taxonomy().at("spatula").origin, oak::Origin::User);
  EXPECT_EQ(r.vocabulary().resolve("flip_sth")[0]->name, "flip sth");
  oak::Object s = box_object("s1", "turner");
  s.parts = {{"blade", {}, {"flip sth"}, 0}, {"handle", {}, {"handled by sth"}, 0}};
  r.add_object(s);
  EXPECT_EQ(r.find_objects({"spatula", "", "", "", 0}).size(), 1u);
  EXPECT_EQ(r.find_objects({"", "", "flip_sth", "", 0}).size(), 1u);
  // Category and phrase additions in a transaction that is abandoned are undone too.
  {
    repo::Transaction t(r);
    t.add_category({"ladle", oak::TopClass::Maniptool, "ladle.n.01", "a spoon-shaped vessel with a long handle", {}, oak::Origin::User});
  }
  EXPECT_EQ(r.taxonomy().find("ladle"), nullptr);
  EXPECT_EQ(repo::Repository::open(dir).taxonomy().find("ladle"), nullptr);
}

TEST(Store, ExportsMeshWithLabelsAndASidecarThatReimports) {
  std::string base = oakink::testing::temp_dir();
  auto r = repo::Repository::open(base + "/a", repo::OpenMode::Create);
  oak::Object mug = oak::generate_object("mug", 4);
  r.add_object(mug);
  std::string sidecar = repo::export_object(r, mug.id, base + "/out/mug.ply");
  EXPECT_EQ(sidecar, base + "/out/mug.json");
  auto m = oakink::geom::read_ply(base + "/out/mug.ply");
  EXPECT_EQ(m.labels, mug.mesh.labels);
  EXPECT_EQ(m.V, mug.mesh.V);
  std::ifstream in(sidecar);
  auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["category"], "mug");
  EXPECT_EQ(j["top_class"], "maniptool");
  EXPECT_EQ(j["parts"][1]["name"], "handle");
  EXPECT_EQ(j["parts"][1]["phrases"][0], "handled by sth");
  EXPECT_EQ(j["provenance"]["seed"], 4);
  // Re-import into another repository: same parts and vertex counts.
  auto r2 = repo::Repository::open(base + "/b", repo::OpenMode::Create);
  repo::import_meshes(r2, base + "/out/mug.ply", {});
  oak::Object back = r2.load_object(mug.id);
  ASSERT_EQ(back.parts.size(), 2u);
  EXPECT_EQ(back.parts[1].vertex_count, mug.parts[1].vertex_count);
  EXPECT_EQ(back.mesh.V, mug.mesh.V);
  EXPECT_THROW(repo::export_object(r, mug.id, base + "/out/mug.obj"), oakink::InvalidInputError);
  EXPECT_THROW(repo::export_object(r, "nope", base + "/out/x.ply"), oakink::ConsistencyError);
}

TEST(Store, MigratesOlderSchemasAndRollsBackAFailedMigration) {
  std::string dir = oakink::testing::temp_dir() + "/repo";
  const std::string db = dir + "/oakink.sqlite";
  repo::Repository::open(dir, repo::OpenMode::Create).add_object(box_object("b0"));
  ASSERT_EQ(repo::schema_migrations().size(), std::size_t(repo::latest_schema_version()));
  // A next version: a table referencing objects(id).
  std::vector<repo::Migration> next = repo::schema_migrations();
  const int v = int(next.size()) + 1;
  next.push_back({v, "test: notes", R"SQL(
CREATE TABLE test_notes (
  id        TEXT PRIMARY KEY,
  object_id TEXT NOT NULL REFERENCES objects (id),
  intent    TEXT NOT NULL
);
INSERT INTO test_notes (id, object_id, intent) SELECT 'g-' || id, id, 'use' FROM objects;
)SQL"});
  std::vector<repo::Migration> broken = next;
  broken.back().sql = "CREATE TABLE test_notes (id TEXT PRIMARY KEY); INSERT INTO no_such_table VALUES (1);";
  const auto before = snapshot(dir);
  // Read-only never migrates.
  EXPECT_EQ(repo::Repository::open(dir, repo::OpenMode::ReadOnly, next).schema_version(), v - 1);
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
  // A failing migration: refused with the migration named, the store as it was.
  try {
    repo::Repository::open(dir, repo::OpenMode::ReadWrite, broken);
    ADD_FAILURE() << "the broken migration was accepted";
  } catch (const oakink::IOError& e) {
    EXPECT_NE(std::string(e.what()).find("migration " + std::to_string(v) + " (test: notes)"), std::string::npos) << e.what();
  }
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
  // Lists that skip or reorder versions are refused before anything is opened.
  std::vector<repo::Migration> gap = next;
  gap.back().version = v + 1;
  EXPECT_THROW(repo::Repository::open(dir, repo::OpenMode::ReadWrite, gap), oakink::InvalidInputError);
  // The good migration: applied once, data kept, recorded.
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite, next);
    EXPECT_EQ(r.schema_version(), v);
    EXPECT_EQ(r.count_objects(), 1u);
  }
  EXPECT_EQ(repo::Repository::open(dir, repo::OpenMode::ReadWrite, next).schema_version(), v);
  // This build (without the test migration) now refuses the newer store and leaves it alone.
  const auto migrated = snapshot(dir);
  EXPECT_THROW(repo::Repository::open(dir, repo::OpenMode::ReadWrite), oakink::ConsistencyError);
  EXPECT_EQ(repo_testing::differences(migrated, snapshot(dir)), "");
  // (Read-only SQL connections leave -wal/-shm files behind, so these checks come last.)
  EXPECT_EQ(std::stoi(sql_text(db, "PRAGMA user_version")), v);
  EXPECT_EQ(sql_text(db, "SELECT object_id FROM test_notes WHERE id = 'g-b0'"), "b0");
  EXPECT_EQ(sql_text(db, "SELECT count(*) FROM test_notes"), "1");
  EXPECT_NE(sql_text(db, "SELECT value FROM repository_info WHERE key = 'migration.1'"), "");
  EXPECT_EQ(sql_text(db, "SELECT value FROM repository_info WHERE key = 'migration." + std::to_string(v) + "'").rfind("test: notes", 0), 0u);
}

// A malformed page in the middle of the file (issue 17: `oak add`, `ink synth` and `oak build`
// wrote into such a store and exited 0): opening for writing refuses it and leaves it
// byte-identical; reading still works, for what can be read.
TEST(Store, RefusesToWriteIntoADamagedFileAndLeavesItByteIdentical) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  {
    auto r = repo::Repository::open(dir, repo::OpenMode::Create);
    repo::Transaction t(r);
    for (int i = 0; i < 300; ++i) t.add_object(box_object("box-" + std::to_string(i)));
    t.commit();
  }
  const std::string db = dir + "/oakink.sqlite";
  const auto size = fs::file_size(db);
  const std::uintmax_t page = 4096, pages = size / page;
  ASSERT_GT(pages, 8u);
  {
    std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(pages / 2 * page));
    for (std::uintmax_t i = 0; i < page; ++i) f.put(char((i * 37 + 11) & 0xff));
  }
  const std::string copy = (fs::path(dir).parent_path() / "copy.sqlite").string();  // checked on a copy: no -wal / -shm here
  fs::copy_file(db, copy);
  ASSERT_NE(sql_text(copy, "PRAGMA quick_check"), "ok");  // the damage is there to find
  const auto before = snapshot(dir);
  try {
    repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    FAIL() << "a damaged store was opened for writing";
  } catch (const oakink::ConsistencyError& e) {
    EXPECT_NE(std::string(e.what()).find("is damaged"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nothing was written"), std::string::npos) << e.what();
  }
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
  EXPECT_NO_THROW(repo::Repository::open(dir, repo::OpenMode::ReadOnly));
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir)), "");
}
