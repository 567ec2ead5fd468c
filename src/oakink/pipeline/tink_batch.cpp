#include "oakink/pipeline/tink_batch.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/learn/interpolation.hpp"
#include "oakink/learn/samples.hpp"
#include "oakink/oak/taxonomy.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/render/render.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The canonical name of a category (name or alias) of the repository's taxonomy.
std::string canonical_category(const repo::Repository& repo, const std::string& category) {
  require(!category.empty(), "a category is required");
  return repo.taxonomy().at(category).name;
}

repo::ObjectQuery objects_of(const std::string& category) {
  repo::ObjectQuery q;
  q.category = category;
  return q;
}
repo::InteractionQuery interactions_of(const std::string& category) {
  repo::InteractionQuery q;
  q.category = category;
  return q;
}

std::string code_info_key(const std::string& object_id) { return "tink.code." + object_id; }

// Hand-to-object contactness per vertex of `mesh` from contact points: the largest
// contactness of the points within radius_m of the vertex (0 when none).
std::vector<double> vertex_contactness(const geom::Mesh& mesh, const tink::ContactPoints& points,
                                       double radius_m = 0.006) {
  std::vector<double> out(std::size_t(mesh.num_vertices()), 0.0);
  if (points.size() == 0) return out;
  const geom::KdTree tree(points.points);
  std::vector<int> near;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    tree.radius(mesh.vertex(v), radius_m, near);
    for (int k : near) out[std::size_t(v)] = std::max(out[std::size_t(v)], points.contactness[std::size_t(k)]);
  }
  return out;
}

render::Image mesh_picture(const geom::Mesh& object, const std::vector<double>& contactness, const geom::Mesh* hand,
                           int size_px, const std::string& title, const render::Sphere* frame = nullptr) {
  render::Scene scene;
  render::SceneObject& obj = scene.add(object, render::Coloring::Scalar);
  obj.scalar = contactness;
  obj.colormap = render::Colormap::Contact;
  obj.scalar_min = 0.0;
  obj.scalar_max = 1.0;
  if (hand) scene.add(*hand, render::Coloring::Uniform).color = render::Color(0.93f, 0.76f, 0.64f);
  const render::Intrinsics K = render::intrinsics_from_fov(size_px, size_px, 40.0);
  const auto cameras = render::orbit_cameras(K, frame ? *frame : render::bounding_sphere(scene.meshes()), 1, 25.0);
  return render::render_views(scene, cameras, {}, {title});
}

// The stored contact of x on its object (vertex contactness), else computed.
std::vector<double> stored_or_computed_contact(const repo::Repository& repo, const ink::HandLayers& layers,
                                               const ink::Interaction& x, const geom::Mesh& mesh) {
  if (auto stored = repo.find_contact(x.id); stored && stored->map.size() == mesh.num_vertices())
    return stored->map.contactness;
  return ink::interaction_contact(layers, x, mesh).contactness;
}

}  // namespace

// ------------------------------------------------------------------ models

std::string category_model_path(const repo::Repository& repo, const std::string& category) {
  return (fs::path(repo.root()) / "models" / (oak::slug(canonical_category(repo, category)) + ".deepsdf")).string();
}

std::string TrainCategoryReport::summary() const {
  char buf[320];
  if (already_trained) {
    std::snprintf(buf, sizeof buf, "model %s already trained (%d shapes); nothing done", model_path.c_str(), shapes);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "trained %s on %d shapes: %s; %.1f s in all", model_path.c_str(), shapes,
                train.summary().c_str(), seconds);
  return buf;
}

TrainCategoryReport train_category(repo::Repository& repo, const TrainCategoryOptions& options) {
  const auto t0 = Clock::now();
  require(repo.writable(), "train_category: the repository must be opened writable");
  require(options.samples_per_shape >= 1, "train_category: samples_per_shape must be at least 1");
  const std::string category = canonical_category(repo, options.category);
  TrainCategoryReport report;
  report.model_path = category_model_path(repo, category);
  if (fs::exists(report.model_path)) {
    const learn::DeepSdf existing = learn::DeepSdf::load(report.model_path);
    report.already_trained = true;
    report.shapes = existing.num_codes();
    report.seconds = seconds_since(t0);
    return report;
  }
  const std::vector<oak::Object> records = repo.find_objects(objects_of(category));
  if (records.empty()) throw ConsistencyError("train_category: the repository has no object of category '" + category + "'");
  std::vector<oak::Object> objects;
  objects.reserve(records.size());
  for (const oak::Object& r : records) objects.push_back(repo.load_object(r.id));
  std::vector<const geom::Mesh*> meshes;
  for (const oak::Object& o : objects) meshes.push_back(&o.mesh);
  const learn::Normalization norm = learn::category_normalization(meshes);
  std::vector<learn::SdfSamples> samples;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    learn::SampleOptions so;
    so.count = options.samples_per_shape;
    so.seed = options.train.seed * 1000003ULL + i + 1;
    try {
      samples.push_back(learn::sample_sdf(objects[i].mesh, norm, so, objects[i].id));
    } catch (const InvalidInputError& e) {
      throw InvalidInputError("object " + objects[i].id + ": " + e.what());
    }
  }
  report.shapes = int(objects.size());

  fs::create_directories(fs::path(report.model_path).parent_path());
  learn::TrainOptions train = options.train;
  train.checkpoint_path = report.model_path + ".ckpt";
  train.progress = options.progress && options.train.progress;
  learn::DeepSdf model(options.decoder, options.train.seed);
  report.train = model.train(samples, norm, train);
  report.seconds = seconds_since(t0);
  if (report.train.steps_done < train.steps) return report;  // stopped early: resume from the checkpoint

  // Saved beside the final name, then renamed: a killed run never leaves half a model.
  const std::string tmp = report.model_path + ".tmp";
  model.save(tmp);
  std::error_code ec;
  fs::rename(tmp, report.model_path, ec);
  if (ec) throw IOError(report.model_path + ": cannot write the model (" + ec.message() + ")");
  fs::remove(train.checkpoint_path, ec);
  json objects_json = json::array();
  for (const oak::Object& o : objects) objects_json.push_back(o.id);
  const json info = {{"model", fs::relative(report.model_path, repo.root()).string()},
                     {"fingerprint", model.fingerprint()},
                     {"objects", objects_json},
                     {"depth", options.decoder.depth},
                     {"width", options.decoder.width},
                     {"code_size", options.decoder.code_size},
                     {"steps", report.train.steps_done},
                     {"resumed_from_step", report.train.resumed_from_step},
                     {"loss", report.train.final_loss},
                     {"l1", report.train.final_l1},
                     {"samples_per_shape", options.samples_per_shape},
                     {"seed", options.train.seed},
                     {"time_s", report.seconds},
                     {"trained_at", repo::utc_now()}};
  repo.set_info("tink.model." + category, info.dump());
  return report;
}

learn::DeepSdf load_category_model(const repo::Repository& repo, const std::string& category) {
  const std::string path = category_model_path(repo, category);
  if (!fs::exists(path))
    throw ConsistencyError("category '" + canonical_category(repo, category) + "' has no shape model (" + path +
                           "); run `oakink tink train --category " + category + "` first");
  return learn::DeepSdf::load(path);
}

std::vector<float> latent_code(repo::Repository& repo, const learn::DeepSdf& model, const std::string& object_id,
                               const learn::FitOptions& fit, bool* fitted) {
  if (fitted) *fitted = false;
  if (const int i = model.find_code(object_id); i >= 0) return model.code(i);
  const std::string key = code_info_key(object_id);
  if (auto stored = repo.info(key)) {
    try {
      const json j = json::parse(*stored);
      if (j.at("model").get<std::string>() == model.fingerprint()) {
        std::vector<float> code = j.at("code").get<std::vector<float>>();
        if (int(code.size()) == model.options().code_size) return code;
      }
    } catch (const json::exception&) {
      // a damaged entry is refitted and replaced below
    }
  }
  const oak::Object o = repo.load_object(object_id);
  learn::SampleOptions so;
  so.count = std::max(fit.samples_per_iteration * 4, 20000);
  so.seed = fit.seed + 1;
  const learn::SdfSamples samples = learn::sample_sdf(o.mesh, model.normalization(), so, object_id);
  learn::FitReport fr;
  std::vector<float> code = model.fit_code(samples, fit, &fr);
  if (fitted) *fitted = true;
  if (repo.writable())
    repo.set_info(key, json{{"model", model.fingerprint()}, {"code", code}, {"loss", fr.final_loss},
                            {"iterations", fr.iterations}}
                           .dump());
  return code;
}

// ------------------------------------------------------------------ filter

std::vector<std::string> filter_failed_criteria(const ink::QualityMetrics& quality, const FilterOptions& options) {
  const ink::Metric* pen = quality.find("penetration_depth");
  const ink::Metric* sim = quality.find("sim_displacement");
  const ink::Metric* contact = quality.find("in_contact");
  if (!pen || !sim || !contact) return {"metrics missing"};
  std::vector<std::string> failed;
  if (options.require_contact && contact->value < 0.5) failed.push_back("no contact");
  if (pen->value > options.max_penetration_cm) failed.push_back("penetration");
  if (std::isfinite(sim->value) && sim->value > options.max_sim_displacement_cm) failed.push_back("displacement");
  return failed;
}

std::string filter_failure(const ink::QualityMetrics& quality, const FilterOptions& options) {
  const std::vector<std::string> failed = filter_failed_criteria(quality, options);
  if (failed.empty()) return {};
  const std::string& first = failed.front();
  if (first == "metrics missing") return "metrics missing (penetration_depth, sim_displacement, in_contact)";
  if (first == "no contact") return "the hand lost contact with the object";
  char buf[200];
  if (first == "penetration")
    std::snprintf(buf, sizeof buf, "the hand penetrates %.2f cm deep (limit %.2f cm)",
                  quality.find("penetration_depth")->value, options.max_penetration_cm);
  else
    std::snprintf(buf, sizeof buf, "the object moves %.2f cm in the simulation (limit %.2f cm)",
                  quality.find("sim_displacement")->value, options.max_sim_displacement_cm);
  return buf;
}

std::string apply_filter(repo::Repository& repo, const std::string& interaction_id, const FilterOptions& options) {
  const ink::Interaction x = repo.load_interaction(interaction_id);
  if (!x.quality) throw ConsistencyError("interaction " + interaction_id + " has no metrics to filter on");
  const std::string reason = filter_failure(*x.quality, options);
  if (reason.empty() || x.review.status != ink::ReviewStatus::Pending) return reason;
  const std::string now = repo::utc_now();
  repo::Transaction tx(repo);
  tx.add_review_vote({interaction_id, repo::kFilterReviewer, false, reason, now});
  tx.set_review(interaction_id, {ink::ReviewStatus::Rejected, repo::kFilterReviewer, now, reason});
  tx.commit();
  return reason;
}

// ------------------------------------------------------------------ batch

std::string tink_interaction_id(const std::string& source_interaction, const std::string& target_object) {
  return "tink/" + source_interaction + "/" + target_object;
}

std::string TinkRunReport::summary() const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%d pairs: %d transferred now, %d already stored, %d failed; filter: %d passed (pending review), "
                "%d rejected; %.1f s (%.2f s per pair)%s",
                pairs_total, pairs_done, pairs_skipped, pairs_failed, passed_filter, failed_filter, seconds,
                mean_pair_seconds, stopped ? "; stopped early" : "");
  return buf;
}

namespace {

struct Job {
  std::string id;
  const ink::Interaction* source = nullptr;
  std::string target;
};

struct Group {  // jobs sharing (source object, target object): one interpolation path
  std::string source_object, target_object;
  std::vector<Job> jobs;
};

// Every non-transferred, non-generated, non-rejected interaction of the category (or the
// given ones, checked to be of it).
std::vector<ink::Interaction> tink_sources(const repo::Repository& repo, const std::string& category,
                                           const TinkRunOptions& options) {
  std::vector<ink::Interaction> sources;
  if (options.sources.empty()) {
    for (ink::Interaction& x : repo.find_interactions(interactions_of(category)))
      if (x.provenance.kind != ink::ProvenanceKind::Transferred && x.provenance.kind != ink::ProvenanceKind::Generated &&
          x.review.status != ink::ReviewStatus::Rejected)
        sources.push_back(std::move(x));
    return sources;
  }
  for (const std::string& id : options.sources) {
    ink::Interaction x = repo.load_interaction(id);
    if (x.category != category)
      throw InvalidInputError("source interaction " + id + " is on a " + x.category + ", not a " + category);
    sources.push_back(std::move(x));
  }
  return sources;
}

// Every object of the category (or the given ones, checked to be of it).
std::vector<std::string> tink_targets(const repo::Repository& repo, const std::string& category,
                                      const TinkRunOptions& options) {
  std::vector<std::string> targets = options.targets;
  if (targets.empty()) {
    for (const oak::Object& o : repo.find_objects(objects_of(category))) targets.push_back(o.id);
    return targets;
  }
  for (const std::string& t : targets) {
    const auto o = repo.find_object(t);
    if (!o) throw ConsistencyError("unknown target object '" + t + "'");
    if (o->category != category) throw InvalidInputError("target object " + t + " is a " + o->category + ", not a " + category);
  }
  return targets;
}

// The pairs still to transfer, grouped by (source object, target object) in sorted order
// (deterministic), at most options.max_pairs of them; `all_ids` gets every pair's id, stored
// or not, and the report the totals.
std::vector<Group> plan_groups(const repo::Repository& repo, const std::vector<ink::Interaction>& sources,
                               const std::vector<std::string>& targets, const TinkRunOptions& options,
                               std::vector<std::string>& all_ids, TinkRunReport& report) {
  std::map<std::pair<std::string, std::string>, Group> by_pair;
  const std::set<std::pair<std::string, std::string>> only(options.object_pairs.begin(), options.object_pairs.end());
  for (const ink::Interaction& s : sources)
    for (const std::string& t : targets) {
      if (t == s.object_id || (!only.empty() && !only.count({s.object_id, t}))) continue;
      Group& g = by_pair[{s.object_id, t}];
      g.source_object = s.object_id;
      g.target_object = t;
      g.jobs.push_back({tink_interaction_id(s.id, t), &s, t});
    }
  std::vector<Group> groups;
  std::size_t todo = 0;
  for (auto& [key, g] : by_pair) {
    Group pending{g.source_object, g.target_object, {}};
    for (Job& j : g.jobs) {
      ++report.pairs_total;
      all_ids.push_back(j.id);
      if (repo.contains_interaction(j.id)) {
        ++report.pairs_skipped;
      } else if (options.max_pairs == 0 || todo < options.max_pairs) {
        pending.jobs.push_back(j);
        ++todo;
      }
    }
    if (!pending.jobs.empty()) groups.push_back(std::move(pending));
  }
  return groups;
}

// What the workers share: the inputs, prepared on the calling thread, and the store.
struct TinkBatch {
  repo::Repository& repo;
  const TinkRunOptions& options;
  const learn::DeepSdf& model;
  const std::vector<Group>& groups;
  std::map<std::string, oak::Object> objects;        // meshes of every object of the groups
  std::map<std::string, std::vector<float>> codes;   // their latent codes (fitted ones stored)
  ink::OwnedHandLayers layers;
  tink::TransferOptions transfer;
  TinkRunReport& report;
  Progress& progress;
  std::mutex store_mutex;  // the repository, the report and the progress bar
  std::atomic<std::size_t> next_group{0};
  std::atomic<bool> stop{false};
  double pair_seconds = 0;

  TinkBatch(repo::Repository& r, const TinkRunOptions& o, const learn::DeepSdf& m, const std::vector<Group>& g,
            TinkRunReport& rep, Progress& p)
      : repo(r), options(o), model(m), groups(g), layers(ink::hand_layers_from_spec(o.model)), transfer(o.transfer),
        report(rep), progress(p) {
    if (transfer.path.cache_dir.empty()) transfer.path.cache_dir = (fs::path(repo.root()) / "cache").string();
    // One torch thread per decoded shape (docs/learn.md); the threads a worker has to itself
    // (more threads than pairs) decode its path's shapes and prepare its mapping side by side.
    transfer.path.reconstruct.threads = transfer.mapping.threads =
        std::max(1, o.threads / worker_count(o.threads, int(g.size())));
    transfer.select.filter = {o.filter.max_penetration_cm, o.filter.max_sim_displacement_cm};
  }

  // The target's evaluator (the repository's metrics), built once for every group onto it.
  std::mutex evaluator_mutex;
  std::map<std::string, std::shared_ptr<const metrics::GraspEvaluator>> evaluators;
  std::shared_ptr<const metrics::GraspEvaluator> evaluator(const std::string& object_id) {
    std::lock_guard<std::mutex> lock(evaluator_mutex);
    auto& e = evaluators[object_id];
    if (!e) e = std::make_shared<const metrics::GraspEvaluator>(objects.at(object_id).mesh, options.metrics);
    return e;
  }

  // One group: its path (decoded and cached, then read back from the cache, so a result does
  // not depend on whether its path was decoded in this run or an earlier one), the contact
  // mapper along it and a refiner per hand side, once for all its grasps; each result stored
  // in a transaction of its own.
  void run_group(const Group& g) {
    const geom::Mesh& src_mesh = objects.at(g.source_object).mesh;
    const geom::Mesh& tgt_mesh = objects.at(g.target_object).mesh;
    std::string path_error;
    std::optional<learn::ShapePath> path;
    std::optional<tink::ContactMapper> mapper;
    std::optional<tink::Refiner> refiners[2];
    int empty_shapes = 0;
    double path_seconds = 0;
    try {
      const auto tp = Clock::now();
      const std::vector<float>& src_code = codes.at(g.source_object);
      const std::vector<float>& tgt_code = codes.at(g.target_object);
      path = learn::interpolation_path(model, src_code, tgt_code, transfer.path);
      if (!path->from_cache) path = learn::interpolation_path(model, src_code, tgt_code, transfer.path);
      path_seconds = seconds_since(tp);
      mapper.emplace(src_mesh, tink::nonempty_shapes(path->meshes, &empty_shapes), tgt_mesh, transfer.mapping);
    } catch (const Error& e) {
      path_error = e.what();
    }
    for (const Job& job : g.jobs) {
      if (stop) return;
      std::string failure = path_error;
      if (failure.empty()) {
        try {
          const ink::Side side = job.source->hand.side;
          auto& refiner = refiners[side == ink::Side::Left ? 1 : 0];
          if (!refiner) refiner.emplace(layers.get().get(side), tgt_mesh, transfer.refine);
          tink::TransferResult r = tink::transfer(layers.get(), *job.source, src_mesh, *mapper, *refiner, empty_shapes,
                                                  job.target, job.id, transfer, evaluator(g.target_object).get());
          tink::record_path(r, *path, model, path_seconds);
          store(job, r);
          continue;
        } catch (const Error& e) {
          failure = e.what();
        }
      }
      std::lock_guard<std::mutex> lock(store_mutex);
      ++report.pairs_failed;
      report.failures.push_back(job.source->id + " -> " + job.target + ": " + failure);
      progress.advance(1, job.id + " failed");
    }
  }

  void store(const Job& job, const tink::TransferResult& r) {
    repo::MappedContact mc{job.id, r.mapped.points, r.mapped.region, r.mapped.contactness,
                           tink::mapping_method_name(transfer.mapping.method)};
    // The selection measured the kept hand: its metrics and contact are stored with it, as
    // compute_metrics would store them.
    std::optional<ink::ContactMap> contact;
    if (r.selection) contact = ink::interaction_contact(layers.get(), r.interaction, objects.at(job.target).mesh);
    std::lock_guard<std::mutex> lock(store_mutex);
    if (stop) return;
    repo::Transaction tx(repo);
    tx.add_interaction(r.interaction);
    tx.store_mapped_contact(job.id, mc);
    if (r.selection)
      store_measurement(tx, job.id, *contact, r.selection->metrics, metrics_method(options.metrics, options.model),
                        repo::utc_now());
    tx.commit();
    if (r.selection) ++report.metrics_computed;
    ++report.pairs_done;
    report.ids.push_back(job.id);
    pair_seconds += r.total_seconds;
    progress.advance(1, job.id);
    if (options.on_pair_done && !options.on_pair_done(job.id)) stop = true;
  }

  void work() {
    while (!stop) {
      const std::size_t gi = next_group++;
      if (gi >= groups.size()) return;
      run_group(groups[gi]);
    }
  }
};

// Metrics of every stored result of these pairs that has none yet (also those a killed
// earlier run left), then the filter on the pending ones.
void measure_and_filter(repo::Repository& repo, const std::vector<std::string>& all_ids, const TinkRunOptions& options,
                        TinkRunReport& report) {
  std::vector<std::string> stored, unmeasured;
  for (const std::string& id : all_ids)
    if (auto x = repo.find_interaction(id)) {
      stored.push_back(id);
      if (!x->quality) unmeasured.push_back(id);
    }
  if (!unmeasured.empty()) {
    MetricsBatchOptions mo;
    mo.ids = unmeasured;
    mo.threads = options.threads;
    mo.progress = options.progress;
    mo.model = options.model;
    mo.metrics = options.metrics;
    report.metrics_computed += compute_metrics(repo, mo).computed;
  }
  for (const std::string& id : stored) {
    if (!repo.load_interaction(id).quality) continue;
    ++(apply_filter(repo, id, options.filter).empty() ? report.passed_filter : report.failed_filter);
  }
}

}  // namespace

TinkRunReport run_tink(repo::Repository& repo, const TinkRunOptions& options) {
  const auto t0 = Clock::now();
  require(repo.writable(), "run_tink: the repository must be opened writable");
  require(options.threads >= 1, "run_tink: threads must be at least 1");
  const std::string category = canonical_category(repo, options.category);
  const learn::DeepSdf model = load_category_model(repo, category);
  TinkRunReport report;
  const std::vector<ink::Interaction> sources = tink_sources(repo, category, options);
  const std::vector<std::string> targets = tink_targets(repo, category, options);
  std::vector<std::string> all_ids;
  const std::vector<Group> groups = plan_groups(repo, sources, targets, options, all_ids, report);
  std::size_t todo = 0;
  for (const Group& g : groups) todo += g.jobs.size();

  Progress progress("tink " + category, todo, options.progress);
  TinkBatch batch(repo, options, model, groups, report, progress);
  for (const Group& g : groups)
    for (const std::string& id : {g.source_object, g.target_object}) {
      if (batch.objects.count(id)) continue;
      batch.objects.emplace(id, repo.load_object(id));
      bool fitted = false;
      batch.codes.emplace(id, latent_code(repo, model, id, options.fit, &fitted));
      if (fitted) ++report.codes_fitted;
    }

  const int nthreads = worker_count(options.threads, int(groups.size()));
  std::vector<std::thread> pool;
  for (int i = 1; i < nthreads; ++i) pool.emplace_back([&] { batch.work(); });
  batch.work();
  for (std::thread& t : pool) t.join();
  progress.finish();
  std::sort(report.ids.begin(), report.ids.end());
  std::sort(report.failures.begin(), report.failures.end());
  report.mean_pair_seconds = report.pairs_done > 0 ? batch.pair_seconds / report.pairs_done : 0.0;
  report.stopped = batch.stop;
  if (!report.stopped) measure_and_filter(repo, all_ids, options, report);
  report.seconds = seconds_since(t0);
  return report;
}

// ------------------------------------------------------------------ review

std::vector<ink::Interaction> pending_transfers(const repo::Repository& repo, const std::string& category) {
  repo::InteractionQuery q;
  q.category = category;
  q.provenance = "transferred";
  std::vector<ink::Interaction> out;
  for (ink::Interaction& x : repo.find_interactions(q))
    if (x.review.status == ink::ReviewStatus::Pending) out.push_back(std::move(x));
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return out;
}

// ------------------------------------------------------------------ pictures

render::Image grasp_picture(const repo::Repository& repo, const ink::HandLayers& layers, const ink::Interaction& x,
                            int size_px, const std::string& title, const render::Sphere* frame) {
  require(size_px >= 16, "picture size must be at least 16 px");
  const oak::Object o = repo.load_object(x.object_id);
  const geom::Mesh hand_mesh = ink::hand_mesh(layers.get(x.hand.side), x.hand);
  return mesh_picture(o.mesh, stored_or_computed_contact(repo, layers, x, o.mesh), &hand_mesh, size_px, title, frame);
}

namespace {

const ink::Interaction& require_transferred(const ink::Interaction& x) {
  if (x.provenance.kind != ink::ProvenanceKind::Transferred || x.provenance.source_interaction.empty())
    throw InvalidInputError("interaction " + x.id + " is not a transferred one (provenance " +
                            ink::provenance_name(x.provenance.kind) + ")");
  return x;
}

std::string intent_caption(const ink::Interaction& src, const ink::Interaction& x) {
  return src.id + " -> " + x.object_id + " (" + ink::intent_name(x.intent) + ", " +
         ink::review_status_name(x.review.status) + ")";
}

}  // namespace

render::Image review_picture(const repo::Repository& repo, const ink::HandLayers& layers, const ink::Interaction& x,
                             int size_px) {
  require_transferred(x);
  const ink::Interaction src = repo.load_interaction(x.provenance.source_interaction);
  const oak::Object so = repo.load_object(src.object_id), to = repo.load_object(x.object_id);
  const geom::Mesh sh = ink::hand_mesh(layers.get(src.hand.side), src.hand);
  const geom::Mesh th = ink::hand_mesh(layers.get(x.hand.side), x.hand);
  const render::Sphere frame = render::bounding_sphere({&so.mesh, &to.mesh, &sh, &th});  // sizes compare
  std::vector<render::Image> panels = {grasp_picture(repo, layers, src, size_px, "source " + src.object_id, &frame),
                                       grasp_picture(repo, layers, x, size_px, "target " + x.object_id, &frame)};
  return render::add_caption(render::tile(panels, 2), intent_caption(src, x));
}

render::Image transfer_picture(repo::Repository& repo, const ink::HandLayers& layers, const ink::Interaction& x,
                               int size_px, int shapes) {
  require_transferred(x);
  require(shapes >= 1, "at least one path shape is needed");
  const ink::Interaction src = repo.load_interaction(x.provenance.source_interaction);
  const oak::Object src_obj = repo.load_object(src.object_id);
  const oak::Object tgt_obj = repo.load_object(x.object_id);
  const learn::DeepSdf model = load_category_model(repo, tgt_obj.category);
  // The path and mapping as the transfer used them (its recorded options).
  learn::PathOptions po;
  tink::MappingOptions mo;
  const json& s = x.provenance.settings;
  if (s.contains("options") && s["options"].is_object()) {
    const json& o = s["options"];
    if (o.contains("path") && o["path"].is_object()) {
      po.count = o["path"].value("count", po.count);
      po.reconstruct.resolution = o["path"].value("resolution", po.reconstruct.resolution);
      po.reconstruct.coarse_step = o["path"].value("coarse_step", po.reconstruct.coarse_step);
    }
    if (o.contains("mapping") && o["mapping"].is_object()) {
      mo.icp_iterations = o["mapping"].value("icp_iterations", mo.icp_iterations);
      mo.surface_samples = o["mapping"].value("surface_samples", mo.surface_samples);
      mo.seed = o["mapping"].value("seed", mo.seed);
    }
  }
  if (auto mc = repo.find_mapped_contact(x.id)) mo.method = tink::parse_mapping_method(mc->method);
  po.cache_dir = (fs::path(repo.root()) / "cache").string();
  po.reconstruct.threads = 1;
  const learn::ShapePath path = learn::interpolation_path(model, latent_code(repo, model, src.object_id),
                                                          latent_code(repo, model, x.object_id), po);

  const ink::ContactMap src_map = ink::interaction_contact(layers, src, src_obj.mesh);
  const tink::ContactPoints src_points = tink::contact_points(src_obj.mesh, src_map);
  // One frame for every panel (both grasps and the path), so sizes compare.
  const geom::Mesh src_hand = ink::hand_mesh(layers.get(src.hand.side), src.hand);
  const geom::Mesh tgt_hand = ink::hand_mesh(layers.get(x.hand.side), x.hand);
  const render::Sphere frame = render::bounding_sphere({&src_obj.mesh, &tgt_obj.mesh, &src_hand, &tgt_hand});
  std::vector<render::Image> panels = {grasp_picture(repo, layers, src, size_px, "source " + src.object_id, &frame)};
  const int n = int(path.meshes.size());
  for (int k = 0; k < shapes; ++k) {
    const int idx = shapes == 1 ? n / 2 : int(std::lround(double(k) * (n - 1) / (shapes - 1)));
    // The source contact carried along the path up to shape idx.
    const std::vector<geom::Mesh> prefix(path.meshes.begin(), path.meshes.begin() + idx);
    const tink::ContactPoints mapped = tink::map_contact(src_points, src_obj.mesh, prefix, path.meshes[std::size_t(idx)], mo);
    char title[64];
    std::snprintf(title, sizeof title, "path w=%.2f", path.weights[std::size_t(idx)]);
    panels.push_back(mesh_picture(path.meshes[std::size_t(idx)], vertex_contactness(path.meshes[std::size_t(idx)], mapped),
                                  nullptr, size_px, title, &frame));
  }
  panels.push_back(grasp_picture(repo, layers, x, size_px, "target " + x.object_id, &frame));
  return render::add_caption(render::tile(panels, int(panels.size())), intent_caption(src, x));
}

}  // namespace oakink::pipeline
