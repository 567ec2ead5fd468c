// The repository at OakInk scale (issue 19, section 3): a repository of N interactions
// (default 50,000, generated here on the procedural library's objects: synthetic hands with
// metrics, one in 50 synthesised as in OakInk, the rest transferred), then
//   - insertion rate,
//   - query times by object, category, intent and provenance beside a full read (the ratio
//     shows the index at work),
//   - a metrics-stage plan over the interactions without metrics and the merge time per
//     shard (each shard written as `oakink shard run` would, with stand-in metrics),
//   - the report's time.
// Usage: bench_scale [--interactions N] [--per-category K] [--shards S] [--unmeasured M]
//                    [--dir D] [--no-report]
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "bench_args.hpp"
#include "oakink/cluster/shard.hpp"
#include "oakink/cluster/shard_detail.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/pipeline/build_repo.hpp"
#include "oakink/pipeline/report.hpp"
#include "oakink/repo/copy.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using namespace oakink;
using bench::Clock;
using bench::since;

namespace {

ink::QualityMetrics stand_in_metrics(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  ink::QualityMetrics q;
  q.set("penetration_depth", 0.3 * u(rng), "cm");
  q.set("intersection_volume", 2 * u(rng), "cm3");
  q.set("sim_displacement", 3 * u(rng), "cm");
  q.set("in_contact", 1, "");
  q.set("min_distance", 0, "cm");
  q.set("sim_rotation", 10 * u(rng), "deg");
  q.computed_at = repo::utc_now();
  q.method = "bench_scale stand-in";
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  int n = 50000, per_category = 10, shards = 8, unmeasured = 8000;
  bool report = true;
  std::string dir = (fs::temp_directory_path() / "oakink-bench-scale").string();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--interactions") n = std::stoi(next());
    else if (a == "--per-category") per_category = std::stoi(next());
    else if (a == "--shards") shards = std::stoi(next());
    else if (a == "--unmeasured") unmeasured = std::stoi(next());
    else if (a == "--dir") dir = next();
    else if (a == "--no-report") report = false;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line at a time into a log
  fs::remove_all(dir);
  const std::string main_dir = dir + "/main";
  std::printf("bench_scale: %d interactions on %d objects per category of the library, %d of them without metrics "
              "(a metrics stage in %d shards)\n", n, per_category, unmeasured, shards);

  // Objects: every category with a generator.
  auto t0 = Clock::now();
  repo::Repository repo = repo::Repository::open(main_dir, repo::OpenMode::Create);
  pipeline::BuildOptions bo;
  bo.repo_dir = main_dir;
  bo.size = pipeline::BuildSize::Full;
  bo.objects_per_category = per_category;
  bo = pipeline::resolve_build_options(bo);
  {
    repo::ProceduralImport p;
    p.per_category = per_category;
    p.categories = bo.categories;
    p.progress = false;
    repo::import_procedural(repo, p);
  }
  repo.set_info(pipeline::kBuildOptionsKey, pipeline::build_options_json(bo).dump());
  const std::vector<oak::Object> objects = repo.find_objects();
  std::printf("objects: %zu in %zu categories, %.1f s\n", objects.size(), bo.categories.size(), since(t0));

  // Interactions.
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 0.2);
  const ink::Intent intents[] = {ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp, ink::Intent::HandOut};
  t0 = Clock::now();
  const int batch = 5000;
  for (int start = 0; start < n; start += batch) {
    repo::Transaction tx(repo);
    for (int k = start; k < std::min(n, start + batch); ++k) {
      ink::Interaction x;
      const oak::Object& o = objects[std::size_t(k) % objects.size()];
      x.id = "bench/" + std::to_string(k);
      x.object_id = o.id;
      x.intent = intents[k % 4];
      for (int j = 0; j < 48; ++j) x.hand.pose[j] = g(rng);
      x.hand.tsl = {0.05 * g(rng), 0.05 * g(rng), 0.1 + 0.05 * g(rng)};
      if (k % 50 == 0) {  // OakInk's proportion: about 1,000 source grasps to 49,000 transfers
        x.provenance.kind = ink::ProvenanceKind::Synthesised;
      } else {
        x.provenance.kind = ink::ProvenanceKind::Transferred;
        x.provenance.source_interaction = "bench/" + std::to_string(k - k % 50);
      }
      if (k < n - unmeasured) x.quality = stand_in_metrics(rng);
      tx.add_interaction(x);
    }
    tx.commit();
  }
  const double insert_s = since(t0);
  std::printf("insert: %d interactions in %.1f s (%.0f per s)\n", n, insert_s, n / insert_s);

  // Queries.
  auto timed = [&](const char* what, const repo::InteractionQuery& q) {
    const auto t = Clock::now();
    const std::size_t got = repo.find_interactions(q).size();
    const double ms = 1e3 * since(t);
    std::printf("  %-34s %7zu rows %9.1f ms\n", what, got, ms);
    return ms;
  };
  std::printf("queries:\n");
  const double all_ms = timed("all (a full read)", {});
  repo::InteractionQuery q;
  q.object_id = objects[3].id;
  const double obj_ms = timed("by object", q);
  q = {};
  q.category = "mug";
  const double cat_ms = timed("by category (mug)", q);
  q = {};
  q.intent = "use";
  q.limit = 100;
  timed("by intent (use), first 100", q);
  q = {};
  q.provenance = "synthesised";
  q.category = "mug";
  timed("synthesised mugs", q);
  t0 = Clock::now();
  for (int k = 0; k < 1000; ++k) (void)repo.find_interaction("bench/" + std::to_string(k * 37 % n));
  std::printf("  %-34s %7d rows %9.3f ms each\n", "by id", 1000, since(t0));
  std::printf("  full read / by object = %.0fx, full read / by category = %.1fx\n", all_ms / obj_ms, all_ms / cat_ms);

  // A metrics plan and its merge, shard by shard.
  t0 = Clock::now();
  const cluster::ShardPlan plan = cluster::make_plan(main_dir, "metrics", shards);
  std::printf("plan: %s; %.2f s\n", plan.summary().c_str(), since(t0));
  std::vector<std::string> dirs;
  t0 = Clock::now();
  for (int s = 0; s < shards; ++s) {
    const std::string sd = dir + "/shard-" + std::to_string(s);
    dirs.push_back(sd);
    repo::Repository shard = repo::Repository::open(sd, repo::OpenMode::Create);
    repo::Transaction tx(shard);
    tx.set_info(cluster::kShardPlanKey, cluster::to_json(plan).dump());
    tx.set_info(cluster::kShardIndexKey, std::to_string(s));
    for (const cluster::ShardUnit* u : plan.units_of(s)) {
      repo::copy_object(repo, shard, tx, u->work.at("object").get<std::string>());
      for (const auto& id : u->work.at("interactions")) {
        ink::Interaction x = repo.load_interaction(id.get<std::string>());
        x.quality = stand_in_metrics(rng);
        tx.add_interaction(x);
      }
    }
    tx.set_info(cluster::kShardFinishedKey, nlohmann::json{{"counts", nlohmann::json::object()}, {"seconds", 0}}.dump());
    tx.commit();
  }
  std::printf("shards written (stand-in metrics): %.1f s\n", since(t0));
  double merge_total = 0;
  for (int s = 0; s < shards; ++s) {
    t0 = Clock::now();
    const cluster::MergeReport m = cluster::merge_shards(main_dir, {dirs[std::size_t(s)]});
    const double sec = since(t0);
    merge_total += sec;
    std::printf("  merge shard %d: %d interactions completed, %.2f s\n", s, m.interactions_completed, sec);
  }
  std::printf("merge: %.2f s per shard (mean of %d), %.1f ms per interaction\n", merge_total / shards, shards,
              1e3 * merge_total / std::max(1, unmeasured));

  if (report) {
    t0 = Clock::now();
    pipeline::ReportOptions ro;
    const pipeline::ReportResult r = pipeline::write_report(repo, dir + "/report", ro);
    std::printf("report: %zu pictures, %.1f s\n", r.images.size(), since(t0));
  }
  return 0;
}
