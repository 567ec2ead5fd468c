#pragma once
// The honest check of a grasp whose metrics decided among candidates (bench_synth_quality,
// bench_repo_sturdiness): the hand simulated again moved `shift_m` along x, y and z in turn.
// The simulation is chaotic for a marginal grasp (1 um can turn 1.9 cm into 5.7 cm), so the
// pass rate of the moved hands says how much of a stored one is luck.
#include <cmath>

#include "oakink/geom/mesh.hpp"
#include "oakink/metrics/evaluator.hpp"

namespace oakink::bench {

struct MovedCheck {
  double passing = 0;          // share of the three moved hands passing the filter (0..1)
  double displacement_cm = 0;  // mean simulation displacement of the three
};

inline MovedCheck moved_check(const metrics::GraspEvaluator& evaluator, const geom::Mesh& hand, double shift_m) {
  MovedCheck c;
  for (int axis = 0; axis < 3; ++axis) {
    geom::Mesh moved = hand;
    moved.V.col(axis).array() += shift_m;
    const metrics::GraspMetrics m = evaluator.evaluate(moved);
    c.passing += metrics::passes_filter(m) / 3.0;
    c.displacement_cm += (std::isfinite(m.sim_displacement_cm) ? m.sim_displacement_cm : 0.0) / 3.0;
  }
  return c;
}

}  // namespace oakink::bench
