#include "oakink/metrics/evaluator.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/metrics/close_holes.hpp"

namespace oakink::metrics {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

std::string GraspMetrics::summary() const {
  char buf[384];
  std::snprintf(buf, sizeof buf,
                "penetration %.3f cm (%d vertices inside), intersection %.3f cm^3, simulation "
                "displacement %.3f cm (turned %.1f deg), %s; %.1f ms (penetration %.1f, volume %.1f, "
                "simulation %.1f).",
                penetration_depth_cm, inside_vertices, intersection_volume_cm3, sim_displacement_cm,
                sim_rotation_deg, in_contact ? "in contact" : "no contact", total_ms, penetration_ms,
                volume_ms, simulation_ms);
  return buf;
}

bool passes_filter(const GraspMetrics& m, const FilterLimits& limits) {
  return m.in_contact && m.penetration_depth_cm <= limits.max_penetration_cm &&
         !(m.sim_displacement_cm > limits.max_displacement_cm);
}

double quality_score(const GraspMetrics& m) {
  const double disp = std::isfinite(m.sim_displacement_cm) ? m.sim_displacement_cm : 0.0;
  return disp / 0.94 + m.intersection_volume_cm3 / 0.62 + m.penetration_depth_cm / 0.11;
}

double candidate_score(const GraspMetrics& m, const FilterLimits& limits) {
  return (passes_filter(m, limits) ? 0.0 : 1000.0) + quality_score(m);
}

std::string ObjectPreprocessReport::summary() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "object %s; volume grid %d solid voxels at %.2f mm; preprocessing %.0f ms (signed "
                "distance %.0f, watertight %.0f, voxels %.0f, collision shape %.0f). ",
                input_watertight ? "watertight" : "made watertight", volume_voxels, volume_pitch_m * 1e3,
                total_ms, proximity_ms, watertight_ms, voxelize_ms, decomposition_ms);
  return std::string(buf) + "Collision shape: " + decomposition.summary();
}

struct GraspEvaluator::Impl {
  MetricsOptions options;
  ObjectPreprocessReport report;
  std::unique_ptr<ObjectProximity> proximity;
  geom::Mesh closed;
  std::unique_ptr<SolidIntersection> intersection;
  ConvexDecomposition collision;
  std::unique_ptr<GraspSimulator> simulator;
};

GraspEvaluator::GraspEvaluator(const geom::Mesh& object, const MetricsOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const auto t0 = Clock::now();
  require(!object.empty(), "GraspEvaluator: the object mesh has no faces.");
  require(options.contact_threshold_m >= 0, "GraspEvaluator: contact_threshold_m must be >= 0.");
  geom::validate(object, "object mesh");
  auto& m = *impl_;
  m.options = options;
  auto& rep = m.report;

  auto t = Clock::now();
  m.proximity = std::make_unique<ObjectProximity>(object);
  rep.proximity_ms = ms_since(t);

  t = Clock::now();
  const auto topology = geom::check_topology(object);
  rep.input_watertight = topology.watertight && topology.oriented;
  if (rep.input_watertight) {
    m.closed = object;
    if (geom::signed_volume(m.closed) < 0) geom::flip_faces(m.closed);
  } else {
    m.closed = geom::make_watertight(object, options.watertight);
  }
  rep.watertight_ms = ms_since(t);

  t = Clock::now();
  m.intersection = std::make_unique<SolidIntersection>(m.closed, options.intersection);
  rep.volume_voxels = int(m.intersection->voxels().count());
  rep.volume_pitch_m = m.intersection->voxels().pitch;
  rep.voxelize_ms = ms_since(t);

  if (options.simulate) {
    t = Clock::now();
    m.collision = options.collision == ObjectCollision::ConvexDecomposition
                      ? convex_decomposition(m.closed, options.decomposition)
                      : single_convex_hull(m.closed, options.decomposition);
    rep.decomposition = m.collision.report;
    m.simulator = std::make_unique<GraspSimulator>(m.collision, options.simulation);
    rep.decomposition_ms = ms_since(t);
  }
  rep.total_ms = ms_since(t0);
}

GraspEvaluator::~GraspEvaluator() = default;
GraspEvaluator::GraspEvaluator(GraspEvaluator&&) noexcept = default;
GraspEvaluator& GraspEvaluator::operator=(GraspEvaluator&&) noexcept = default;

const MetricsOptions& GraspEvaluator::options() const { return impl_->options; }
const ObjectPreprocessReport& GraspEvaluator::report() const { return impl_->report; }
const geom::Mesh& GraspEvaluator::closed_object() const { return impl_->closed; }
const ConvexDecomposition& GraspEvaluator::collision_object() const { return impl_->collision; }

GraspMetrics GraspEvaluator::evaluate(const geom::Mesh& hand) const {
  const auto t0 = Clock::now();
  const auto& m = *impl_;
  const auto& o = m.options;
  require(hand.num_vertices() > 0, "GraspEvaluator::evaluate: the hand mesh has no vertices.");
  geom::validate(hand, "hand mesh");
  GraspMetrics g;

  auto t = Clock::now();
  const Eigen::VectorXd sd = m.proximity->signed_distances(hand.V, o.contact_threshold_m);
  const auto pen = m.proximity->penetration(hand.V, sd, o.penetration);
  g.penetration_depth_cm = pen.depth_cm;
  g.inside_vertices = pen.inside_vertices;
  g.in_contact = in_contact(sd, o.contact_threshold_m);
  g.min_distance_cm = 100.0 * sd.minCoeff();
  g.penetration_ms = ms_since(t);

  t = Clock::now();
  if (hand.num_faces() > 0)
    g.intersection_volume_cm3 = m.intersection->volume_cm3(o.close_hand_holes ? close_holes_fan(hand) : hand);
  g.volume_ms = ms_since(t);

  t = Clock::now();
  if (m.simulator) {
    const auto sim = m.simulator->simulate(hand);
    g.sim_displacement_cm = sim.displacement_cm;
    g.sim_rotation_deg = sim.rotation_deg;
  } else {
    g.sim_displacement_cm = std::numeric_limits<double>::quiet_NaN();
  }
  g.simulation_ms = ms_since(t);
  g.total_ms = ms_since(t0);
  return g;
}

std::vector<GraspMetrics> GraspEvaluator::evaluate(const std::vector<geom::Mesh>& hands, int threads) const {
  std::vector<GraspMetrics> out(hands.size());
  if (threads <= 0) threads = hardware_threads();
  threads = int(std::min<std::size_t>(std::size_t(threads), std::max<std::size_t>(hands.size(), 1)));
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (std::size_t i; (i = next++) < hands.size();) {
      try {
        out[i] = evaluate(hands[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = hands.size();
      }
    }
  };
  if (threads == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int i = 0; i < threads; ++i) pool.emplace_back(work);
    for (auto& th : pool) th.join();
  }
  if (error) std::rethrow_exception(error);
  return out;
}

GraspMetrics evaluate_grasp(const geom::Mesh& hand, const geom::Mesh& object, const MetricsOptions& options) {
  return GraspEvaluator(object, options).evaluate(hand);
}

std::string MetricsSummary::summary() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%d grasps: penetration %.3f cm, intersection volume %.3f cm^3, simulation displacement "
                "%.3f +- %.3f cm, contact ratio %.3f; %.1f ms per grasp.",
                grasps, penetration_depth_cm_mean, intersection_volume_cm3_mean, sim_displacement_cm_mean,
                sim_displacement_cm_std, contact_ratio, time_ms_mean);
  return buf;
}

MetricsSummary summarize(const std::vector<GraspMetrics>& metrics) {
  MetricsSummary s;
  s.grasps = int(metrics.size());
  if (metrics.empty()) return s;
  double sim_sum = 0, sim_sq = 0;
  int sim_n = 0, contacts = 0;
  for (const auto& g : metrics) {
    s.penetration_depth_cm_mean += g.penetration_depth_cm;
    s.intersection_volume_cm3_mean += g.intersection_volume_cm3;
    s.time_ms_mean += g.total_ms;
    contacts += g.in_contact;
    if (std::isfinite(g.sim_displacement_cm)) {
      sim_sum += g.sim_displacement_cm;
      sim_sq += g.sim_displacement_cm * g.sim_displacement_cm;
      ++sim_n;
    }
  }
  const double n = double(metrics.size());
  s.penetration_depth_cm_mean /= n;
  s.intersection_volume_cm3_mean /= n;
  s.time_ms_mean /= n;
  s.contact_ratio = contacts / n;
  if (sim_n > 0) {
    s.sim_displacement_cm_mean = sim_sum / sim_n;
    // Population standard deviation (numpy's default, as the reference scripts use).
    s.sim_displacement_cm_std = std::sqrt(std::max(0.0, sim_sq / sim_n - s.sim_displacement_cm_mean * s.sim_displacement_cm_mean));
  } else {
    s.sim_displacement_cm_mean = s.sim_displacement_cm_std = std::numeric_limits<double>::quiet_NaN();
  }
  return s;
}

}  // namespace oakink::metrics
