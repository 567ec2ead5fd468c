#pragma once
// Temporal smoothing (the paper's post-processing, supplementary B): a Rauch-Tung-Striebel
// smoother (the Kalman filter run forwards, then the backward pass) with a constant-velocity
// model, for the hand's parameter tracks and the MoCap object poses.
#include <vector>

#include "oakink/annotate/mocap.hpp"

namespace oakink::annotate {

// Scalar RTS smoother, in place on x[0..n): constant velocity driven by white acceleration
// of standard deviation `accel` (units / s^2), measurements with standard deviation `meas`.
void rts_smooth(std::vector<double>& x, double dt, double meas, double accel);

// Standard deviations of the object's MoCap pose (per frame) and of its motion.
struct ObjectSmoothing {
  double meas_t_m = 0.0005, meas_r_rad = 0.01;  // per-frame pose noise (m, rad)
  double accel_t = 3.0, accel_r = 10.0;         // m/s^2, rad/s^2
};
// Smooths the translation and the rotation (as rotation vectors relative to the first good
// frame) of a sequence of object poses in place.
void smooth_object_poses(std::vector<ObjectPoseFrame>& poses, double fps, const ObjectSmoothing& options = {});

}  // namespace oakink::annotate
