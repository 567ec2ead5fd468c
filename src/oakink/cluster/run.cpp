// One shard of a plan: its inputs copied from the main repository (read-only) into the shard's
// own repository, then the pipeline's calls for its units.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "oakink/cluster/shard.hpp"
#include "oakink/cluster/shard_detail.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/pipeline/tink_batch.hpp"
#include "oakink/repo/copy.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cluster {

std::string merged_key(const std::string& plan_id, int index) {
  return "shard.merged." + plan_id + "." + std::to_string(index);
}

std::string ShardRunReport::summary() const {
  char b[256];
  std::snprintf(b, sizeof b, "%d of %d units done; %d objects and %d interactions copied in, %d interactions written; %.1f s",
                units_done, units, objects_copied, interactions_copied, interactions_written, seconds);
  return b;
}

void add_counts(json& total, const json& more) {
  for (const auto& [k, v] : more.items())
    if (v.is_number()) total[k] = total.value(k, 0.0) + v.get<double>();
}

namespace {

using Clock = std::chrono::steady_clock;

// Checks that the main repository is the plan's and still in the state it was planned on.
void check_main(repo::Repository& main, const ShardPlan& plan) {
  const auto id = main.info(kRepositoryIdKey);
  if (!id || *id != plan.repo_id)
    throw ConsistencyError("the plan " + plan.id + " was made for repository " + plan.repo_id + ", not for " +
                           main.root() + " (" + (id ? *id : std::string("no identity")) + ")");
  if (main.schema_version() != plan.schema_version)
    throw ConsistencyError("the repository " + main.root() + " has schema " + std::to_string(main.schema_version()) +
                           ", the plan " + plan.id + " was made at schema " + std::to_string(plan.schema_version));
  const std::string now = stage_inputs_fingerprint(main, plan.stage, plan.units);
  if (now != plan.inputs)
    throw ConsistencyError("the repository " + main.root() + " changed since plan " + plan.id +
                           " was made (what stage " + plan.stage + " reads differs: " + now + " vs " + plan.inputs +
                           "); make a new plan with `oakink shard plan`");
}

// Opens (or creates) the shard repository and checks it is this shard's.
repo::Repository open_shard(const ShardPlan& plan, int index, const std::string& dir) {
  repo::Repository shard = repo::Repository::open(dir, repo::OpenMode::Create);
  if (const auto rec = shard.info(kShardPlanKey)) {
    const json j = json::parse(*rec, nullptr, false);
    const std::string have = j.is_object() ? j.value("id", std::string()) : std::string();
    const int have_index = std::stoi(shard.info(kShardIndexKey).value_or("-1"));
    if (have != plan.id || have_index != index)
      throw ConsistencyError(dir + " holds shard " + std::to_string(have_index) + " of plan " + have +
                             ", not shard " + std::to_string(index) + " of plan " + plan.id +
                             "; give each shard its own folder");
    return shard;
  }
  if (shard.count_objects() > 0 || shard.count_interactions() > 0)
    throw ConsistencyError(dir + " is a repository, not a shard folder; a shard runs into an empty folder");
  repo::Transaction tx(shard);
  tx.set_info(kShardPlanKey, to_json(plan).dump());
  tx.set_info(kShardIndexKey, std::to_string(index));
  tx.commit();
  return shard;
}

struct Inputs {
  std::set<std::string> objects, interactions, categories_with_models, codes_of;
};

void copy_inputs(repo::Repository& main, repo::Repository& shard, const Inputs& in, ShardRunReport& report) {
  repo::Transaction tx(shard);
  for (const std::string& id : in.objects) report.objects_copied += repo::copy_object(main, shard, tx, id) ? 1 : 0;
  for (const std::string& id : in.interactions)
    report.interactions_copied += repo::copy_interaction(main, shard, tx, id).added ? 1 : 0;
  for (const std::string& cat : in.categories_with_models)
    if (const auto v = main.info("tink.model." + cat); v && !shard.info("tink.model." + cat))
      tx.set_info("tink.model." + cat, *v);
  for (const std::string& id : in.codes_of)
    if (const auto v = main.info("tink.code." + id); v && !shard.info("tink.code." + id)) tx.set_info("tink.code." + id, *v);
  tx.commit();
  // The category models the transfers read (copied, not linked: the shard is self-contained).
  for (const std::string& cat : in.categories_with_models) {
    const std::string from = pipeline::category_model_path(main, cat), to = pipeline::category_model_path(shard, cat);
    if (fs::exists(to)) continue;
    if (!fs::exists(from)) throw ConsistencyError("category " + cat + " has no shape model in " + main.root());
    fs::create_directories(fs::path(to).parent_path());
    fs::copy_file(from, to + ".tmp", fs::copy_options::overwrite_existing);
    fs::rename(to + ".tmp", to);
  }
}

std::vector<std::string> strings(const json& a) { return a.get<std::vector<std::string>>(); }

}  // namespace

ShardRunReport run_shard(const ShardPlan& plan, int index, const std::string& out_dir, const ShardRunOptions& options) {
  const auto t0 = Clock::now();
  if (index < 0 || index >= plan.shards)
    throw InvalidInputError("shard " + std::to_string(index) + " of a plan with " + std::to_string(plan.shards) +
                            " shards (0.." + std::to_string(plan.shards - 1) + ")");
  require(options.threads >= 1, "shard run: threads must be at least 1");
  repo::Repository main = repo::Repository::open(plan.repo_dir, repo::OpenMode::ReadOnly);
  check_main(main, plan);
  repo::Repository shard = open_shard(plan, index, out_dir);
  const std::vector<const ShardUnit*> units = plan.units_of(index);
  ShardRunReport report;
  report.units = int(units.size());
  if (const auto done = shard.info(kShardFinishedKey)) {
    report.units_done = report.units;
    report.counts = json::parse(*done).value("counts", json::object());
    report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return report;
  }
  pipeline::BuildOptions o = plan.options;
  o.threads = options.threads;
  o.progress = options.progress;
  const std::size_t before = shard.count_interactions();

  // What the units read.
  Inputs in;
  for (const ShardUnit* u : units) {
    const json& w = u->work;
    if (plan.stage == "ink") in.objects.insert(w.at("object").get<std::string>());
    if (plan.stage == "tink-train") {
      repo::ObjectQuery q;
      q.category = w.at("category").get<std::string>();
      for (const oak::Object& x : main.find_objects(q)) in.objects.insert(x.id);
    }
    if (plan.stage == "tink") {
      for (const char* k : {"source_object", "target_object"}) {
        in.objects.insert(w.at(k).get<std::string>());
        in.codes_of.insert(w.at(k).get<std::string>());
      }
      for (const std::string& id : strings(w.at("sources"))) in.interactions.insert(id);
      in.categories_with_models.insert(w.at("category").get<std::string>());
    }
    if (plan.stage == "metrics") {
      in.objects.insert(w.at("object").get<std::string>());
      for (const std::string& id : strings(w.at("interactions"))) in.interactions.insert(id);
    }
  }
  copy_inputs(main, shard, in, report);
  auto unit_done = [&](const std::string& key) {
    ++report.units_done;
    if (options.after_unit) options.after_unit(key);
  };

  if (plan.stage == "ink") {
    std::map<std::string, const ShardUnit*> by_key;
    for (const ShardUnit* u : units) by_key[u->key] = u;
    for (const pipeline::SynthBatchOptions& call : pipeline::ink_stage_calls(o, main)) {
      const std::string key = unit_key_ink(call.object_ids.at(0), call.intents.at(0));
      if (!by_key.count(key)) continue;
      const pipeline::SynthBatchReport r = pipeline::synthesise_into(shard, call);
      add_counts(report.counts, {{"grasps_stored", r.stored},
                                 {"grasps_succeeded", r.succeeded},
                                 {"grasps_failed", r.failed},
                                 {"handover_pairs_added", r.handover_pairs},
                                 {"grasps_already_stored", r.skipped_existing}});
      unit_done(key);
    }
  } else if (plan.stage == "tink-train") {
    for (const ShardUnit* u : units) {
      const std::string cat = u->work.at("category").get<std::string>();
      if (!fs::exists(pipeline::category_model_path(main, cat))) {
        const pipeline::TrainCategoryReport r = pipeline::train_category(shard, pipeline::train_stage_options(o, cat));
        if (r.train.steps_done < o.deepsdf_steps && !r.already_trained)
          throw ConsistencyError("the training of " + cat + " stopped at step " + std::to_string(r.train.steps_done) +
                                 "; run the shard again to resume it");
        add_counts(report.counts, {{"models_trained", r.already_trained ? 0 : 1}, {"train_seconds", r.seconds}});
      }
      unit_done(u->key);
    }
  } else if (plan.stage == "tink") {
    // One run per category over this shard's (source object, target object) pairs: the pairs
    // run in parallel on the worker threads, each exactly as in the single-machine run.
    std::map<std::string, std::vector<const ShardUnit*>> by_category;
    for (const ShardUnit* u : units) by_category[u->work.at("category").get<std::string>()].push_back(u);
    for (const auto& [cat, list] : by_category) {
      pipeline::TinkRunOptions r = pipeline::tink_stage_options(o, main, cat);
      std::set<std::string> sources, targets;
      for (const ShardUnit* u : list) {
        for (const std::string& id : strings(u->work.at("sources"))) sources.insert(id);
        targets.insert(u->work.at("target_object").get<std::string>());
        r.object_pairs.emplace_back(u->work.at("source_object").get<std::string>(),
                                    u->work.at("target_object").get<std::string>());
      }
      r.sources.assign(sources.begin(), sources.end());
      r.targets.assign(targets.begin(), targets.end());
      const pipeline::TinkRunReport rr = pipeline::run_tink(shard, r);
      if (rr.stopped) throw ConsistencyError("the Tink run of " + cat + " stopped before its end");
      add_counts(report.counts, {{"pairs_transferred", rr.pairs_done},
                                 {"pairs_already_stored", rr.pairs_skipped},
                                 {"pairs_failed", rr.pairs_failed},
                                 {"transfer_seconds", rr.seconds},
                                 {"passed_filter", rr.passed_filter},
                                 {"failed_filter", rr.failed_filter}});
      for (const ShardUnit* u : list) unit_done(u->key);
    }
  } else {
    pipeline::MetricsBatchOptions m = pipeline::quality_stage_options(o);
    Progress progress("metrics shard " + std::to_string(index), units.size(), options.progress && !units.empty());
    for (const ShardUnit* u : units) {
      m.ids = strings(u->work.at("interactions"));
      m.progress = false;
      const pipeline::MetricsBatchReport r = pipeline::compute_metrics(shard, m);
      add_counts(report.counts, {{"metrics_computed", r.computed}, {"metrics_present", r.skipped}});
      progress.advance(1, u->key);
      unit_done(u->key);
    }
    progress.finish();
  }
  report.interactions_written = int(shard.count_interactions() - before);
  report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  shard.set_info(kShardFinishedKey, json{{"counts", report.counts},
                                         {"units", report.units},
                                         {"seconds", report.seconds},
                                         {"finished_at", repo::utc_now()}}
                                        .dump());
  return report;
}

ShardState shard_state(const std::string& dir) {
  ShardState s;
  s.dir = dir;
  s.state = "absent";
  if (!fs::exists(fs::path(dir) / repo::kDatabaseFile)) return s;
  try {
    const repo::Repository r = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
    const auto plan = r.info(kShardPlanKey);
    if (!plan) return s;
    s.plan_id = json::parse(*plan).value("id", std::string());
    s.index = std::stoi(r.info(kShardIndexKey).value_or("-1"));
    if (const auto done = r.info(kShardFinishedKey)) {
      s.state = "finished";
      s.counts = json::parse(*done);
    } else {
      s.state = "unfinished";
    }
  } catch (const std::exception&) {
    s.state = "unfinished";  // being created or written right now
  }
  return s;
}

}  // namespace oakink::cluster
