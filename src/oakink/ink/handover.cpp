#include "oakink/ink/handover.hpp"

#include <cstdio>
#include <limits>

#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/geom/winding.hpp"

namespace oakink::ink {

std::string HandoverCheck::summary() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s: closest distance %.1f mm%s.", hands_touch ? "hands touch" : "hands apart",
                min_distance_m * 1000.0, interpenetrating ? ", one hand inside the other" : "");
  return buf;
}

HandoverCheck check_hands_apart(const geom::Mesh& giver_hand, const geom::Mesh& receiver_hand,
                                const HandoverCheckOptions& options) {
  require(!giver_hand.empty() && !receiver_hand.empty(), "check_hands_apart: empty hand mesh");
  geom::validate(giver_hand, "giver hand");
  geom::validate(receiver_hand, "receiver hand");
  const geom::Bvh giver_bvh(giver_hand);
  const geom::Bvh receiver_bvh(receiver_hand);
  HandoverCheck c;
  c.min_distance_m = std::numeric_limits<double>::infinity();
  for (int v = 0; v < receiver_hand.num_vertices(); ++v) {
    const double d = giver_bvh.closest_point(receiver_hand.vertex(v), c.min_distance_m).distance;
    if (d < c.min_distance_m) c.min_distance_m = d, c.receiver_vertex = v;
  }
  for (int v = 0; v < giver_hand.num_vertices(); ++v) {
    const double d = receiver_bvh.closest_point(giver_hand.vertex(v), c.min_distance_m).distance;
    if (d < c.min_distance_m) c.min_distance_m = d, c.giver_vertex = v, c.receiver_vertex = -1;
  }
  // Surfaces farther apart than the clearance: either one hand lies wholly inside the other
  // or they are disjoint, so one vertex of each decides (and only if their boxes overlap).
  geom::AABB gb = giver_bvh.bounds(), rb = receiver_bvh.bounds();
  const bool overlap = (gb.min.array() <= rb.max.array()).all() && (rb.min.array() <= gb.max.array()).all();
  if (overlap && c.min_distance_m >= options.clearance_m) {
    // Exact winding numbers at one point each: O(#F), cheaper than building the fast tree.
    c.interpenetrating = geom::winding_number_exact(giver_hand, receiver_hand.vertex(0)) > 0.5 ||
                         geom::winding_number_exact(receiver_hand, giver_hand.vertex(0)) > 0.5;
  }
  c.hands_touch = c.interpenetrating || c.min_distance_m < options.clearance_m;
  return c;
}

HandoverCheck check_handover(const HandLayers& layers, const Interaction& giver, const Interaction& receiver,
                             const HandoverCheckOptions& options) {
  const std::string ids = "handover ('" + giver.id + "', '" + receiver.id + "')";
  require(giver.intent == Intent::HandOut, ids + ": the giver's intent is " + intent_name(giver.intent) +
                                               ", expected hand-out");
  require(receiver.intent == Intent::Receive, ids + ": the receiver's intent is " + intent_name(receiver.intent) +
                                                  ", expected receive");
  require(giver.object_id == receiver.object_id, ids + ": the two grasps are on different objects (" +
                                                     giver.object_id + ", " + receiver.object_id + ")");
  return check_hands_apart(hand_mesh(layers.get(giver.hand.side), giver.hand),
                           hand_mesh(layers.get(receiver.hand.side), receiver.hand), options);
}

}  // namespace oakink::ink
