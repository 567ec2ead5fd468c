#include "oakink/pipeline/metrics_batch.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/ink/contact.hpp"

namespace oakink::pipeline {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

std::string MetricsBatchReport::summary() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%d interactions measured, %d skipped (metrics already stored), %.1f s", computed,
                skipped, seconds);
  return buf;
}

metrics::MetricsOptions repository_metrics_options() {
  metrics::MetricsOptions o;
  o.simulation.gravity = geom::Vec3(0, 0, -9.8);
  return o;
}

ink::QualityMetrics to_quality(const metrics::GraspMetrics& m) {
  ink::QualityMetrics q;
  // A quantity that was not computed (NaN: simulation off) is left out rather than stored
  // as a number that JSON cannot hold.
  auto set = [&q](const char* name, double value, const char* unit) {
    if (std::isfinite(value)) q.set(name, value, unit);
  };
  set("penetration_depth", m.penetration_depth_cm, "cm");
  set("intersection_volume", m.intersection_volume_cm3, "cm3");
  if (std::isfinite(m.sim_displacement_cm)) {
    set("sim_displacement", m.sim_displacement_cm, "cm");
    set("sim_rotation", m.sim_rotation_deg, "deg");
  }
  set("in_contact", m.in_contact ? 1.0 : 0.0, "");
  set("min_distance", m.min_distance_cm, "cm");
  return q;
}

std::string metrics_method(const metrics::MetricsOptions& o, const std::string& model) {
  char buf[512];
  const auto& g = o.simulation.gravity;
  std::snprintf(buf, sizeof buf,
                "oakink.metrics/1 hand=%s penetration=%s volume_resolution=%d volume_pitch_m=%g contact_m=%g "
                "simulate=%s gravity=(%g,%g,%g) steps=%d collision=%s",
                model.c_str(),
                o.penetration == metrics::PenetrationMethod::SurfaceDistance ? "surface-distance"
                                                                             : "nearest-object-vertex",
                o.intersection.resolution, o.intersection.pitch_m, o.contact_threshold_m, o.simulate ? "on" : "off",
                g.x(), g.y(), g.z(), o.simulation.steps,
                o.collision == metrics::ObjectCollision::ConvexDecomposition ? "convex-decomposition"
                                                                             : "convex-hull");
  return buf;
}

void store_measurement(repo::Transaction& tx, const std::string& interaction_id, const ink::ContactMap& contact,
                       const metrics::GraspMetrics& m, const std::string& method, const std::string& now) {
  tx.store_contact(interaction_id, contact, "paper");
  ink::QualityMetrics q = to_quality(m);
  q.computed_at = now;
  q.method = method;
  tx.set_quality(interaction_id, q);
}

MetricsBatchReport compute_metrics(repo::Repository& repo, const MetricsBatchOptions& options) {
  require(repo.writable(), "compute_metrics: the repository is open read-only");
  const auto t0 = std::chrono::steady_clock::now();
  MetricsBatchReport report;
  // The interactions to measure, grouped by object (first-seen order).
  std::vector<ink::Interaction> all;
  if (options.ids.empty()) {
    all = repo.find_interactions();
  } else {
    all.reserve(options.ids.size());
    for (const auto& id : options.ids) all.push_back(repo.load_interaction(id));  // ConsistencyError if unknown
  }
  std::vector<std::string> order;
  std::map<std::string, std::vector<ink::Interaction>> by_object;
  for (auto& x : all) {
    if (x.quality && !options.recompute) {
      ++report.skipped;
      continue;
    }
    auto [it, fresh] = by_object.try_emplace(x.object_id);
    if (fresh) order.push_back(x.object_id);
    it->second.push_back(std::move(x));
  }
  std::size_t total = 0;
  for (const auto& [id, xs] : by_object) total += xs.size();
  if (total == 0) {
    report.seconds = seconds_since(t0);
    return report;
  }
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(options.model);
  const std::string method = metrics_method(options.metrics, options.model);
  Progress progress("metrics", total, options.progress);
  for (const std::string& object_id : order) {
    const auto& xs = by_object[object_id];
    const oak::Object object = repo.load_object(object_id);
    auto t = std::chrono::steady_clock::now();
    const metrics::GraspEvaluator evaluator(object.mesh, options.metrics);
    report.preprocess_seconds += seconds_since(t);
    t = std::chrono::steady_clock::now();
    std::vector<geom::Mesh> hands;
    hands.reserve(xs.size());
    for (const auto& x : xs) hands.push_back(ink::hand_mesh(layers.get().get(x.hand.side), x.hand));
    const std::vector<metrics::GraspMetrics> m = evaluator.evaluate(hands, options.threads);
    report.evaluate_seconds += seconds_since(t);
    // One transaction per object: an interrupted run keeps the objects it finished.
    repo::Transaction tx(repo);
    const std::string now = repo::utc_now();
    for (std::size_t i = 0; i < xs.size(); ++i) {
      t = std::chrono::steady_clock::now();
      const ink::ContactMap contact = ink::interaction_contact(layers.get(), xs[i], object.mesh);
      report.contact_seconds += seconds_since(t);
      store_measurement(tx, xs[i].id, contact, m[i], method, now);
    }
    tx.commit();
    report.computed += int(xs.size());
    ++report.objects;
    progress.advance(xs.size(), object_id);
  }
  progress.finish();
  report.seconds = seconds_since(t0);
  return report;
}

}  // namespace oakink::pipeline
