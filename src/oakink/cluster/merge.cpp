// The merge of finished shards into the main repository, and the comparison of two
// repositories' interactions (what a merged build is checked against).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "oakink/cluster/shard.hpp"
#include "oakink/cluster/shard_detail.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/pipeline/build_repo.hpp"
#include "oakink/pipeline/tink_batch.hpp"
#include "oakink/repo/copy.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cluster {

std::string MergeReport::summary() const {
  char b[320];
  std::snprintf(b, sizeof b,
                "%d shards: %d merged, %d merged earlier; %d interactions added, %d completed, %d handover pairs, "
                "%d models, %d latent codes and model records; %.1f s",
                shards, shards_merged, shards_already_merged, interactions_added, interactions_completed,
                handover_pairs_added, models_added, infos_added, seconds);
  std::string s = b;
  for (const auto& st : build_stages_recorded) s += "; build stage " + st + " recorded";
  return s;
}

namespace {

struct Loaded {
  std::string dir;
  repo::Repository repo;
  ShardPlan plan;
  int index = -1;
  json finished;
  bool already = false;
};

// `inputs`: the fingerprints of the plans checked so far (the shards of one plan share theirs;
// computing it reads every interaction the plan names).
Loaded load_shard(repo::Repository& main, const std::string& main_id, const std::string& dir,
                  std::map<std::string, std::string>& inputs) {
  if (!fs::exists(fs::path(dir) / repo::kDatabaseFile))
    throw ConsistencyError(dir + " is not a shard folder (no " + repo::kDatabaseFile + "; `oakink shard run` writes one)");
  repo::Repository r = repo::Repository::open(dir, repo::OpenMode::ReadOnly);
  const auto plan_rec = r.info(kShardPlanKey);
  if (!plan_rec) throw ConsistencyError(dir + " is a repository, not a shard (it records no plan)");
  const json pj = json::parse(*plan_rec, nullptr, false);
  if (pj.is_discarded()) throw ConsistencyError(dir + ": the shard's plan record is not JSON");
  ShardPlan plan;
  try {
    plan = plan_from_json(pj);
  } catch (const Error&) {
    rethrow_in(dir);
  }
  const int index = std::stoi(r.info(kShardIndexKey).value_or("-1"));
  const auto fin = r.info(kShardFinishedKey);
  if (!fin)
    throw ConsistencyError(dir + " holds shard " + std::to_string(index) + " of plan " + plan.id +
                           ", not finished; run `oakink shard run --shard " + std::to_string(index) + " --out " + dir +
                           "` with that plan again (it resumes)");
  if (plan.repo_id != main_id)
    throw ConsistencyError(dir + " is a shard of repository " + plan.repo_id + " (" + plan.repo_dir + "), not of " +
                           main.root() + " (" + main_id + ")");
  if (plan.schema_version != main.schema_version())
    throw ConsistencyError(dir + " was planned at schema " + std::to_string(plan.schema_version) + ", " + main.root() +
                           " has schema " + std::to_string(main.schema_version()));
  auto known = inputs.find(plan.id);
  if (known == inputs.end()) known = inputs.emplace(plan.id, stage_inputs_fingerprint(main, plan.stage, plan.units)).first;
  if (known->second != plan.inputs)
    throw ConsistencyError(dir + " is a shard of plan " + plan.id + ", made on another state of " + main.root() +
                           " (what stage " + plan.stage + " reads has changed since); plan and run the stage again");
  Loaded l{dir, std::move(r), std::move(plan), index, json::parse(*fin), false};
  l.already = main.info(merged_key(l.plan.id, l.index)).has_value();
  return l;
}

}  // namespace

MergeReport merge_shards(const std::string& repo_dir, const std::vector<std::string>& shard_dirs) {
  const auto t0 = std::chrono::steady_clock::now();
  require(!shard_dirs.empty(), "shard merge: no shard folders given");
  repo::Repository main = repo::Repository::open(repo_dir, repo::OpenMode::ReadWrite);
  const pipeline::BuildLock lock(main.root());
  const auto main_id = main.info(kRepositoryIdKey);
  if (!main_id)
    throw ConsistencyError(main.root() + " has no identity (" + kRepositoryIdKey + "): no plan was made on it");

  // Every shard is checked before anything is written.
  std::vector<Loaded> shards;
  std::map<std::string, std::string> plan_of_stage;
  std::set<std::pair<std::string, int>> seen;
  std::map<std::string, std::string> inputs;
  MergeReport report;
  for (const std::string& dir : shard_dirs) {
    Loaded l = load_shard(main, *main_id, dir, inputs);
    auto [it, fresh] = plan_of_stage.emplace(l.plan.stage, l.plan.id);
    if (!fresh && it->second != l.plan.id)
      throw ConsistencyError("the shards given belong to two plans of stage " + l.plan.stage + " (" + it->second +
                             " and " + l.plan.id + " in " + dir + "); merge the shards of one plan");
    ++report.shards;
    if (!seen.insert({l.plan.id, l.index}).second || l.already) {
      ++report.shards_already_merged;
      continue;
    }
    shards.push_back(std::move(l));
  }

  // One transaction for all of them; model files are renamed into place after it commits.
  std::vector<std::pair<std::string, std::string>> moves;  // temporary -> final
  try {
    repo::Transaction tx(main);
    for (Loaded& l : shards) {
      std::set<std::string> objects;
      for (const ink::Interaction& x : l.repo.find_interactions()) {
        const repo::CopyResult r = repo::copy_interaction(l.repo, main, tx, x.id);
        report.interactions_added += r.added ? 1 : 0;
        report.interactions_completed += r.completed ? 1 : 0;
        objects.insert(x.object_id);
      }
      for (const std::string& id : objects) report.handover_pairs_added += repo::copy_handover_pairs(l.repo, main, tx, id);
      for (const char* prefix : {"tink.code.", "tink.model."})
        for (const auto& [k, v] : l.repo.info_with_prefix(prefix))
          if (!main.info(k)) {
            tx.set_info(k, v);
            ++report.infos_added;
          }
      const fs::path models = fs::path(l.dir) / "models";
      if (fs::is_directory(models))
        for (const auto& e : fs::directory_iterator(models)) {
          if (e.path().extension() != ".deepsdf") continue;
          const fs::path final_path = fs::path(main.root()) / "models" / e.path().filename();
          if (fs::exists(final_path)) continue;
          fs::create_directories(final_path.parent_path());
          const std::string tmp = final_path.string() + ".merge-tmp";
          fs::copy_file(e.path(), tmp, fs::copy_options::overwrite_existing);
          moves.emplace_back(tmp, final_path.string());
        }
      tx.set_info(merged_key(l.plan.id, l.index),
                  json{{"dir", fs::absolute(l.dir).string()}, {"counts", l.finished}, {"merged_at", repo::utc_now()}}.dump());
      ++report.shards_merged;
    }
    tx.commit();
  } catch (...) {
    std::error_code ec;
    for (const auto& [tmp, final_path] : moves) fs::remove(tmp, ec);
    throw;
  }
  for (const auto& [tmp, final_path] : moves) {
    fs::rename(tmp, final_path);
    ++report.models_added;
  }

  // Plans complete now: their build stage is recorded (the counts summed over the shards).
  std::map<std::string, const ShardPlan*> plans;
  for (const Loaded& l : shards) plans.emplace(l.plan.id, &l.plan);
  for (const auto& [id, plan] : plans) {
    const auto merged = main.info_with_prefix("shard.merged." + id + ".");
    if (int(merged.size()) < plan->shards) continue;
    report.stages_completed.push_back(plan->stage);
    const std::string stage = build_stage_of(plan->stage);
    if (stage.empty()) continue;
    json counts = json::object();
    double seconds = 0;
    for (const auto& [k, v] : merged) {
      const json rec = json::parse(v);
      seconds += rec.at("counts").value("seconds", 0.0);
      add_counts(counts, rec.at("counts").value("counts", json::object()));
    }
    if (stage == "quality") {
      pipeline::MetricsBatchReport m;
      m.computed = int(counts.value("metrics_computed", 0.0));
      m.skipped = int(counts.value("metrics_present", 0.0));
      counts = pipeline::quality_stage_counts(main, m);
    }
    counts["shards"] = plan->shards;
    counts["plan"] = plan->id;
    pipeline::record_stage(main, plan->options, stage, counts, seconds);
    report.build_stages_recorded.push_back(stage);
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

// ------------------------------------------------------------------ comparison

std::vector<std::string> compare_repositories(const repo::Repository& a, const repo::Repository& b, std::size_t max_lines) {
  std::vector<std::string> out;
  auto note = [&](const std::string& s) {
    if (out.size() < max_lines) out.push_back(s);
  };
  std::map<std::string, ink::Interaction> xa, xb;
  for (ink::Interaction& x : a.find_interactions()) xa.emplace(x.id, std::move(x));
  for (ink::Interaction& x : b.find_interactions()) xb.emplace(x.id, std::move(x));
  for (const auto& [id, x] : xa)
    if (!xb.count(id)) note("only in " + a.root() + ": " + id);
  for (const auto& [id, x] : xb)
    if (!xa.count(id)) note("only in " + b.root() + ": " + id);
  auto values = [](const std::optional<ink::QualityMetrics>& q) {
    return q ? q->values : std::vector<ink::Metric>{};
  };
  for (const auto& [id, x] : xa) {
    const auto it = xb.find(id);
    if (it == xb.end()) continue;
    const ink::Interaction& y = it->second;
    if (x.object_id != y.object_id || x.intent != y.intent) note(id + ": object or intent differ");
    if (!(x.hand == y.hand)) note(id + ": hand parameters differ");
    if (x.object_pose != y.object_pose) note(id + ": object poses differ");
    if (x.provenance.kind != y.provenance.kind || x.provenance.source_interaction != y.provenance.source_interaction)
      note(id + ": provenance differs");
    if (values(x.quality) != values(y.quality)) note(id + ": metrics differ");
    if (x.review.status != y.review.status || x.review.comment != y.review.comment) note(id + ": reviews differ");
  }
  auto pairs = [](const repo::Repository& r) {
    std::set<std::pair<std::string, std::string>> s;
    for (const ink::HandoverPair& p : r.handover_pairs()) s.emplace(p.giver, p.receiver);
    return s;
  };
  if (pairs(a) != pairs(b)) note("the handover pairs differ");
  return out;
}

}  // namespace oakink::cluster
