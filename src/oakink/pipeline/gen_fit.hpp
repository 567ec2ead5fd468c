#pragma once
// Generated grasps (gen::sample_grasps) as the rest of the pipeline takes hands, and their
// test-time fit (docs/gen.md section 16; not in the references): each hand refined by
// ink::GraspSynthesizer::refine, the synthesis energy towards the Oak targets of the intent
// the grasp stands for, kept clear of a giver's hand for HoverGen's receivers. Shared by
// `oakink gen sample --fit-iters` / `--store` and `oakink gen eval --fit-iters`.
#include <vector>

#include "oakink/gen/model_dir.hpp"
#include "oakink/gen/sample.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/ink/synthesis.hpp"

namespace oakink::pipeline {

// The hand of a generated grasp on `side`: its pose, the first min(10, #S) betas, its tsl.
ink::HandParams generated_hand(const gen::GeneratedGrasp& grasp, hand::Side side = hand::Side::Right);
// The intent a generated grasp stands for: IntGen's (intent index 0 use .. 3 hand-out, as
// gen_intent_index), receive for HoverGen, hold for GraspGen (intent-free).
ink::Intent generated_intent(gen::Variant variant, int intent = -1);
// Each hand refined by fitter.refine(intent, hand, obstacle), the obstacle being `giver`
// with SynthesisObstacle's default clearance and weight (null: none). \pre hands on the
// fitter's side
std::vector<ink::HandParams> fit_generated(const ink::GraspSynthesizer& fitter, ink::Intent intent,
                                           const std::vector<ink::HandParams>& hands, const geom::Mesh* giver = nullptr);

}  // namespace oakink::pipeline
