#pragma once
// Grasp quality metrics of the OakInk paper (Sec. 5, Tab. 3): penetration depth, solid
// intersection volume, simulation displacement, contact. A GraspEvaluator preprocesses one
// object once (signed distance, watertight copy, voxels, convex decomposition) and then
// evaluates many hands; evaluate_grasp() is the one-off call.
#include <memory>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/geom/watertight.hpp"
#include "oakink/metrics/contact.hpp"
#include "oakink/metrics/convex_decomposition.hpp"
#include "oakink/metrics/intersection.hpp"
#include "oakink/metrics/penetration.hpp"
#include "oakink/metrics/simulation.hpp"

namespace oakink::metrics {

// How the object collides in the simulation.
enum class ObjectCollision {
  ConvexDecomposition,  // convex_decomposition (default; faithful for concave objects)
  ConvexHull,           // the object's single convex hull (fills cavities; for comparison)
};

struct MetricsOptions {
  PenetrationMethod penetration = PenetrationMethod::SurfaceDistance;  // ObMan's variant
  IntersectionOptions intersection;          // OakInk: 128 voxels along the longest side
  double contact_threshold_m = kContactThresholdM;  // 5 mm
  bool simulate = true;                      // false: sim_displacement_cm is NaN
  SimulationOptions simulation;              // OakInk's pybullet settings, gravity +y
  ObjectCollision collision = ObjectCollision::ConvexDecomposition;
  ConvexDecompositionOptions decomposition;
  // Close the hand's holes (the MANO wrist) with close_holes_fan before the volume test.
  bool close_hand_holes = true;
  // Used when the object is not watertight (a scan): penetration and contact still use the
  // scan itself (winding-number sign); volume and simulation use the watertight copy.
  geom::WatertightOptions watertight;
};

struct GraspMetrics {
  double penetration_depth_cm = 0;     // deepest hand vertex inside the object (0 if none)
  double intersection_volume_cm3 = 0;  // object solid inside the closed hand
  double sim_displacement_cm = 0;      // centre-of-mass motion in the simulation (NaN if off)
  bool in_contact = false;             // a hand vertex within contact_threshold_m or inside
  int inside_vertices = 0;             // hand vertices inside the object
  double min_distance_cm = 0;          // smallest signed vertex distance (negative inside;
                                       // beyond the threshold it is a lower bound)
  double sim_rotation_deg = 0;         // angle the object turned in the simulation
  // Time spent on this grasp (ms).
  double penetration_ms = 0, volume_ms = 0, simulation_ms = 0, total_ms = 0;
  std::string summary() const;
};

// The automatic filter of the repository (docs/build-repo.md): in contact, penetration depth
// and simulation displacement within their limits (cm; a displacement not computed passes).
struct FilterLimits {
  double max_penetration_cm = 0.5;
  double max_displacement_cm = 2.0;
};
bool passes_filter(const GraspMetrics& m, const FilterLimits& limits = {});
// How candidates of a grasp are ranked (lower is better): displacement, intersection volume
// and penetration depth, each over its OakInk-Shape figure (0.94 cm, 0.62 cm^3, 0.11 cm;
// paper Tab. 3), summed; candidate_score adds 1000 when the filter fails.
double quality_score(const GraspMetrics& m);
double candidate_score(const GraspMetrics& m, const FilterLimits& limits = {});

// What the preprocessing of the object did.
struct ObjectPreprocessReport {
  bool input_watertight = false;    // the object was closed already (no watertight copy made)
  int volume_voxels = 0;            // solid voxels of the volume grid
  double volume_pitch_m = 0;
  ConvexDecompositionReport decomposition;
  double proximity_ms = 0, watertight_ms = 0, voxelize_ms = 0, decomposition_ms = 0, total_ms = 0;
  std::string summary() const;
};

class GraspEvaluator {
 public:
  // \pre object has at least one face and passes geom::validate
  explicit GraspEvaluator(const geom::Mesh& object, const MetricsOptions& options = {});
  ~GraspEvaluator();
  GraspEvaluator(GraspEvaluator&&) noexcept;
  GraspEvaluator& operator=(GraspEvaluator&&) noexcept;

  // Metrics of one posed hand (vertices and faces in the object's frame, m). Thread-safe.
  GraspMetrics evaluate(const geom::Mesh& hand) const;
  // Many hands, on `threads` threads (0: all cores); results in input order, identical to
  // evaluating them one by one.
  std::vector<GraspMetrics> evaluate(const std::vector<geom::Mesh>& hands, int threads = 0) const;

  const MetricsOptions& options() const;
  const ObjectPreprocessReport& report() const;
  const geom::Mesh& closed_object() const;           // the object, or its watertight copy
  const ConvexDecomposition& collision_object() const;  // the simulated rigid body

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-off: preprocesses the object and evaluates one hand.
GraspMetrics evaluate_grasp(const geom::Mesh& hand, const geom::Mesh& object, const MetricsOptions& options = {});

// Statistics over a set of grasps, as the paper's Tab. 3 reports them.
struct MetricsSummary {
  int grasps = 0;
  double penetration_depth_cm_mean = 0;
  double intersection_volume_cm3_mean = 0;
  double sim_displacement_cm_mean = 0, sim_displacement_cm_std = 0;  // over simulated grasps
  double contact_ratio = 0;                                            // fraction in contact
  double time_ms_mean = 0;
  std::string summary() const;
};
MetricsSummary summarize(const std::vector<GraspMetrics>& metrics);

}  // namespace oakink::metrics
