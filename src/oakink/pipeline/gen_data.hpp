#pragma once
// The generation networks' training set from a repository (issue 12): the interactions of a
// category as gen::DatasetObject / gen::DatasetGrasp, the plain inputs of
// gen::build_grasp_dataset (the gen module knows nothing of the repository).
//
// Which grasps (GENERATION.md section 2: OakInk trains on OakInk-Shape, recorded + transferred
// grasps of the right hand): the interactions of the category (left hands mirrored, below), source grasps
// (recorded, synthesised, imported; never generated ones) and, unless turned off, transferred ones; rejected ones
// (by the filter or a reviewer) are left out unless asked for; receive grasps are left out
// (they are HoverGen's, not IntGen's: the intents are use, hold, lift-up and hand-out ->
// 0..3, gen::kNumIntents). Hands are in the object's canonical frame (m), as stored.
#include <string>
#include <vector>

#include "oakink/gen/dataset.hpp"
#include "oakink/ink/handover.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::pipeline {

struct GenDataOptions {
  std::string category;          // name or alias; empty: every category (GraspGen is trained on all of them)
  bool transferred = true;       // include Tink's transfers
  bool include_rejected = false; // include grasps whose review is rejected
  // Left-hand grasps mirrored into the right-hand frame (the networks are right-handed): the
  // grasp (mirror_pose(pose), shape, (-x, y, z) tsl) on the object's mirror image (x -> -x,
  // faces flipped), a derived object "<id>~mirrored" on its original's side of the split.
  // Exact, since the repository poses left hands with the mirrored right model
  // (hand::mirror_model). false: left hands are left out.
  bool mirror_left = true;
};

struct GenDataInputs {
  std::vector<gen::DatasetObject> objects;  // every object some kept grasp is on, by id order
  std::vector<gen::DatasetGrasp> grasps;    // id = the interaction id
  int source = 0, transferred = 0;          // kept grasps by provenance
  int mirrored = 0;                         // of them, left hands mirrored (GenDataOptions::mirror_left)
  int skipped_rejected = 0, skipped_left = 0, skipped_receive = 0, skipped_transferred = 0;
  int skipped_generated = 0;     // a network's own samples (provenance generated) are never trained on
  // handover_dataset_inputs only: pairs kept as stored / formed from transfers, pairs whose
  // hands touch (the handover check), and the pair-level counts of the skips above.
  int stored_pairs = 0, transferred_pairs = 0, skipped_touching = 0;
  bool handovers = false;
  std::string summary() const;  // one line: what was kept and what left out, by reason
};

// \pre the category has at least one kept grasp, else InvalidInputError saying what was found.
GenDataInputs gen_dataset_inputs(const repo::Repository& repo, const GenDataOptions& options);

// HoverGen's training set (OGG DATA_MODE handover: each sample the receiver's grasp with the
// giver's hand as its "alt" hand, gen::DatasetGrasp::giver), from the repository's handover
// pairs of the category:
//   stored pairs (synthesised or imported, repo::Repository::handover_pairs), and, unless
//   options.transferred is false, pairs formed from Tink's transfers: when a stored pair's
//   giver G and receiver R were both transferred onto the same object T, (G -> T, R -> T) is
//   a pair on T (Tink moves each hand alone; this puts the two back together).
// A pair is left out when either hand is rejected (unless include_rejected), when either is
// a left hand (the networks take right givers and receivers; no mirroring here), or when its
// hands touch by ink::check_handover (transfers can bring them together; the stored pairs
// were checked when they were made, and are checked again). \pre some pair is kept, else
// InvalidInputError saying what was found.
GenDataInputs handover_dataset_inputs(const repo::Repository& repo, const ink::HandLayers& layers,
                                      const GenDataOptions& options);

// The suffix of a mirrored object's id ("<id>~mirrored"; its mesh is gen::mirror_mesh_x).
inline constexpr const char* kMirroredSuffix = "~mirrored";

// The intent index of gen::DatasetGrasp (use 0, hold 1, lift-up 2, hand-out 3), -1 for receive.
int gen_intent_index(ink::Intent intent);
// Its inverse: 0 use, 1 hold, 2 lift-up, 3 hand-out. \pre 0 <= index <= 3 (InvalidInputError)
ink::Intent gen_intent(int index);

}  // namespace oakink::pipeline
