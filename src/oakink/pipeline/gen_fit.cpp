#include "oakink/pipeline/gen_fit.hpp"

#include <algorithm>
#include <optional>

#include "oakink/pipeline/gen_data.hpp"

namespace oakink::pipeline {

ink::HandParams generated_hand(const gen::GeneratedGrasp& grasp, hand::Side side) {
  ink::HandParams h;
  h.side = side;
  h.pose = grasp.pose;
  const Eigen::Index n = std::min<Eigen::Index>(h.shape.size(), grasp.shape.size());
  h.shape.head(n) = grasp.shape.head(n);
  h.tsl = grasp.tsl;
  return h;
}

ink::Intent generated_intent(gen::Variant variant, int intent) {
  if (variant == gen::Variant::HoverGen) return ink::Intent::Receive;
  if (variant == gen::Variant::IntGen && intent >= 0) return gen_intent(intent);
  return ink::Intent::Hold;
}

std::vector<ink::HandParams> fit_generated(const ink::GraspSynthesizer& fitter, ink::Intent intent,
                                           const std::vector<ink::HandParams>& hands, const geom::Mesh* giver) {
  std::optional<ink::SynthesisObstacle> obstacle;
  if (giver) obstacle = ink::SynthesisObstacle{*giver};
  std::vector<ink::HandParams> out;
  out.reserve(hands.size());
  for (const ink::HandParams& h : hands)
    out.push_back(fitter.refine(intent, h, obstacle ? &*obstacle : nullptr).interaction.hand);
  return out;
}

}  // namespace oakink::pipeline
