#pragma once
// Posing an interaction's hand with the hand layer: vertices, anchors and the mesh in the
// object's canonical frame.
#include <memory>
#include <string>

#include "oakink/geom/mesh.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/ink/interaction.hpp"

namespace oakink::ink {

// The layers for the two sides (left is usually hand::mirror_model of the right model).
// Pointers, not owned; a missing side throws InvalidInputError when asked for.
struct HandLayers {
  const hand::HandLayer* right = nullptr;
  const hand::HandLayer* left = nullptr;
  const hand::HandLayer& get(Side side) const;
};

// Owned layers of a hand model spec (hand::model_from_spec: "open", "open-left", a MANO
// pickle, an .oakhand file): the right hand and its mirror image for left hands (a left-hand
// spec is mirrored to the right first). Copies share the layers.
struct OwnedHandLayers {
  std::shared_ptr<const hand::HandLayer> right, left;
  HandLayers get() const { return {right.get(), left.get()}; }
};
OwnedHandLayers hand_layers_from_spec(const std::string& spec);

// Forward pass of `params` (pose taken as flat-hand-mean axis-angle, as OakInk stores it).
// The first min(10, #S) betas are used, the others of the model stay 0.
// \pre the layer's model side matches params.side (InvalidInputError otherwise).
void pose_hand(const hand::HandLayer& layer, const HandParams& params, hand::HandOutput& out);
hand::HandOutput pose_hand(const hand::HandLayer& layer, const HandParams& params);
// The posed hand as a mesh (V #V x 3 in m, the model's faces).
geom::Mesh hand_mesh(const hand::HandLayer& layer, const HandParams& params);

}  // namespace oakink::ink
