// Slurm submission and status: sbatch scripts, job chains, squeue / sacct / scontrol.
#include "oakink/cluster/slurm.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "oakink/cluster/shard.hpp"
#include "oakink/cluster/shard_detail.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/repo/store.hpp"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cluster {

namespace {

struct Output {
  int rc = -1;
  std::string text;  // stdout and stderr together
};

// Runs a program (looked up on PATH) and collects what it prints.
Output run_program(const std::vector<std::string>& argv) {
  int fds[2];
  if (::pipe(fds) != 0) throw IOError("cannot create a pipe to run " + argv.at(0));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[1]);
  Output out;
  if (err != 0) {
    ::close(fds[0]);
    out.text = "cannot run " + argv[0] + " (is it installed and on PATH?)";
    return out;
  }
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) out.text.append(buf, std::size_t(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  out.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  while (!out.text.empty() && (out.text.back() == '\n' || out.text.back() == ' ')) out.text.pop_back();
  return out;
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  q.push_back('\'');
  return q;
}

std::string self_program() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("oakink") : p.string();
}

struct Layout {
  fs::path root;  // <repo>/cluster
  fs::path plan(const std::string& stage) const { return root / stage / "plan.json"; }
  fs::path shard(const std::string& stage, int i) const { return root / stage / ("shard-" + std::to_string(i)); }
  fs::path scripts() const { return root / "scripts"; }
  fs::path logs() const { return root / "logs"; }
  fs::path jobs() const { return root / "jobs.json"; }
};

// The #SBATCH lines (all before the first command: sbatch reads no further) and the shell's options.
std::string header(const SlurmOptions& o, const std::string& name, int cpus, const std::string& output,
                   const std::string& array = {}) {
  std::string h = "#!/bin/bash\n#SBATCH --job-name=" + name + "\n#SBATCH --cpus-per-task=" + std::to_string(cpus) +
                  "\n#SBATCH --output=" + output + "\n";
  if (!o.partition.empty()) h += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.time.empty()) h += "#SBATCH --time=" + o.time + "\n";
  if (!array.empty()) h += "#SBATCH --array=" + array + "\n";
  return h + "set -euo pipefail\n";
}

// Merged shards of the plan in the repository (info shard.merged.<id>.*).
int merged_count(const repo::Repository& repo, const std::string& plan_id) {
  return int(repo.info_with_prefix("shard.merged." + plan_id + ".").size());
}

bool valid_time(const std::string& t) {
  // Slurm's forms: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS.
  if (t.empty()) return true;
  for (char c : t)
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == ':' || c == '-')) return false;
  return std::isdigit(static_cast<unsigned char>(t.front())) && std::isdigit(static_cast<unsigned char>(t.back()));
}

// State of each job id, defined with the status below.
std::map<std::string, std::string> job_states(const std::vector<std::string>& ids);

}  // namespace

std::vector<std::string> expand_slurm_stages(const std::vector<std::string>& stages) {
  std::set<std::string> want;
  for (const std::string& s : stages) {
    if (s == "tink") {
      want.insert("tink-train");
      want.insert("tink");
    } else if (std::find(shard_stages().begin(), shard_stages().end(), s) != shard_stages().end()) {
      want.insert(s);
    } else {
      throw InvalidInputError("unknown stage '" + s + "' for Slurm (ink, tink, tink-train or metrics)");
    }
  }
  std::vector<std::string> out;
  for (const std::string& s : shard_stages())
    if (want.count(s)) out.push_back(s);
  if (out.empty()) throw InvalidInputError("no stage to submit");
  return out;
}

std::string SubmitReport::summary() const {
  std::string s;
  for (const SlurmJob& j : jobs)
    s += (s.empty() ? "" : "\n") + j.stage + " " + j.kind + (j.array.empty() ? "" : " [" + j.array + "]") + ": " +
         (j.job_id.empty() ? "not submitted (dry run)" : "job " + j.job_id) +
         (j.depends_on.empty() ? "" : ", after " + j.depends_on);
  for (const std::string& k : skipped) s += (s.empty() ? "" : "\n") + k;
  return s;
}

SubmitReport slurm_submit(const SlurmOptions& o) {
  require(o.shards >= 1 && o.shards <= 100000, "slurm submit: --shards must be in 1..100000");
  require(o.cpus_per_task >= 1, "slurm submit: --cpus-per-task must be at least 1");
  if (!valid_time(o.time)) throw InvalidInputError("slurm submit: --time '" + o.time + "' is not a Slurm time (HH:MM:SS)");
  const std::vector<std::string> stages = expand_slurm_stages(o.stages);
  repo::Repository repo = repo::Repository::open(o.repo_dir, repo::OpenMode::ReadOnly);
  const std::string root = fs::absolute(repo.root()).lexically_normal().string();
  const Layout L{fs::path(root) / "cluster"};
  const std::string program = o.oakink.empty() ? self_program() : fs::absolute(o.oakink).string();

  // Where each stage stands: merged (skipped), planned with some shards finished, or not planned.
  struct StageState {
    std::string stage;
    bool planned = false, merged = false;
    int shards = 0;
    std::vector<int> todo;  // shards to run
  };
  std::vector<StageState> states;
  for (const std::string& s : stages) {
    StageState st;
    st.stage = s;
    if (fs::exists(L.plan(s))) {
      const ShardPlan p = read_plan(L.plan(s).string());
      st.planned = true;
      st.shards = p.shards;
      st.merged = merged_count(repo, p.id) >= p.shards;
      for (int i = 0; i < p.shards; ++i) {
        const ShardState ss = shard_state(L.shard(s, i).string());
        if (!(ss.state == "finished" && ss.plan_id == p.id)) st.todo.push_back(i);
      }
    }
    states.push_back(std::move(st));
  }
  if (!o.resume)
    for (const StageState& st : states)
      if (st.planned && !st.merged)
        throw ConsistencyError("stage " + st.stage + " was submitted before and is not merged yet (" +
                               L.plan(st.stage).string() + "); see `oakink slurm status --repo " + root +
                               "`, submit the rest with --resume, or remove " + L.root.string() + " to start over");
  SubmitReport report;
  // The first stage to run is planned now, here: its errors (no build options, no models)
  // show before anything is queued. Later stages are planned by the merge job before them.
  std::size_t first = 0;
  while (first < states.size() && states[first].merged) report.skipped.push_back(states[first++].stage + ": merged already");
  if (first == states.size()) return report;
  if (!states[first].planned || !o.resume) {
    const ShardPlan p = make_plan(root, states[first].stage, o.shards);
    if (!o.dry_run) write_plan(p, L.plan(states[first].stage).string());
    states[first].planned = true;
    states[first].shards = p.shards;
    states[first].todo.clear();
    for (int i = 0; i < p.shards; ++i) states[first].todo.push_back(i);
  }
  if (!o.dry_run) {
    fs::create_directories(L.scripts());
    fs::create_directories(L.logs());
  }

  std::string previous;  // the job the next one waits for
  json record = json::array();
  if (o.resume && fs::exists(L.jobs())) record = json::parse(read_file(L.jobs().string(), "job record"), nullptr, false);
  if (!record.is_array()) record = json::array();
  const int batch = int(record.size());
  // Jobs of the earlier submission still waiting (on a dependency that failed, they would wait
  // forever) are cancelled: what they would do is submitted again below.
  if (o.resume && !o.dry_run && !record.empty()) {
    std::vector<std::string> ids;
    std::set<std::string> waiting;  // a job, or the array of a waiting task ("<array>_<task>")
    for (const json& j : record) ids.push_back(j.value("job_id", std::string()));
    for (const auto& [id, state] : job_states(ids))
      if (state == "PENDING") waiting.insert(id.substr(0, id.find('_')));
    if (!waiting.empty()) {
      std::vector<std::string> argv{"scancel"};
      argv.insert(argv.end(), waiting.begin(), waiting.end());
      (void)run_program(argv);
    }
  }
  auto submit = [&](SlurmJob job, const std::string& text) {
    job.script = (L.scripts() / (std::to_string(batch + int(report.jobs.size())) + "-" + job.stage + "-" + job.kind + ".sbatch")).string();
    job.depends_on = previous;
    report.scripts += "# " + job.script + (previous.empty() ? "" : " (after job " + previous + ")") + "\n" + text + "\n";
    if (!o.dry_run) {
      write_file_atomic(job.script, text);
      std::vector<std::string> argv{o.sbatch, "--parsable"};
      if (!previous.empty()) argv.push_back("--dependency=afterok:" + previous);
      argv.push_back(job.script);
      const Output out = run_program(argv);
      std::string id = out.text.substr(0, out.text.find(';'));
      const bool numeric = !id.empty() && std::all_of(id.begin(), id.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
      if (out.rc != 0 || !numeric) {
        std::string done;
        for (const SlurmJob& j : report.jobs) done += " " + j.job_id;
        throw IOError("sbatch failed for " + job.script + " (exit " + std::to_string(out.rc) + "): " + out.text +
                      (done.empty() ? "" : "; submitted before it:" + done));
      }
      job.job_id = id;
      previous = id;
      record.push_back({{"stage", job.stage}, {"kind", job.kind}, {"job_id", job.job_id}, {"array", job.array},
                        {"script", job.script}, {"depends_on", job.depends_on}, {"submitted_at", repo::utc_now()}});
      write_file_atomic(L.jobs().string(), record.dump(1) + "\n");
    }
    report.jobs.push_back(std::move(job));
  };

  for (std::size_t k = first; k < states.size(); ++k) {
    const StageState& st = states[k];
    const std::string& s = st.stage;
    const int n = st.planned ? st.shards : o.shards;
    std::vector<int> todo = st.planned ? st.todo : std::vector<int>{};
    if (!st.planned)
      for (int i = 0; i < n; ++i) todo.push_back(i);
    if (!todo.empty()) {
      std::ostringstream array;
      if (int(todo.size()) == todo.back() - todo.front() + 1) {
        array << todo.front();
        if (todo.size() > 1) array << '-' << todo.back();
      } else {
        for (std::size_t i = 0; i < todo.size(); ++i) array << (i ? "," : "") << todo[i];
      }
      std::ostringstream text;
      text << header(o, "oakink-" + s, o.cpus_per_task, (L.logs() / (s + "-%A_%a.out")).string(), array.str())
           << "exec " << quote(program) << " shard run --plan " << quote(L.plan(s).string())
           << " --shard \"$SLURM_ARRAY_TASK_ID\" --out " << quote((L.root / s).string() + "/shard-")
           << "\"$SLURM_ARRAY_TASK_ID\" --threads \"${SLURM_CPUS_PER_TASK:-" << o.cpus_per_task << "}\" --no-progress\n";
      submit({s, "array", "", "", array.str(), ""}, text.str());
    }
    std::ostringstream text;
    text << header(o, "oakink-" + s + "-merge", 1, (L.logs() / (s + "-merge-%j.out")).string()) << quote(program)
         << " shard merge --repo " << quote(root);
    for (int i = 0; i < n; ++i) text << ' ' << quote(L.shard(s, i).string());
    text << '\n';
    if (k + 1 < states.size())
      text << quote(program) << " shard plan --repo " << quote(root) << " --stage " << states[k + 1].stage << " --shards "
           << o.shards << " --out " << quote(L.plan(states[k + 1].stage).string()) << '\n';
    submit({s, "merge", "", "", "", ""}, text.str());
  }
  return report;
}

// ------------------------------------------------------------------ status

namespace {

// State of each job id (array tasks: "<array id>_<task>") from squeue, then sacct or scontrol.
// Missing programs (a machine without Slurm) give no states.
std::map<std::string, std::string> job_states(const std::vector<std::string>& ids) {
  std::map<std::string, std::string> states;
  if (ids.empty()) return states;
  std::string list;
  for (const std::string& id : ids) list += (list.empty() ? "" : ",") + id;
  const Output q = run_program({"squeue", "-h", "-r", "-j", list, "-o", "%i|%T"});
  if (q.rc == 0) {
    std::istringstream in(q.text);
    for (std::string line; std::getline(in, line);)
      if (const auto bar = line.find('|'); bar != std::string::npos) states[line.substr(0, bar)] = line.substr(bar + 1);
  }
  const Output a = run_program({"sacct", "-n", "-P", "-X", "-j", list, "-o", "JobID,State"});
  if (a.rc == 0 && a.text.find("disabled") == std::string::npos) {
    std::istringstream in(a.text);
    for (std::string line; std::getline(in, line);)
      if (const auto bar = line.find('|'); bar != std::string::npos) {
        const std::string id = line.substr(0, bar);
        if (!states.count(id)) states[id] = line.substr(bar + 1, line.find(' ', bar) - bar - 1);
      }
    return states;
  }
  // Accounting off: scontrol knows finished jobs for MinJobAge seconds.
  for (const std::string& id : ids) {
    const Output s = run_program({"scontrol", "-o", "show", "job", id});
    if (s.rc != 0) continue;
    std::istringstream in(s.text);
    for (std::string line; std::getline(in, line);) {
      auto field = [&](const std::string& key) {
        const auto p = line.find(key + "=");
        if (p == std::string::npos) return std::string();
        const auto e = line.find(' ', p);
        return line.substr(p + key.size() + 1, e == std::string::npos ? std::string::npos : e - p - key.size() - 1);
      };
      const std::string array_id = field("ArrayJobId"), task = field("ArrayTaskId"), job = field("JobId");
      const std::string key = !array_id.empty() && !task.empty() ? array_id + "_" + task : job;
      if (!states.count(key)) states[key] = field("JobState");
    }
  }
  return states;
}

bool bad_state(const std::string& s) {
  return s == "FAILED" || s == "CANCELLED" || s == "TIMEOUT" || s == "NODE_FAIL" || s == "OUT_OF_MEMORY" ||
         s == "BOOT_FAIL" || s == "DEADLINE" || s == "PREEMPTED";
}

}  // namespace

std::string SlurmStatus::text() const {
  std::string s;
  char b[256];
  std::snprintf(b, sizeof b, "%-11s %-17s %7s %9s %7s  %s\n", "stage", "plan", "shards", "finished", "merged", "jobs");
  s += b;
  for (const SlurmStageStatus& st : stages) {
    std::string jobs;
    for (const std::string& j : st.jobs) jobs += (jobs.empty() ? "" : "; ") + j;
    std::snprintf(b, sizeof b, "%-11s %-17s %7d %9d %7d  ", st.stage.c_str(), st.plan_id.empty() ? "-" : st.plan_id.c_str(),
                  st.shards, st.finished, st.merged);
    s += b + jobs + "\n";
  }
  s += done ? "done: every stage merged" : failed ? "failed: a job did not succeed (`oakink slurm submit --resume`)" : "running";
  return s;
}

json SlurmStatus::to_json() const {
  json st = json::array();
  for (const SlurmStageStatus& s : stages)
    st.push_back({{"stage", s.stage}, {"plan", s.plan_id}, {"shards", s.shards}, {"finished", s.finished},
                  {"merged", s.merged}, {"jobs", s.jobs}});
  return {{"stages", st}, {"done", done}, {"failed", failed}};
}

SlurmStatus slurm_status(const std::string& repo_dir) {
  const repo::Repository repo = repo::Repository::open(repo_dir, repo::OpenMode::ReadOnly);
  const Layout L{fs::path(fs::absolute(repo.root()).lexically_normal()) / "cluster"};
  if (!fs::exists(L.jobs()))
    throw ConsistencyError("nothing was submitted for " + repo.root() + " (no " + L.jobs().string() +
                           "); `oakink slurm submit` submits the stages");
  const json record = json::parse(read_file(L.jobs().string(), "job record"), nullptr, false);
  if (!record.is_array()) throw ConsistencyError(L.jobs().string() + " is damaged (not a JSON list)");
  std::vector<std::string> ids;
  std::set<std::string> stage_set;
  for (const json& j : record) {
    ids.push_back(j.at("job_id").get<std::string>());
    stage_set.insert(j.at("stage").get<std::string>());
  }
  const std::map<std::string, std::string> states = job_states(ids);
  SlurmStatus status;
  status.done = true;
  for (const std::string& s : shard_stages()) {
    if (!stage_set.count(s)) continue;
    SlurmStageStatus st;
    st.stage = s;
    if (fs::exists(L.plan(s))) {
      const ShardPlan p = read_plan(L.plan(s).string());
      st.plan_id = p.id;
      st.shards = p.shards;
      st.merged = merged_count(repo, p.id);
      for (int i = 0; i < p.shards; ++i) {
        const ShardState ss = shard_state(L.shard(s, i).string());
        st.finished += ss.state == "finished" && ss.plan_id == p.id ? 1 : 0;
      }
    }
    status.done = status.done && st.shards > 0 && st.merged >= st.shards;
    for (const json& j : record) {
      if (j.at("stage") != s) continue;
      const std::string id = j.at("job_id").get<std::string>();
      std::map<std::string, int> counts;
      for (const auto& [key, state] : states)
        if (key == id || key.rfind(id + "_", 0) == 0) {
          ++counts[state];
          status.failed = status.failed || bad_state(state);
        }
      std::string c;
      for (const auto& [state, n] : counts) c += (c.empty() ? "" : ", ") + state + (n > 1 ? " x" + std::to_string(n) : "");
      st.jobs.push_back(j.at("kind").get<std::string>() + " " + id + ": " + (c.empty() ? "unknown to Slurm" : c));
    }
    status.stages.push_back(std::move(st));
  }
  if (status.done) status.failed = false;
  return status;
}

}  // namespace oakink::cluster
