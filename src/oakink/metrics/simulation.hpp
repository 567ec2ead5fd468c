#pragma once
// Simulation displacement (Bullet, kept private): the hand is a static concave triangle mesh,
// the object a dynamic rigid body made of convex parts, under gravity for a fixed number of
// steps; the metric is how far the object's centre of mass moved.
#include <memory>

#include "oakink/geom/mesh.hpp"
#include "oakink/metrics/convex_decomposition.hpp"

namespace oakink::metrics {

// Defaults are the OakInk / ObMan evaluation settings (pybullet).
struct SimulationOptions {
  // m/s^2. +y as in the reference scripts (pybullet setGravity(0, 9.8, 0)): their hands and
  // objects live in a camera-like frame whose y axis points down. Set (0, 0, -9.8) for a
  // z-up world.
  geom::Vec3 gravity = geom::Vec3(0, 9.8, 0);
  double time_step_s = 1.0 / 240;
  int steps = 35;
  int solver_iterations = 150;
  double object_mass_kg = 1;
  // Bullet combines two bodies' friction by their product (clamped at 10) and restitution by
  // their product: 3 x 3 -> 9, 0.5 x 0 -> 0.
  double object_friction = 3, hand_friction = 3;
  double object_restitution = 0.5, hand_restitution = 0;
  // Collision margin of both shapes (m); Bullet's own default, 4 cm, is far too coarse here.
  double collision_margin_m = 0.001;
  // Two departures from the reference's pybullet world, both on by default because a static
  // hand squeezing an object makes opposing contacts that no impulse can satisfy: without
  // them Bullet's impulses grow with every one of the 150 iterations (to ~80 N s per step for
  // a 1 kg ball held by two plates) and a 3-degree error in a contact normal throws the
  // object centimetres. Set both to 0 / false for the reference's behaviour.
  // Constraint force mixing (Bullet's global CFM): bounds the impulses of conflicting contacts.
  double constraint_force_mixing = 1e-3;
  // Contact normals on the hand's internal triangle edges are corrected to the face normals
  // (Bullet's btAdjustInternalEdgeContacts), as if the hand surface were smooth there.
  bool smooth_internal_edges = true;
  // Skip hand triangles that lie beyond one of an object part's face planes (farther than both
  // margins and the contact threshold) before Bullet's per-triangle GJK. Exact: the same
  // contacts, bit for bit, as Bullet's own convex-concave algorithm (false).
  bool cull_separated_triangles = true;
};

struct SimulationResult {
  double displacement_cm = 0;  // distance the object's centre of mass moved
  double rotation_deg = 0;     // angle the object turned
  geom::Vec3 com_start = geom::Vec3::Zero(), com_end = geom::Vec3::Zero();  // m
  int hand_triangles = 0;      // triangles of the hand's collision mesh
  // Where the time goes (with cull_separated_triangles; 0 otherwise), summed over the steps:
  // hand triangles inside an object part's box, those of them that reached Bullet's GJK / EPA
  // after the exact culling, and the contact points Bullet kept after the last step.
  long triangles_in_boxes = 0, triangle_tests = 0;
  int contact_points = 0;
  double time_ms = 0;
};

// The object's rigid body, built once; each simulate() runs in a fresh Bullet world, so results
// are deterministic (same input, same output) and calls are thread-safe.
class GraspSimulator {
 public:
  // \pre object.parts non-empty; object.inertia_per_kg symmetric positive definite
  explicit GraspSimulator(const ConvexDecomposition& object, const SimulationOptions& options = {});
  ~GraspSimulator();
  GraspSimulator(GraspSimulator&&) noexcept;
  GraspSimulator& operator=(GraspSimulator&&) noexcept;
  // Simulates the object in the static hand (posed vertices and faces, m; need not be closed).
  // A hand without faces leaves the object in free fall.
  SimulationResult simulate(const geom::Mesh& hand) const;
  const SimulationOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Free-fall displacement (cm) of Bullet's semi-implicit Euler integrator after `steps` steps:
// |g| dt^2 n (n + 1) / 2 (10.72 cm for the defaults; the continuous 0.5 g t^2 is 10.42 cm).
double free_fall_displacement_cm(const SimulationOptions& options = {});

// One-off: decomposes the closed object and simulates it in the hand.
double simulation_displacement_cm(const geom::Mesh& hand, const geom::Mesh& closed_object,
                                  const SimulationOptions& options = {},
                                  const ConvexDecompositionOptions& decomposition = {});

}  // namespace oakink::metrics
