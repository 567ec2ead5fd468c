// Killed at random moments: `build-repo --quick`, `oak add`, `ink synth` and `tink run` are
// killed with SIGKILL at seeded random moments of their run. After each kill the repository
// must open, pass SQLite's integrity and foreign-key checks, hold whole rows (every object's
// mesh, every synthesised grasp's contact, every transfer's mapped contact), and the command
// run again must complete and give what an uninterrupted run gives (interaction by interaction,
// bit for bit, as `oakink shard compare`). $OAKINK_CRASH_KILLS sets the number of kills
// (default 10, in the suite); scripts/crash_test.sh runs it with 100.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>

#include "oakink/cluster/shard.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using oakink::testing::run_oakink;

namespace {

struct Command {
  std::string name;
  std::string before;  // the repository it starts from ("" = none)
  std::string args;    // with {R} for the repository
  std::string reference;
  double seconds = 0;  // an uninterrupted run
};

std::string with_repo(std::string args, const std::string& repo) {
  for (std::size_t p; (p = args.find("{R}")) != std::string::npos;) args.replace(p, 3, repo);
  return args;
}

void copy_repo(const std::string& from, const std::string& to) {
  fs::remove_all(to);
  if (from.empty()) return;
  fs::copy(from, to, fs::copy_options::recursive);
}

// Runs the command and kills it after `after_s` seconds (or lets it end before).
void run_and_kill(const std::string& args, double after_s, const std::string& dir) {
  const std::string cmd = "(" + oakink::testing::oakink_exe() + " " + args + " > " + dir + "/killed.out 2>&1 & pid=$!; " +
                          "sleep " + std::to_string(after_s) + "; kill -9 $pid 2>/dev/null; wait $pid) 2>/dev/null";
  (void)std::system(cmd.c_str());
}

std::vector<std::string> whole_rows(const oakink::repo::Repository& r) {
  std::vector<std::string> out = r.check_integrity();
  for (const oakink::oak::Object& o : r.find_objects()) {
    try {
      (void)r.load_object(o.id);
    } catch (const std::exception& e) {
      out.push_back("object '" + o.id + "' does not load: " + e.what());
    }
  }
  for (const auto& x : r.find_interactions()) {
    if (x.provenance.kind == oakink::ink::ProvenanceKind::Transferred && !r.find_mapped_contact(x.id))
      out.push_back("transfer '" + x.id + "' without its mapped contact");
    if (x.provenance.kind == oakink::ink::ProvenanceKind::Synthesised && !r.find_contact(x.id))
      out.push_back("synthesised grasp '" + x.id + "' without its contact");
  }
  return out;
}

// Every object of the repository as a mesh + sidecar in `dir` (m0.ply, m1.ply, ...), as a user
// would bring them to `oak add`.
void export_objects(const std::string& repo, const std::string& dir) {
  fs::create_directories(dir);
  const auto r = oakink::repo::Repository::open(repo);
  int i = 0;
  for (const auto& o : r.find_objects())
    ASSERT_EQ(run_oakink("oak export --repo " + repo + " " + o.id + " " + dir + "/m" + std::to_string(i++) + ".ply").code, 0);
}

std::vector<std::string> object_ids(const oakink::repo::Repository& r) {
  std::vector<std::string> ids;
  for (const auto& o : r.find_objects()) ids.push_back(o.id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace

TEST(CrashTest, KilledCommandsLeaveAWholeRepositoryAndRerunToTheSameResult) {
  const int kills = std::getenv("OAKINK_CRASH_KILLS") ? std::atoi(std::getenv("OAKINK_CRASH_KILLS")) : 10;
  const std::uint64_t seed = std::getenv("OAKINK_CRASH_SEED") ? std::strtoull(std::getenv("OAKINK_CRASH_SEED"), nullptr, 10) : 1;
  const std::string t = oakink::testing::temp_dir();
  // The starting points: objects only; objects, grasps and a trained model; meshes to add.
  const std::string oak = t + "/start-oak", trained = t + "/start-trained", meshes = t + "/meshes", empty = t + "/start-empty";
  ASSERT_EQ(run_oakink("build-repo --quick --categories mug --no-progress --until oak --repo " + oak).code, 0);
  copy_repo(oak, trained);
  ASSERT_EQ(run_oakink("ink synth --repo " + trained + " --category mug --no-progress").code, 0);
  ASSERT_EQ(run_oakink("tink train --repo " + trained + " --category mug").code, 0);
  ASSERT_NO_FATAL_FAILURE(export_objects(oak, meshes));
  oakink::repo::Repository::open(empty, oakink::repo::OpenMode::Create);
  std::vector<Command> commands = {
      {"build-repo --quick", "", "build-repo --quick --categories mug --no-progress --repo {R}"},
      {"oak add", empty, "oak add " + meshes + " --repo {R} --no-progress"},
      {"ink synth", oak, "ink synth --repo {R} --category mug --no-progress"},
      {"tink run", trained, "tink run --repo {R} --category mug --json"},
  };
  for (Command& c : commands) {  // uninterrupted runs: the reference and its duration
    c.reference = t + "/ref-" + std::to_string(&c - commands.data());
    copy_repo(c.before, c.reference);
    const auto t0 = std::chrono::steady_clock::now();
    const auto run = run_oakink(with_repo(c.args, c.reference));
    ASSERT_EQ(run.code, 0) << c.name << ": " << run.err;
    c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> when(0.02, 0.98);
  const std::string work = t + "/work";
  for (int k = 0; k < kills; ++k) {
    const Command& c = commands[std::size_t(k) % commands.size()];
    const double after = when(rng) * c.seconds;
    copy_repo(c.before, work);
    run_and_kill(with_repo(c.args, work), after, t);
    const std::string what = c.name + " killed after " + std::to_string(after) + " s of " + std::to_string(c.seconds);
    if (fs::exists(work + "/" + oakink::repo::kDatabaseFile)) {
      const auto r = oakink::repo::Repository::open(work);
      const std::vector<std::string> problems = whole_rows(r);
      EXPECT_TRUE(problems.empty()) << what << ": " << problems.front();
    }
    const auto again = run_oakink(with_repo(c.args, work));
    // `oak add` is all or nothing and not a resumable job: killed after its commit, everything
    // is in already, and the rerun refuses the ids it finds (the comparisons below then hold).
    const bool added_before_the_kill = c.name == "oak add" && again.code == 1 &&
                                       again.err.find("already exists in repository") != std::string::npos;
    if (!added_before_the_kill) ASSERT_EQ(again.code, 0) << what << ", then run again: " << again.err;
    const auto a = oakink::repo::Repository::open(work), b = oakink::repo::Repository::open(c.reference);
    EXPECT_TRUE(whole_rows(a).empty()) << what << ", after the rerun";
    EXPECT_EQ(object_ids(a), object_ids(b)) << what;
    const std::vector<std::string> diff = oakink::cluster::compare_repositories(a, b);
    EXPECT_TRUE(diff.empty()) << what << ": " << (diff.empty() ? "" : diff.front());
  }
}

// Two writers at once: two `ink synth` on different categories of one repository. Each
// either finishes, or waits for the other's write lock and, after the store's busy timeout,
// refuses in one sentence that says the repository is locked; run again, it finishes. Either
// way every row of both is there, as when they ran one after the other.
TEST(CrashTest, TwoWritersAtOnceBothEndWithEveryRow) {
  const std::string t = oakink::testing::temp_dir();
  const std::string r = t + "/r", alone = t + "/alone";
  ASSERT_EQ(run_oakink("build-repo --quick --no-progress --until oak --repo " + r).code, 0);  // mug and knife
  copy_repo(r, alone);
  ASSERT_EQ(run_oakink("ink synth --repo " + alone + " --category mug --no-progress").code, 0);
  ASSERT_EQ(run_oakink("ink synth --repo " + alone + " --category knife --no-progress").code, 0);
  const std::string exe = oakink::testing::oakink_exe();
  const std::string cmd = "(" + exe + " ink synth --repo " + r + " --category mug --no-progress > " + t + "/mug.out 2> " + t +
                          "/mug.err & a=$!; " + exe + " ink synth --repo " + r + " --category knife --no-progress > " + t +
                          "/knife.out 2> " + t + "/knife.err & b=$!; wait $a; echo $? > " + t + "/mug.code; wait $b; echo $? > " +
                          t + "/knife.code)";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  int refused = 0;
  for (const std::string category : {"mug", "knife"}) {
    const std::string code = oakink::testing::read_text(t + "/" + category + ".code");
    if (code == "0\n") continue;
    const std::string err = oakink::testing::read_text(t + "/" + category + ".err");
    EXPECT_EQ(code, "1\n") << err;
    EXPECT_NE(err.find("locked by another writer"), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    ++refused;
    const auto again = run_oakink("ink synth --repo " + r + " --category " + category + " --no-progress");
    EXPECT_EQ(again.code, 0) << again.err;
  }
  EXPECT_LE(refused, 1);  // the first to take the lock finishes
  const auto both = oakink::repo::Repository::open(r), one_by_one = oakink::repo::Repository::open(alone);
  EXPECT_TRUE(whole_rows(both).empty());
  const std::vector<std::string> diff = oakink::cluster::compare_repositories(both, one_by_one);
  EXPECT_TRUE(diff.empty()) << (diff.empty() ? "" : diff.front());
  EXPECT_GT(both.count_interactions(), 0u);
}

// A write that the file system refuses (here a file-size limit, as a full disk would) is one
// sentence, and the repository is left as it was: the same objects, no stray mesh file, whole.
TEST(CrashTest, AWriteTheDiskRefusesLeavesTheRepositoryAsItWas) {
  const std::string t = oakink::testing::temp_dir();
  const std::string src = t + "/src", r = t + "/r", meshes = t + "/meshes";
  ASSERT_EQ(run_oakink("build-repo --quick --categories mug --no-progress --until oak --repo " + src).code, 0);
  ASSERT_NO_FATAL_FAILURE(export_objects(src, meshes));
  oakink::repo::Repository::open(r, oakink::repo::OpenMode::Create);
  const std::size_t files_before = std::distance(fs::directory_iterator(r + "/meshes"), fs::directory_iterator());
  // ulimit -f: files may not grow past 64 KiB; with SIGXFSZ ignored a write past it fails with
  // EFBIG instead of killing the process (each mesh here is about 300 KB).
  const std::string cmd = "(trap '' XFSZ; ulimit -f 64; " + oakink::testing::oakink_exe() + " oak add " + meshes + " --repo " +
                          r + " --no-progress > " + t + "/out.txt 2> " + t + "/err.txt; echo $? > " + t + "/code.txt)";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string err = oakink::testing::read_text(t + "/err.txt");
  EXPECT_EQ(oakink::testing::read_text(t + "/code.txt"), "1\n") << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  const auto after = oakink::repo::Repository::open(r);
  EXPECT_EQ(after.count_objects(), 0u);
  EXPECT_TRUE(after.check_integrity().empty());
  EXPECT_EQ(std::size_t(std::distance(fs::directory_iterator(r + "/meshes"), fs::directory_iterator())), files_before);

  // The same limit where SQLite itself writes (ink synth adds rows, no files): the write-ahead
  // log cannot grow, and the refusal says so in words, not "disk I/O error" alone.
  const std::string synth = "(trap '' XFSZ; ulimit -f 64; " + oakink::testing::oakink_exe() + " ink synth --repo " + src +
                            " --category mug --no-progress > " + t + "/out2.txt 2> " + t + "/err2.txt; echo $? > " + t +
                            "/code2.txt)";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  const std::string err2 = oakink::testing::read_text(t + "/err2.txt");
  EXPECT_EQ(oakink::testing::read_text(t + "/code2.txt"), "1\n") << err2;
  EXPECT_EQ(std::count(err2.begin(), err2.end(), '\n'), 1) << err2;
  EXPECT_NE(err2.find("full disk"), std::string::npos) << err2;
  const auto src_after = oakink::repo::Repository::open(src);
  EXPECT_EQ(src_after.count_interactions(), 0u);
  EXPECT_TRUE(src_after.check_integrity().empty());
}
