#pragma once
// The open hand: a procedurally generated hand model with MANO's structure (16 joints, same
// kinematic tree and joint order, 10 shape components, lrotmin pose blend shapes (all zero),
// 45-component pose PCA), free to ship, built deterministically at run time.
//
// Axes are MANO's for the right hand in the rest pose: fingers point to -x, the back of the
// hand faces +y (the palm -y), the thumb is on the +z side; the wrist joint sits where
// MANO's does (about (0.095, 0.006, 0.006) m), so MANO translations place it alike.
// Zero pose = flat hand. Sizes (rest, zero shape): wrist joint to middle fingertip about
// 18.6 cm, palm width at the knuckles about 8.5 cm.
//
// Mesh: a box-modelled control cage (palm block, one 8-sided tube per finger) refined by
// Catmull-Clark subdivision and moved to the limit surface: a closed, oriented 2-manifold
// (genus 0), 1,754 vertices / 3,504 triangles at one subdivision level.
// Skinning: smooth partitions of unity along each finger's bone chain (blend half-width
// about 1.5 finger radii at each joint, wide enough that a 90 degree bend does not fold the
// palmar skin) mixed with the palm by a subdivided finger-membership field; the thenar
// eminence follows the thumb CMC partly. J_regressor: per joint, weights on the ring of
// vertices around the joint, solved so that it reproduces the designed joint centre exactly.
// Regions: the 17 CPF regions per vertex; 32 anchors on the palmar side of each segment.
// Left hand = mirror_model(right) (x -> -x, faces flipped).
#include <array>
#include <string>

#include "oakink/hand/model.hpp"

namespace oakink::hand {

struct OpenHandOptions {
  int subdivisions = 1;    // Catmull-Clark levels (1: 1,754 vertices, 2: ~7k)
  int pca_samples = 1500;  // procedurally generated valid poses for the pose PCA
};

// The open hand for a side (built once per process with default options, then copied).
HandModel open_hand(Side side = Side::Right);
// Builds the right open hand (deterministic for given options).
HandModel build_open_hand(const OpenHandOptions& options = {});

// What each of the 10 shape components does per unit of beta (e.g. "size: +3.5% overall").
const std::array<std::string, 10>& open_hand_shape_names();

}  // namespace oakink::hand
