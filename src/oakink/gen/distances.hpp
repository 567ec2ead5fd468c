#pragma once
// The hand-to-object (and hand-to-giver) distances RefineNet reads between iterations
// (GENERATION.md section 1: `h2o` = unsigned distance from each hand vertex to its nearest
// object point, GN:grabnet/tools/train_tools.py#L20-85; HoverGen's `h2h` to the nearest
// giver-hand vertex, OGG refine_handover_net.py), computed with the hand layer and the geom
// k-d tree. One distance per vertex of the layer's model: 778 for MANO (what the reference
// checkpoints read), 1,754 for the open hand (a RefineNet with
// RefineNetConfig::hand_vertices = 1,754, trained on it).
//
// The meaning of `transl` differs between the two checkpoint families (GENERATION.md section 1
// "MANO conventions"), so it is chosen explicitly:
//   GrabNet: verts = LBS(pose, betas = 0) + transl (smplx MANO).
//   OakInk:  verts = LBS - J_4 + transl, i.e. centred on joint 9 of the 21 keypoints (SNAP
//            order), MANO joint 4, the middle-finger MCP (manotorch center_idx = 9).
// Both: right hand, flat hand mean, full 45-D axis-angle, zero shape (inference).
#include <memory>

#include "oakink/gen/networks.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::gen {

enum class TranslConvention { GrabNet, OakInk };
const char* convention_name(TranslConvention c);  // "grabnet", "oakink"

// The raw translation of a hand whose networks' translation follows `convention`, so that
// verts = LBS(pose, shape) + raw (as ink::pose_hand and `oakink hand forward` read `tsl`):
// GrabNet: raw = transl; OakInk: raw = transl - J_4(pose, shape) (the posed middle-finger MCP).
Eigen::Vector3d raw_translation(const hand::HandLayer& layer, const HandParams& hand, TranslConvention convention);
// The same from the hand already posed with zero translation (its joints), without posing it again.
Eigen::Vector3d raw_translation(const hand::HandOutput& posed_at_origin, const HandParams& hand, TranslConvention convention);

// A HandDistanceFn over a hand layer, an object's points and optionally a giver's hand.
// Copy it into RefineNet::refine as the distance function (it is copyable and holds the trees).
class MeshHandDistances {
 public:
  // object_points: #N x 3 in the object frame (m), e.g. PreparedObject::points; giver_vertices:
  // #V x 3 (HoverGen; #V = layer.num_vertices()) or empty. The layer must outlive this object.
  // \pre #N >= 1; the giver has the layer's vertex count
  MeshHandDistances(const hand::HandLayer& layer, const geom::MatX3d& object_points, TranslConvention convention,
                    const geom::MatX3d& giver_vertices = {});

  // #V, the number of distances each call gives (the layer's vertex count).
  int num_vertices() const;
  // The hand's #V vertices (m, object frame) under the convention.
  geom::MatX3d vertices(const HandParams& hand) const;
  HandDistances operator()(int sample, const HandParams& hand) const;

 private:
  const hand::HandLayer* layer_;
  TranslConvention convention_;
  std::shared_ptr<const geom::KdTree> object_, giver_;
};

}  // namespace oakink::gen
