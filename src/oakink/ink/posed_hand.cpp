#include "oakink/ink/posed_hand.hpp"

#include <algorithm>

#include "oakink/core/errors.hpp"
#include "oakink/hand/params_json.hpp"

namespace oakink::ink {

OwnedHandLayers hand_layers_from_spec(const std::string& spec) {
  hand::HandModel m = hand::model_from_spec(spec);
  if (m.side == hand::Side::Left) m = hand::mirror_model(m);
  OwnedHandLayers l;
  l.left = std::make_shared<const hand::HandLayer>(hand::mirror_model(m));
  l.right = std::make_shared<const hand::HandLayer>(std::move(m));
  return l;
}

const hand::HandLayer& HandLayers::get(Side side) const {
  const hand::HandLayer* layer = side == Side::Right ? right : left;
  if (!layer)
    throw InvalidInputError(std::string("no ") + (side == Side::Right ? "right" : "left") +
                            "-hand model given for a " + (side == Side::Right ? "right" : "left") + " hand");
  return *layer;
}

void pose_hand(const hand::HandLayer& layer, const HandParams& params, hand::HandOutput& out) {
  require(layer.model().side == params.side,
          "pose_hand: the hand model is a " + std::string(layer.model().side == Side::Right ? "right" : "left") +
              " hand but the interaction's hand is " + (params.side == Side::Right ? "right" : "left"));
  Eigen::VectorXd shape = Eigen::VectorXd::Zero(layer.num_shape());
  const int n = std::min<int>(10, layer.num_shape());
  shape.head(n) = params.shape.head(n);
  const hand::Pose48 pose = params.pose;
  layer.forward(pose, shape, params.tsl, out);
}

hand::HandOutput pose_hand(const hand::HandLayer& layer, const HandParams& params) {
  hand::HandOutput out = layer.make_output();
  pose_hand(layer, params, out);
  return out;
}

geom::Mesh hand_mesh(const hand::HandLayer& layer, const HandParams& params) {
  const hand::HandOutput out = pose_hand(layer, params);
  geom::Mesh mesh;
  mesh.V = out.verts;
  mesh.F = layer.model().faces;
  return mesh;
}

}  // namespace oakink::ink
