// Shard plans: the units of a stage, their costs, their shards, and the fingerprints the run
// and the merge check.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "oakink/cluster/shard.hpp"
#include "oakink/cluster/shard_detail.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/md5.hpp"
#include "oakink/pipeline/tink_batch.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cluster {

const std::vector<std::string>& shard_stages() {
  static const std::vector<std::string> s{"ink", "tink-train", "tink", "metrics"};
  return s;
}

std::string build_stage_of(const std::string& stage) {
  if (stage == "ink") return "ink";
  if (stage == "tink") return "tink";
  if (stage == "metrics") return "quality";
  return "";
}

double ShardPlan::shard_cost(int shard) const {
  double c = 0;
  for (const ShardUnit& u : units)
    if (u.shard == shard) c += u.cost;
  return c;
}

std::vector<const ShardUnit*> ShardPlan::units_of(int shard) const {
  std::vector<const ShardUnit*> out;
  for (const ShardUnit& u : units)
    if (u.shard == shard) out.push_back(&u);
  return out;
}

std::string ShardPlan::summary() const {
  double lo = 0, hi = 0, total = 0;
  for (int i = 0; i < shards; ++i) {
    const double c = shard_cost(i);
    lo = i == 0 ? c : std::min(lo, c);
    hi = i == 0 ? c : std::max(hi, c);
    total += c;
  }
  char b[256];
  std::snprintf(b, sizeof b, "plan %s: stage %s, %zu units in %d shards (cost per shard %.0f to %.0f of %.0f)",
                id.c_str(), stage.c_str(), units.size(), shards, lo, hi, total);
  return b;
}

json to_json(const ShardPlan& p) {
  json units = json::array();
  for (const ShardUnit& u : p.units) units.push_back({{"key", u.key}, {"cost", u.cost}, {"shard", u.shard}, {"work", u.work}});
  return {{"format", kPlanFormat},
          {"id", p.id},
          {"stage", p.stage},
          {"shards", p.shards},
          {"repository", {{"dir", p.repo_dir}, {"id", p.repo_id}, {"inputs", p.inputs}, {"schema", p.schema_version}}},
          {"build_options", pipeline::build_options_json(p.options)},
          {"units", units},
          {"created_at", p.created_at}};
}

namespace {

// The id covers everything but itself and the creation time.
std::string plan_content_id(const ShardPlan& p) {
  json j = to_json(p);
  j.erase("id");
  j.erase("created_at");
  return md5_hex(j.dump()).substr(0, 16);
}

}  // namespace

ShardPlan plan_from_json(const json& j) {
  ShardPlan p;
  try {
    if (j.at("format").get<std::string>() != kPlanFormat)
      throw InvalidInputError("not a shard plan of this version (format '" + j.at("format").get<std::string>() +
                              "', expected '" + kPlanFormat + "')");
    p.id = j.at("id").get<std::string>();
    p.stage = j.at("stage").get<std::string>();
    p.shards = j.at("shards").get<int>();
    const json& r = j.at("repository");
    p.repo_dir = r.at("dir").get<std::string>();
    p.repo_id = r.at("id").get<std::string>();
    p.inputs = r.at("inputs").get<std::string>();
    p.schema_version = r.at("schema").get<int>();
    p.options = pipeline::build_options_from_json(j.at("build_options"));
    p.options.repo_dir = p.repo_dir;
    for (const json& u : j.at("units"))
      p.units.push_back({u.at("key").get<std::string>(), u.at("cost").get<double>(), u.at("shard").get<int>(), u.at("work")});
    p.created_at = j.value("created_at", std::string());
  } catch (const json::exception& e) {
    throw InvalidInputError(std::string("shard plan: ") + e.what());
  }
  if (std::find(shard_stages().begin(), shard_stages().end(), p.stage) == shard_stages().end())
    throw InvalidInputError("shard plan: unknown stage '" + p.stage + "'");
  if (p.shards < 1) throw InvalidInputError("shard plan: shards must be at least 1");
  for (const ShardUnit& u : p.units)
    if (u.shard < 0 || u.shard >= p.shards)
      throw InvalidInputError("shard plan: unit " + u.key + " is in shard " + std::to_string(u.shard) + " of " +
                              std::to_string(p.shards));
  if (plan_content_id(p) != p.id)
    throw ConsistencyError("shard plan " + p.id + " was changed after it was made (its content gives id " +
                           plan_content_id(p) + "); make a new plan with `oakink shard plan`");
  return p;
}

void write_plan(const ShardPlan& plan, const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  write_file_atomic(path, to_json(plan).dump(1) + "\n");
}

ShardPlan read_plan(const std::string& path) {
  const std::string text = read_file(path, "shard plan", std::size_t(1) << 30);
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) throw InvalidInputError(path + ": not JSON (a shard plan is written by `oakink shard plan`)");
  try {
    return plan_from_json(j);
  } catch (const Error&) {
    rethrow_in(path);
  }
}

std::string repository_id(repo::Repository& repo) {
  if (auto id = repo.info(kRepositoryIdKey)) return *id;
  if (!repo.writable())
    throw ConsistencyError("the repository " + repo.root() + " has no identity yet (" + kRepositoryIdKey +
                           "); `oakink shard plan` gives it one");
  std::random_device rd;
  char b[40];
  std::snprintf(b, sizeof b, "%08x%08x%08x%08x", rd(), rd(), rd(), rd());
  repo.set_info(kRepositoryIdKey, b);
  return b;
}

// ------------------------------------------------------------------ units of each stage

namespace {

json object_fact(const repo::Repository& repo, const std::string& id) {
  const auto o = repo.find_object(id);
  if (!o) throw ConsistencyError("the repository has no object '" + id + "'");
  return {id, o->category, o->num_vertices, o->num_faces};
}

// The hand and pose of an interaction: what a stage reading it depends on.
json interaction_fact(const ink::Interaction& x) {
  return {x.id, x.object_id, json(x.hand), ink::intent_name(x.intent)};
}

std::vector<ShardUnit> ink_units(const pipeline::BuildOptions& o, const repo::Repository& repo) {
  std::vector<ShardUnit> units;
  for (const pipeline::SynthBatchOptions& c : pipeline::ink_stage_calls(o, repo)) {
    const std::string& intent = c.intents.at(0);
    ShardUnit u;
    u.key = unit_key_ink(c.object_ids.at(0), intent);
    u.cost = double(c.per_object) * (intent == "hand-out" ? 2 : 1);
    u.work = {{"category", c.category}, {"object", c.object_ids.at(0)}, {"intent", intent}};
    units.push_back(std::move(u));
  }
  return units;
}

std::vector<ShardUnit> tink_train_units(const pipeline::BuildOptions& o, const repo::Repository& repo) {
  std::vector<ShardUnit> units;
  for (const std::string& cat : pipeline::build_categories(o, repo)) {
    repo::ObjectQuery q;
    q.category = cat;
    const std::size_t n = repo.find_objects(q).size();
    ShardUnit u;
    u.key = cat;
    u.cost = double(n) * o.deepsdf_steps / 100.0;
    u.work = {{"category", cat}, {"trained", fs::exists(pipeline::category_model_path(repo, cat))}};
    units.push_back(std::move(u));
  }
  return units;
}

std::vector<ShardUnit> tink_units(const pipeline::BuildOptions& o, const repo::Repository& repo) {
  std::vector<ShardUnit> units;
  for (const std::string& cat : pipeline::build_categories(o, repo)) {
    const pipeline::TinkRunOptions r = pipeline::tink_stage_options(o, repo, cat);
    if (r.sources.empty()) continue;
    if (!fs::exists(pipeline::category_model_path(repo, cat)))
      throw ConsistencyError("category " + cat + " has no shape model yet (" + pipeline::category_model_path(repo, cat) +
                             "); run and merge the tink-train stage first");
    // As run_tink groups them: (source object, target object) with the sources sent along.
    std::map<std::pair<std::string, std::string>, std::vector<std::string>> groups;
    repo::ObjectQuery q;
    q.category = cat;
    const std::vector<oak::Object> targets = repo.find_objects(q);
    for (const std::string& sid : r.sources) {
      const ink::Interaction s = repo.load_interaction(sid);
      for (const oak::Object& t : targets)
        if (t.id != s.object_id) groups[{s.object_id, t.id}].push_back(sid);
    }
    for (auto& [pair, ids] : groups) {
      ShardUnit u;
      u.key = pair.first + "->" + pair.second;
      u.cost = double(ids.size());
      u.work = {{"category", cat}, {"source_object", pair.first}, {"target_object", pair.second}, {"sources", ids}};
      units.push_back(std::move(u));
    }
  }
  return units;
}

std::vector<ShardUnit> metrics_units(const repo::Repository& repo) {
  std::map<std::string, std::vector<std::string>> by_object;
  for (const ink::Interaction& x : repo.find_interactions())
    if (!x.quality) by_object[x.object_id].push_back(x.id);
  std::vector<ShardUnit> units;
  for (auto& [object, ids] : by_object) {
    ShardUnit u;
    u.key = object;
    u.cost = double(ids.size()) + 1;
    u.work = {{"object", object}, {"interactions", ids}};
    units.push_back(std::move(u));
  }
  return units;
}

// Longest processing time first onto the least loaded shard; ties by key, then shard index.
void assign(std::vector<ShardUnit>& units, int shards) {
  std::vector<std::size_t> order(units.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return units[a].cost != units[b].cost ? units[a].cost > units[b].cost : units[a].key < units[b].key;
  });
  std::vector<double> load(std::size_t(shards), 0.0);
  for (std::size_t i : order) {
    const std::size_t s = std::size_t(std::min_element(load.begin(), load.end()) - load.begin());
    units[i].shard = int(s);
    load[s] += units[i].cost;
  }
  std::sort(units.begin(), units.end(), [](const ShardUnit& a, const ShardUnit& b) { return a.key < b.key; });
}

}  // namespace

std::string unit_key_ink(const std::string& object, const std::string& intent) { return object + "/" + intent; }

std::string stage_inputs_fingerprint(const repo::Repository& repo, const std::string& stage,
                                     const std::vector<ShardUnit>& units) {
  json facts = json::array();
  std::set<std::string> objects, categories;
  for (const ShardUnit& u : units) {
    if (stage == "ink") {
      objects.insert(u.work.at("object").get<std::string>());
    } else if (stage == "tink-train") {
      categories.insert(u.work.at("category").get<std::string>());
    } else if (stage == "tink") {
      objects.insert(u.work.at("source_object").get<std::string>());
      objects.insert(u.work.at("target_object").get<std::string>());
      categories.insert(u.work.at("category").get<std::string>());
      for (const json& id : u.work.at("sources")) facts.push_back(interaction_fact(repo.load_interaction(id.get<std::string>())));
    } else {
      objects.insert(u.work.at("object").get<std::string>());
      for (const json& id : u.work.at("interactions"))
        facts.push_back(interaction_fact(repo.load_interaction(id.get<std::string>())));
    }
  }
  for (const std::string& cat : categories) {
    repo::ObjectQuery q;
    q.category = cat;
    for (const oak::Object& o : repo.find_objects(q)) objects.insert(o.id);
    if (stage == "tink") facts.push_back({cat, repo.info("tink.model." + cat).value_or("")});
  }
  for (const std::string& id : objects) facts.push_back(object_fact(repo, id));
  return md5_hex(json{{"stage", stage}, {"schema", repo.schema_version()}, {"facts", facts}}.dump()).substr(0, 16);
}

ShardPlan make_plan(const std::string& repo_dir, const std::string& stage, int shards) {
  if (std::find(shard_stages().begin(), shard_stages().end(), stage) == shard_stages().end())
    throw InvalidInputError("unknown shard stage '" + stage + "' (ink, tink-train, tink or metrics)");
  if (shards < 1) throw InvalidInputError("shard plan: --shards must be at least 1");
  repo::Repository repo = repo::Repository::open(repo_dir, repo::OpenMode::ReadWrite);
  ShardPlan p;
  p.stage = stage;
  p.shards = shards;
  p.repo_dir = fs::absolute(repo.root()).lexically_normal().string();
  p.repo_id = repository_id(repo);
  p.schema_version = repo.schema_version();
  p.options = pipeline::resolve_build_options(pipeline::recorded_build_options(repo));
  if (stage == "ink") p.units = ink_units(p.options, repo);
  if (stage == "tink-train") p.units = tink_train_units(p.options, repo);
  if (stage == "tink") p.units = tink_units(p.options, repo);
  if (stage == "metrics") p.units = metrics_units(repo);
  assign(p.units, shards);
  p.inputs = stage_inputs_fingerprint(repo, stage, p.units);
  p.id = plan_content_id(p);
  p.created_at = repo::utc_now();
  return p;
}

}  // namespace oakink::cluster
