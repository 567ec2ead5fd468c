#pragma once
// Training samples for the grasp generators (GraspGen's CoarseNet / RefineNet, IntGen), built
// from plain in-memory inputs: objects as meshes and grasps as hand parameters, so this module
// does not depend on the repository (an ink::Interaction maps field for field: object_id ->
// DatasetObject::id / DatasetGrasp::object, hand.pose / shape / tsl, intent; see docs/gen.md
// section 9).
//
// What a sample holds follows OGG's dataset (lib/datasets/grasp_data.py#L116-126, OI
// oi_shape.py#L187-233) as GENERATION.md section 3 describes it:
//   object: bounding-box centred (the frame BPS wants), #N area-uniform surface points (m),
//           the BPS feature (4096 distances, m) of those points;
//   hand:   global rotation (3 x 3), the 48 axis-angle pose (rad, flat hand mean, global
//           first), the shape (betas), the translation the networks learn (m, in that centred
//           frame, under DatasetOptions::convention, see below), the posed vertices (#V x 3,
//           m), and the ground-truth distances of the losses (losses.hpp), in float32 as the
//           trainer computes its predictions' (detail::point2point_signed): h2o (#V,
//           unsigned) and o2h (#N, signed, negative inside the hand); the unsigned distance
//           of every hand vertex to the object's surface (for ContactCounter);
//   intent: 0 use, 1 hold, 2 lift-up, 3 handover (OakInk's intent id - 1, as OGG one-hot
//           encodes it), or -1 when unknown (IntGen refuses those).
// Translations. A grasp's input transl is the raw one: verts = LBS(pose, shape) + transl, as
// ink::pose_hand poses a repository interaction and as OakInk's hand_param.pkl stores it. What
// the networks learn (GraspSample::transl) depends on the checkpoint family (GENERATION.md
// section 1 "MANO conventions", distances.hpp): OakInk (default, OGG grabnet_transform.py
// #L117-128): the position of MANO joint 4 (SNAP joint 9, middle-finger MCP) = raw + J_4;
// GrabNet: the raw transl. The vertices are the same either way.
// Augmentation (rotate_sample, used by the trainer): OGG's random rotation of object and hand
// together about the centred object's origin (grabnet_transform.py#L25, L47-61, L107-111).
// Difference from OGG: the surface points are sampled once per object (OGG draws new ones at
// every __getitem__).
//
// Split (OakInk-Shape's law, OI oi_shape.py#L136-142): by object id, never by grasp, so an
// object's grasps all fall on one side:
//   r = md5(object id) read as a big-endian 128-bit integer, mod 10
//   r in 0..7 -> train, 8 -> val, 9 -> test
// (Python: int(hashlib.md5(id.encode()).hexdigest(), 16) % 10). The digest of a split
// (split_digest) is the md5 of its sorted "<object id>\t<grasp id>\n" lines, so two runs can
// tell whether they trained on the same grasps.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "oakink/core/md5.hpp"
#include "oakink/gen/distances.hpp"
#include "oakink/gen/losses.hpp"
#include "oakink/geom/mesh.hpp"
#include "oakink/hand/model.hpp"

namespace oakink::gen {

constexpr int kNumIntents = 4;  // use, hold, lift-up, handover (OakInk ids 1..4, minus 1)

enum class Split { Train, Val, Test };
const char* split_name(Split split);  // "train", "val", "test"
// The split of an object id by the law above.
Split object_split(std::string_view object_id);

// An object as the caller has it: its id (the split key) and its mesh in its canonical frame (m).
struct DatasetObject {
  std::string id;
  geom::Mesh mesh;
  // The id the split law reads; empty: `id`. A derived object (the mirror image that carries
  // a repository's left-hand grasps, pipeline/gen_data.hpp) names its original here, so both
  // fall on the same side of the split.
  std::string split_key;
};

// HoverGen: the giver's hand of a handover (OakInk's "alt" hand, OGG oishape.py get_handover),
// in the same frame, hand model and raw-translation meaning as the grasp that receives from it.
struct GiverHand {
  hand::Pose48 pose = hand::Pose48::Zero();  // 48 axis-angle (rad), global first
  Eigen::VectorXd shape;                     // betas (empty: all 0)
  Eigen::Vector3d transl = Eigen::Vector3d::Zero();  // m, raw: verts = LBS + transl
};

// A ground-truth grasp, in the canonical frame of its object.
struct DatasetGrasp {
  int object = 0;          // index into the objects
  std::string id;          // grasp id for the split digest; empty: "<object id>#<k>", k-th grasp of that object
  int intent = -1;         // 0..3 (use, hold, lift-up, handover) or -1
  hand::Pose48 pose = hand::Pose48::Zero();  // 48 axis-angle (rad), global first, mean already added
  Eigen::VectorXd shape;   // betas, up to the model's count (missing ones 0; empty: all 0)
  Eigen::Vector3d transl = Eigen::Vector3d::Zero();  // m, canonical frame, raw: verts = LBS + transl
  // HoverGen: the hand this grasp receives the object from (the grasp is the receiver's).
  std::optional<GiverHand> giver;
};

struct DatasetOptions {
  int num_points = 4096;    // surface points per object (OGG training: 4,096)
  std::uint64_t seed = 0;   // of the surface sampling; each object's seed is seed ^ (first 8 bytes of md5(id))
  // What the networks' translation means (distances.hpp): OakInk (OGG) the joint-9
  // position, GrabNet the raw transl.
  TranslConvention convention = TranslConvention::OakInk;
  geom::MatX3d basis;       // BPS basis (4096 x 3, m); empty: default_bps_basis()
};

// One object, ready for the networks.
struct ObjectData {
  std::string id;
  Split split = Split::Train;
  geom::Vec3 center_m = geom::Vec3::Zero();  // bounding-box centre of the mesh (canonical frame)
  geom::MatX3d points;                       // #N x 3, centred frame (m)
  Eigen::VectorXd bps;                       // 4096 (m)
};

// One grasp, ready for the losses (all in the object's centred frame).
struct GraspSample {
  int object = 0;          // index into GraspDataset::objects
  std::string id;          // as given, or "<object id>#<k>"
  int intent = -1;
  hand::Pose48 pose = hand::Pose48::Zero();
  Eigen::VectorXd shape;   // #S betas (the model's count, zero padded)
  // m, centred frame, under the convention: raw transl - center_m (GrabNet), + J_4 (OakInk)
  Eigen::Vector3d transl = Eigen::Vector3d::Zero();
  Eigen::Matrix3d global_rotation = Eigen::Matrix3d::Identity();  // rotation of pose[0..2]
  Eigen::Vector3d root_joint = Eigen::Vector3d::Zero();  // rest joint 0 of the shaped hand (m, model frame)
  geom::MatX3d verts;      // #V x 3 (m)
  Eigen::VectorXd h2o;     // #V (m), hand vertex -> nearest object point, unsigned
  Eigen::VectorXd o2h;     // #N (m), object point -> nearest hand vertex, signed
  Eigen::VectorXd surface_distance;  // #V (m), hand vertex -> object surface, unsigned
  // HoverGen (DatasetGrasp::giver given): the giver's hand as the networks read it, in the
  // same centred frame and translation convention as the grasp's own (OGG's alt_* queries).
  bool has_giver = false;
  Eigen::Matrix3d giver_rotation = Eigen::Matrix3d::Identity();  // its global rotation
  Eigen::Vector3d giver_transl = Eigen::Vector3d::Zero();        // m, under the convention (OakInk: its joint 9)
  Eigen::Vector3d giver_root_joint = Eigen::Vector3d::Zero();    // rest joint 0 of its shaped hand (m)
  geom::MatX3d giver_verts;  // #V x 3 (m)
  Eigen::VectorXd h2h;       // #V (m), grasp vertex -> nearest giver vertex, unsigned (OGG h2h_dist_gt)
};

struct SplitSummary {
  Split split = Split::Train;
  int grasps = 0, objects = 0;
  std::string digest;  // split_digest
};

struct GraspDataset {
  std::vector<ObjectData> objects;
  std::vector<GraspSample> samples;
  std::string hand_model;  // HandModel::name of the model the vertices come from
  int num_vertices = 0;    // #V
  int num_points = 0;      // #N
  TranslConvention convention = TranslConvention::OakInk;
  std::uint64_t basis_fingerprint = 0;  // bps_fingerprint of the basis used
  geom::MatX3d basis;                   // the basis itself (4096 x 3, m), for augmented samples

  Split split_of(const GraspSample& s) const { return objects[std::size_t(s.object)].split; }
  // Indices of the samples in a split, in input order.
  std::vector<int> split_indices(Split split) const;
  // md5 of the split's sorted "<object id>\t<grasp id>\n" lines (the md5 of "" when empty).
  std::string split_digest(Split split) const;
  SplitSummary split_summary(Split split) const;
  // "train 40 grasps on 5 objects (md5 ...), val ..., test ..."
  std::string summary() const;
  // ContactCounter over the split's surface distances (radius_m: a vertex within it counts as
  // in contact; 5 mm is this module's choice, losses.hpp).
  ContactWeights contact_weights(Split split = Split::Train, double radius_m = 0.005) const;
};

// The mirror image x -> -x of a mesh, faces flipped so that a closed mesh still faces outward,
// normals mirrored: the object of mirrored left-hand grasps (a left grasp (pose, shape, tsl) of
// a hand made with hand::mirror_model is the right grasp (hand::mirror_pose(pose), shape,
// (-x, y, z) tsl) of the mirrored object).
geom::Mesh mirror_mesh_x(const geom::Mesh& mesh);

// Rotation by xyz Euler angles (rad) in a static frame: R = Rz(c) Ry(b) Rx(a).
Eigen::Matrix3d euler_xyz(const Eigen::Vector3d& angles);

// Sample `index` of the dataset with object and hand rotated together by R about the centred
// object's origin: points R p, their BPS recomputed, vertices R v, global rotation R R_glob
// (pose[0..2] its axis-angle), translation R t (OakInk convention) or R (J_0 + t) - J_0
// (GrabNet; J_0 = root_joint), so that the hand layer poses the rotated vertices; a giver's
// hand likewise; h2o, o2h, h2h and the surface distances are unchanged (rigid motion). with_bps false: bps left empty
// (RefineNet does not read it). \pre 0 <= index < #samples, R a rotation
struct RotatedSample {
  geom::MatX3d points;  // #N x 3
  Eigen::VectorXd bps;  // 4096
  GraspSample sample;
};
RotatedSample rotate_sample(const GraspDataset& dataset, int index, const Eigen::Matrix3d& R, bool with_bps = true);

// Builds the samples: prepares every object that some grasp uses (prepare_object, no rescale),
// poses the hands with `model`, computes the distances. \pre objects and grasps non-empty;
// unique non-empty object ids; meshes valid with positive area; each grasp's object index in
// range, intent in -1..3, shape at most the model's count, finite values (a giver's too); num_points >= 1;
// basis empty or 4096 x 3. Violations throw InvalidInputError naming the grasp or object.
GraspDataset build_grasp_dataset(const std::vector<DatasetObject>& objects, const std::vector<DatasetGrasp>& grasps,
                                 const hand::HandModel& model, const DatasetOptions& options = {});

}  // namespace oakink::gen
