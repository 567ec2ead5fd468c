// `oakink shard plan|run|merge|compare` (the batch stages split into shards with a
// transactional merge) and `oakink slurm submit|status` (those shards as Slurm job arrays).
#include <iostream>

#include "commands.hpp"
#include "oakink/cluster/shard.hpp"
#include "oakink/cluster/slurm.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::cli {
namespace {

struct ClusterArgs {
  std::string repo = repo::default_repository_dir();
  std::string stage, plan, out;
  int shards = 4, shard = -1, threads = 2;
  std::vector<std::string> dirs;
  bool no_progress = false, json = false;
  cluster::SlurmOptions slurm;
};

void run_plan(const ClusterArgs& a) {
  const cluster::ShardPlan p = cluster::make_plan(a.repo, a.stage, a.shards);
  const std::string out = a.out.empty() ? a.repo + "/cluster/" + a.stage + "/plan.json" : a.out;
  cluster::write_plan(p, out);
  print_line(p.summary() + "; written to " + out);
}

void run_run(const ClusterArgs& a) {
  const cluster::ShardPlan p = cluster::read_plan(a.plan);
  cluster::ShardRunOptions o;
  o.threads = a.threads;
  o.progress = !a.no_progress;
  const cluster::ShardRunReport r = cluster::run_shard(p, a.shard, a.out, o);
  print_line("shard " + std::to_string(a.shard) + " of plan " + p.id + " (" + p.stage + "): " + r.summary());
}

void run_merge(const ClusterArgs& a) {
  const cluster::MergeReport r = cluster::merge_shards(a.repo, a.dirs);
  print_line("merged into " + a.repo + ": " + r.summary());
}

void run_compare(const ClusterArgs& a) {
  if (a.dirs.size() != 2) throw InvalidInputError("shard compare takes two repositories");
  const repo::Repository x = repo::Repository::open(a.dirs[0], repo::OpenMode::ReadOnly);
  const repo::Repository y = repo::Repository::open(a.dirs[1], repo::OpenMode::ReadOnly);
  const std::vector<std::string> diff = cluster::compare_repositories(x, y);
  if (diff.empty()) {
    print_line("the same " + std::to_string(x.count_interactions()) + " interactions (ids, hands, metrics, reviews, pairs)");
    return;
  }
  for (const std::string& d : diff) std::cerr << d << "\n";
  throw ConsistencyError("the repositories differ (" + std::to_string(diff.size()) + " differences shown)");
}

void run_submit(ClusterArgs& a) {
  a.slurm.repo_dir = a.repo;
  a.slurm.shards = a.shards;
  const cluster::SubmitReport r = cluster::slurm_submit(a.slurm);
  if (a.slurm.dry_run) std::cout << r.scripts;
  print_line(r.summary());
}

void run_status(const ClusterArgs& a) {
  const cluster::SlurmStatus s = cluster::slurm_status(a.repo);
  print_line(a.json ? s.to_json().dump(1) : s.text());
}

void add_cluster_commands(CLI::App& app) {
  static ClusterArgs a;
  auto* shard = app.add_subcommand(
      "shard", "The batch stages (ink, tink-train, tink, metrics) split into shards, each run into its own repository, "
               "merged back in one transaction");
  shard->require_subcommand(1);
  auto* plan = shard->add_subcommand("plan", "Split a stage's work into N shards (deterministic, balanced by cost)");
  plan->add_option("--repo", a.repo, "Repository (its build options recorded: `oakink build-repo --until oak`)");
  plan->add_option("--stage", a.stage, "ink, tink-train, tink or metrics")->required();
  plan->add_option("--shards", a.shards, "Number of shards")->check(CLI::Range(1, 100000));
  plan->add_option("--out", a.out, "Plan file (default: <repo>/cluster/<stage>/plan.json)");
  plan->callback([] { run_plan(a); });
  auto* run = shard->add_subcommand("run", "Run one shard of a plan into its own folder (resumable)");
  run->add_option("--plan", a.plan, "Plan file (`oakink shard plan`)")->required();
  run->add_option("--shard", a.shard, "Shard index, 0..N-1")->required();
  run->add_option("--out", a.out, "The shard's folder (a small repository of its own)")->required();
  run->add_option("--threads", a.threads, "Worker threads")->check(CLI::Range(1, 256));
  run->add_flag("--no-progress", a.no_progress, "No progress bars");
  run->callback([] { run_run(a); });
  auto* merge = shard->add_subcommand("merge", "Merge finished shards into the repository (one transaction; idempotent)");
  merge->add_option("--repo", a.repo, "The main repository");
  merge->add_option("shards", a.dirs, "Shard folders")->required();
  merge->callback([] { run_merge(a); });
  auto* cmp = shard->add_subcommand("compare", "Do two repositories hold the same interactions? (exit 0 when they do)");
  cmp->add_option("repos", a.dirs, "Two repository folders")->required()->expected(2);
  cmp->callback([] { run_compare(a); });

  auto* slurm = app.add_subcommand("slurm", "The sharded stages as Slurm job arrays, chained by dependencies");
  slurm->require_subcommand(1);
  auto* submit = slurm->add_subcommand("submit", "Write the sbatch scripts under <repo>/cluster and submit them");
  submit->add_option("--repo", a.repo, "Repository on a file system every node sees (its oak stage done)");
  submit->add_option("--stages", a.slurm.stages, "Comma separated: ink, tink (= tink-train + tink), metrics")
      ->delimiter(',');
  submit->add_option("--shards", a.shards, "Array tasks per stage")->check(CLI::Range(1, 100000));
  submit->add_option("--partition", a.slurm.partition, "Slurm partition (default: the cluster's)");
  submit->add_option("--time", a.slurm.time, "Time limit per task, HH:MM:SS");
  submit->add_option("--cpus-per-task", a.slurm.cpus_per_task, "CPUs per task (the shard's threads)")
      ->check(CLI::Range(1, 1024));
  submit->add_option("--oakink", a.slurm.oakink, "The program the jobs run (default: this one)");
  submit->add_flag("--dry-run", a.slurm.dry_run, "Print the scripts; plan nothing, submit nothing");
  submit->add_flag("--resume", a.slurm.resume, "Submit again what did not finish (unfinished shards, merges)");
  submit->callback([] { run_submit(a); });
  auto* status = slurm->add_subcommand("status", "Jobs (squeue, sacct or scontrol) and the shards' progress");
  status->add_option("--repo", a.repo, "Repository");
  status->add_flag("--json", a.json, "JSON output");
  status->callback([] { run_status(a); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(90, add_cluster_commands);

}  // namespace oakink::cli
