#pragma once
// Hand-object contact: is any hand vertex on (or in) the object?
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::metrics {

// Default contact threshold (m): a hand vertex within 5 mm of the object surface, or inside
// it, touches the object (the ObMan-style tolerance for meshes that do not touch exactly).
inline constexpr double kContactThresholdM = 0.005;

// True when some signed distance (m, negative inside) is below threshold_m.
bool in_contact(const Eigen::VectorXd& signed_distances, double threshold_m = kContactThresholdM);

// One-off: is any hand vertex within threshold_m of the object (winding-number sign)?
bool hand_in_contact(const geom::Mesh& hand, const geom::Mesh& object, double threshold_m = kContactThresholdM);

// Fraction of grasps in contact (0 for an empty set).
double contact_ratio(const std::vector<bool>& in_contact);

}  // namespace oakink::metrics
