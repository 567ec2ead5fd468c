#pragma once
// Points under a posed hand's skin: the other direction of the penetration term (paper eq. 6
// counts hand vertices inside the object). Hand vertices alone miss a thin handle or rim that
// passes between them, which the intersection volume counts; the object's surface samples
// lying inside the hand are what a refinement pushes out to remove it (issue 18).
//
// depth(q) = sum_k w_k (q - v_k).n_k / sum_k w_k over the hand vertices v_k within d_1 + 6 mm
// of q (d_1: the nearest one's distance), w_k = exp(-(|q - v_k|^2 - d_1^2) / s^2), s = 2 mm,
// n_k the hand's area-weighted vertex normals. The nearest vertices decide (a vertex far round
// a curved finger would read a point just outside as inside), and the value does not jump
// where the nearest vertex changes, as GrabNet's o2h (the sign of the nearest vertex alone)
// does: a Levenberg-Marquardt solve stalled on that jump.
#include <utility>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::hand {

struct InsidePoint {
  int index = 0;       // row of the queried points
  double depth = 0;    // m, negative: under the hand's skin
  // d depth / d v_k for each hand vertex k it depends on (the normals held fixed); empty
  // unless derivatives were asked for.
  std::vector<std::pair<int, geom::Vec3>> d_vertex;
};

// The points (#P by 3, m) that lie inside the posed hand (#V vertices, faces of the model),
// with their depths. Points outside the hand's box + 1 cm, or outside by more than s along
// the nearest vertex's normal, are skipped before the neighbourhood query.
// \pre hand.V finite and non-empty, hand.F indexing it
std::vector<InsidePoint> points_inside_hand(const geom::Mesh& hand, const geom::MatX3d& points,
                                            bool derivatives = false);

}  // namespace oakink::hand
