#pragma once
// Shared by plan.cpp, run.cpp and merge.cpp (not installed API).
#include <string>
#include <vector>

#include "oakink/cluster/shard.hpp"

namespace oakink::cluster {

inline constexpr const char* kPlanFormat = "oakink-shard-plan/1";
inline constexpr const char* kRepositoryIdKey = "repository.id";
// Keys of a shard repository's info.
inline constexpr const char* kShardPlanKey = "shard.plan";          // the whole plan (JSON)
inline constexpr const char* kShardIndexKey = "shard.index";
inline constexpr const char* kShardFinishedKey = "shard.finished";  // counts, seconds, finished_at
// Key of the main repository's record of a merged shard: shard.merged.<plan id>.<index>.
std::string merged_key(const std::string& plan_id, int index);

// Adds the numeric fields of `more` into `total` (the counts of units, and of shards).
void add_counts(nlohmann::json& total, const nlohmann::json& more);

std::string unit_key_ink(const std::string& object, const std::string& intent);
// Fingerprint of what the units read in the repository (objects, source interactions, models):
// unchanged by the stage's own results.
std::string stage_inputs_fingerprint(const repo::Repository& repo, const std::string& stage,
                                     const std::vector<ShardUnit>& units);

}  // namespace oakink::cluster
