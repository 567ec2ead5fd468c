#pragma once
// Sampling grasps of any object with a trained generator (GrabNet's inference, GN
// grabnet/tests/grab_new_objects.py; OGG's test loop, GENERATION.md section 4):
//
//   1. the object: its mesh centred on its bounding box, `num_points` area-uniform surface
//      samples (2,048, OakInk-Shape's test protocol), their BPS feature over the model's basis;
//   2. CoarseNet: z ~ N(0, I) (16-D, SplitMix64 + Box-Muller from the seed, so the same seed
//      gives the same grasps on every run; or numpy's legacy stream, SampleOptions::numpy_z), decoded with the object's BPS (IntGen: and the
//      intent's embedding; HoverGen: and the giver's global rotation and translation, OGG
//      coarse_handover_net.py sample_poses) into a hand (6D rotations -> axis-angle, translation);
//   3. RefineNet: `refine_iterations` iterations (default the model's, 3) on the distances from
//      the hand's vertices to the object's samples (HoverGen: and to the giver's vertices)
//      (distances.hpp), zero shape as the reference;
//   4. back to the caller's frame: the translation under the model's convention turned into the
//      raw one (verts = LBS(pose, 0) + tsl, raw_translation) and the bounding-box centre added.
// The grasps come out right hands (the networks are trained on right hands, pipeline/gen_data;
// SampleOptions::side Left mirrors them into left hands),
// pose (48, rad, flat hand mean, global first), shape (zeros), tsl (m), ready for
// `oakink hand forward` and `oakink metrics grasp`. Units: metres, radians.
#include <cstdint>
#include <vector>

#include <optional>

#include "oakink/gen/dataset.hpp"
#include "oakink/gen/model_dir.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::gen {

struct SampleOptions {
  int count = 8;                 // grasps (one batch)
  std::uint64_t seed = 0;        // of z (and of the surface samples: seed of ObjectOptions)
  int intent = -1;               // IntGen: 0 use, 1 hold, 2 lift-up, 3 hand-out (below the model's intents)
  int num_points = 2048;         // surface samples of the object (BPS and RefineNet's distances)
  int refine_iterations = -1;    // -1: the model's; 0: CoarseNet's hands as they are
  // Left: right grasps sampled on the mesh's mirror image (mirror_mesh_x) and mirrored back,
  // for the left model hand::mirror_model(right) (pose mirror_pose, tsl (-x, y, z), vertices
  // mirrored); the networks stay right-handed.
  hand::Side side = hand::Side::Right;
  // Where z comes from: SplitMix64 + Box-Muller (the default, random.hpp), or numpy's legacy
  // generator (np.random.seed(seed); np.random.normal(0, 1, (count, 16)), OGG's and GrabNet's
  // sampling: NumpyRandomState; the seed must fit 32 bits).
  bool numpy_z = false;
  // HoverGen (required there, refused elsewhere): the giver's right hand in the mesh's frame
  // (pose, shape, raw tsl as `oakink hand forward` reads them, posed with the sampling layer);
  // the grasps are the receiver's. Not with side Left (the networks saw right givers only).
  std::optional<GiverHand> giver;
};

struct GeneratedGrasp {
  hand::Pose48 pose = hand::Pose48::Zero();          // rad, global first, flat hand mean
  Eigen::VectorXd shape;                             // zeros (the model's shape count)
  Eigen::Vector3d tsl = Eigen::Vector3d::Zero();     // m, raw, in the mesh's frame
  geom::MatX3d verts;                                // posed vertices in the mesh's frame (m)
  Eigen::VectorXd z;                                 // the latent code it was decoded from (16)
};

struct SampleResult {
  std::vector<GeneratedGrasp> grasps;
  geom::Vec3 center_m = geom::Vec3::Zero();  // the mesh's bounding-box centre (the networks' origin)
  RefineReport refine;                       // mean hand-to-object distance before each iteration
  double object_seconds = 0, coarse_seconds = 0, refine_seconds = 0, seconds = 0;
  std::string summary() const;
};

// \pre the layer is the model's hand (load_model checked the name and vertex count); the mesh
// valid with positive area; count >= 1; num_points >= 1; IntGen: 0 <= intent < the model's
// intents (else InvalidInputError naming the intents); GraspGen: intent -1 or ignored;
// HoverGen: a giver (else InvalidInputError), others none.
SampleResult sample_grasps(const GenModel& model, const hand::HandLayer& layer, const geom::Mesh& mesh,
                           const SampleOptions& options = {});

}  // namespace oakink::gen
