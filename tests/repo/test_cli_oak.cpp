// The `oakink oak` commands, run as a subprocess: build, list, query, export, render; refused
// additions exit non-zero and leave the store byte-for-byte as it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "oakink/geom/io.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/repo/store.hpp"
#include "repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using repo_testing::snapshot;

namespace {

using oakink::testing::CliRun;
using oakink::testing::run_oakink;
std::string exe() { return oakink::testing::oakink_exe(); }

#define REQUIRE_OAKINK()                                                  \
  ASSERT_TRUE(fs::exists(exe())) << "the oakink program is not built: " << exe()

}  // namespace

TEST(OakCli, BuildsListsQueriesExportsAndRenders) {
  REQUIRE_OAKINK();
  std::string dir = oakink::testing::temp_dir();
  CliRun b = run_oakink("oak build --out lib --per-category 1 --categories mug,knife --no-progress", dir);
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(b.out.find("imported 2 objects"), std::string::npos) << b.out;
  CliRun objs = run_oakink("oak objects --repo lib --json", dir);
  ASSERT_EQ(objs.code, 0) << objs.err;
  json j = json::parse(objs.out);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["id"], "proc-mug-s0-0000");
  EXPECT_EQ(j[0]["category"], "mug");
  EXPECT_EQ(j[0]["top_class"], "maniptool");
  EXPECT_TRUE(j[0].contains("name"));
  CliRun cut = run_oakink("oak objects --repo lib --attribute \"cut sth\" --json", dir);
  ASSERT_EQ(cut.code, 0) << cut.err;
  json jc = json::parse(cut.out);
  ASSERT_EQ(jc.size(), 1u);
  EXPECT_EQ(jc[0]["category"], "knife");
  // The default repository is $OAKINK_REPO.
  CliRun env = run_oakink("oak objects --category knife --json", dir, "OAKINK_REPO=lib");
  ASSERT_EQ(env.code, 0) << env.err;
  EXPECT_EQ(json::parse(env.out).size(), 1u);
  CliRun cats = run_oakink("oak categories --json", dir);
  ASSERT_EQ(cats.code, 0) << cats.err;
  json jt = json::parse(cats.out);
  EXPECT_EQ(jt.size(), 34u);  // 33 of the paper + squeeze tube of the release
  for (const auto& c : jt) EXPECT_TRUE(c["top_class"] == "maniptool" || c["top_class"] == "functool");
  CliRun parts = run_oakink("oak parts proc-mug-s0-0000 --repo lib --json", dir);
  ASSERT_EQ(parts.code, 0) << parts.err;
  json jp = json::parse(parts.out);
  EXPECT_EQ(jp["parts"][1]["name"], "handle");
  EXPECT_EQ(jp["intents"][0]["intent"], "use");
  EXPECT_EQ(jp["intents"][0]["part"], "handle");
  CliRun sim = run_oakink("oak similar proc-knife-s0-0000 --repo lib --top 1 --json", dir);
  ASSERT_EQ(sim.code, 0) << sim.err;
  EXPECT_EQ(json::parse(sim.out)[0]["id"], "proc-mug-s0-0000");
  CliRun ex = run_oakink("oak export proc-mug-s0-0000 out/mug.ply --repo lib", dir);
  ASSERT_EQ(ex.code, 0) << ex.err;
  EXPECT_EQ(oakink::geom::read_ply(dir + "/out/mug.ply").labels.size(), 5500u);
  EXPECT_TRUE(fs::exists(dir + "/out/mug.json"));
  CliRun ren = run_oakink("oak render proc-knife-s0-0000 -o knife.png --size 128 --repo lib", dir);
  ASSERT_EQ(ren.code, 0) << ren.err;
  EXPECT_GT(fs::file_size(dir + "/knife.png"), 1000u);
  // Unknown ids and non-repositories: one sentence, exit code 1.
  CliRun missing = run_oakink("oak parts nothing --repo lib", dir);
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("unknown object id 'nothing'"), std::string::npos) << missing.err;
  CliRun norepo = run_oakink("oak objects --repo nowhere", dir);
  EXPECT_EQ(norepo.code, 1);
  EXPECT_NE(norepo.err.find("no oakink repository"), std::string::npos) << norepo.err;
  EXPECT_FALSE(fs::exists(dir + "/nowhere"));
}

TEST(OakCli, RefusedAdditionsExitNonZeroAndLeaveTheStoreByteForByte) {
  REQUIRE_OAKINK();
  std::string dir = oakink::testing::temp_dir();
  ASSERT_EQ(run_oakink("oak build --out lib --per-category 1 --categories box --no-progress", dir).code, 0);
  oakink::geom::Mesh m = repo_testing::labelled_box();
  fs::create_directories(dir + "/in");
  fs::create_directories(dir + "/batch");
  oakink::geom::write_ply(dir + "/in/thing.ply", m);
  const auto before = snapshot(dir + "/lib");
  struct Case {
    std::string sidecar, needle;
  };
  const std::vector<Case> cases = {
      {R"({"category": "box", "parts": [{"name": "body", "phrases": ["teleport sth"]}, {"name": "lid", "phrases": ["cover sth"]}]})",
       "unknown attribute phrase 'teleport sth'"},
      {R"({"category": "box", "parts": [{"name": "body", "phrases": ["contain sth"], "vertices": [0, 1, 99]}]})", "names vertex 99"},
      {R"({"id": "proc-box-s0-0000", "category": "box", "parts": [{"name": "body", "phrases": ["contain sth"]}, {"name": "lid", "phrases": ["cover sth"]}]})",
       "already exists"},
      {R"({"category": "toaster", "parts": [{"name": "body", "phrases": ["contain sth"]}, {"name": "lid", "phrases": ["cover sth"]}]})",
       "unknown category 'toaster'"},
      {R"({"parts": [{"name": "body", "phrases": ["contain sth"]}]})", "names no \"category\""},
  };
  for (const auto& c : cases) {
    repo_testing::write_text(dir + "/in/thing.json", c.sidecar);
    CliRun r = run_oakink("oak add in/thing.ply --repo lib", dir);
    EXPECT_NE(r.code, 0) << c.sidecar;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_EQ(repo_testing::differences(before, snapshot(dir + "/lib")), "") << c.sidecar;
  }
  // A folder whose third mesh is broken: nothing of the first two lands.
  for (int i = 0; i < 3; ++i) {
    std::string stem = dir + "/batch/m" + std::to_string(i);
    oakink::geom::write_ply(stem + ".ply", m);
    repo_testing::write_text(stem + ".json", i < 2 ? R"({"category": "box", "parts": [{"name": "body", "phrases": ["contain sth"]}, {"name": "lid", "phrases": ["cover sth"]}]})"
                                                   : R"({"category": "box", "parts": [{"name": "body", "phrases": ["fly sth"]}, {"name": "lid", "phrases": ["cover sth"]}]})");
  }
  CliRun batch = run_oakink("oak add batch --repo lib --no-progress", dir);
  EXPECT_NE(batch.code, 0);
  EXPECT_NE(batch.err.find("file 3 of 3"), std::string::npos) << batch.err;
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir + "/lib")), "");
  // A good addition then goes through.
  fs::remove(dir + "/batch/m2.ply");
  fs::remove(dir + "/batch/m2.json");
  CliRun ok = run_oakink("oak add batch --repo lib --no-progress", dir);
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("imported 2 objects"), std::string::npos) << ok.out;
  // Building into a folder that is not a repository is refused and leaves it alone.
  repo_testing::write_text(dir + "/notes/todo.txt", "keep me");
  auto notes = snapshot(dir + "/notes");
  CliRun into = run_oakink("oak build --out notes --per-category 1 --categories box --no-progress", dir);
  EXPECT_EQ(into.code, 1);
  EXPECT_NE(into.err.find("not an oakink repository"), std::string::npos) << into.err;
  EXPECT_EQ(repo_testing::differences(notes, snapshot(dir + "/notes")), "");
  // A folder whose database is a directory: named as such (SQLite said "unable to open database file").
  fs::create_directories(dir + "/odd/oakink.sqlite");
  for (const char* cmd : {"oak build --out odd --per-category 1 --categories box --no-progress",
                          "ink synth --repo odd --category box --no-progress", "report --repo odd"}) {
    CliRun odd = run_oakink(cmd, dir);
    EXPECT_EQ(odd.code, 1) << cmd;
    EXPECT_NE(odd.err.find("is a directory, not a repository's database"), std::string::npos) << cmd << ": " << odd.err;
    EXPECT_EQ(std::count(odd.err.begin(), odd.err.end(), '\n'), 1) << odd.err;
  }
}

// `oak build` run again extends, as its help says: what is there is kept (not an "already
// exists" refusal), what is new is added, and a second identical run adds nothing.
TEST(OakCli, BuildRunTwiceExtendsTheRepository) {
  REQUIRE_OAKINK();
  const std::string dir = oakink::testing::temp_dir();
  ASSERT_EQ(run_oakink("oak build --out lib --per-category 1 --categories box --no-progress", dir).code, 0);
  auto before = snapshot(dir + "/lib");
  CliRun again = run_oakink("oak build --out lib --per-category 1 --categories box --no-progress --json", dir);
  ASSERT_EQ(again.code, 0) << again.err;
  const auto j = nlohmann::json::parse(again.out);
  EXPECT_EQ(j.at("added"), 0);
  EXPECT_EQ(j.at("already_present"), 1);
  EXPECT_EQ(repo_testing::differences(before, snapshot(dir + "/lib")), "");
  CliRun more = run_oakink("oak build --out lib --per-category 2 --categories box,mug --no-progress", dir);
  ASSERT_EQ(more.code, 0) << more.err;
  EXPECT_NE(more.out.find("imported 3 objects (box 1, mug 2); 1 already in the repository, kept"), std::string::npos)
      << more.out;
  const auto r = oakink::repo::Repository::open(dir + "/lib");
  EXPECT_EQ(r.count_objects(), 4u);
  EXPECT_TRUE(r.contains("proc-box-s0-0000") && r.contains("proc-box-s0-0001") && r.contains("proc-mug-s0-0001"));
}

TEST(OakCli, AnotherProcessReadsTheLastCommitWhileAWriterHoldsTheLock) {
  REQUIRE_OAKINK();
  std::string dir = oakink::testing::temp_dir();
  ASSERT_EQ(run_oakink("oak build --out lib --per-category 2 --categories box --no-progress", dir).code, 0);
  auto writer = oakink::repo::Repository::open(dir + "/lib", oakink::repo::OpenMode::ReadWrite);
  auto count_in_other_process = [&] {
    CliRun r = run_oakink("oak objects --repo lib --json", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? json::parse(r.out).size() : std::size_t(0);
  };
  {
    oakink::repo::Transaction t(writer);
    for (int i = 0; i < 3; ++i) t.add_object(oakink::oak::generate_object("box", 100 + std::uint64_t(i)));
    // The other process is not blocked by the open write and sees the committed state only.
    EXPECT_EQ(count_in_other_process(), 2u);
    t.commit();
  }
  EXPECT_EQ(count_in_other_process(), 5u);
}
