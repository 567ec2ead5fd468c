#pragma once
// Handover pairs: the receiving hand must not touch the giving hand.
#include <string>

#include "oakink/geom/mesh.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/ink/posed_hand.hpp"

namespace oakink::ink {

struct HandoverCheckOptions {
  // Hands closer than this touch (the usual 5 mm contact tolerance for meshes that never
  // touch exactly, as in metrics::kContactThresholdM).
  double clearance_m = 0.005;
};

struct HandoverCheck {
  bool hands_touch = false;     // closer than the clearance, or one inside the other
  bool interpenetrating = false;  // a vertex of one hand lies inside the other (winding number)
  double min_distance_m = 0;    // smallest vertex-to-surface distance, both directions (m)
  int receiver_vertex = -1;     // the receiver vertex that is closest to the giver (-1 if the giver's vertex is)
  int giver_vertex = -1;        // the giver vertex that is closest to the receiver (-1 if the receiver's vertex is)
  std::string summary() const;  // one sentence
};

// Distance test between two posed hand meshes: a BVH over each, every vertex of one hand
// against the other's surface, plus a winding-number inside test for interpenetration.
// \pre both meshes non-empty and valid
HandoverCheck check_hands_apart(const geom::Mesh& giver_hand, const geom::Mesh& receiver_hand,
                                const HandoverCheckOptions& options = {});

// The same for two interactions. \pre giver is HandOut, receiver is Receive, same object id
// (InvalidInputError naming both ids otherwise).
HandoverCheck check_handover(const HandLayers& layers, const Interaction& giver, const Interaction& receiver,
                             const HandoverCheckOptions& options = {});

}  // namespace oakink::ink
