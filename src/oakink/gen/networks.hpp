#pragma once
// The grasp generation networks of GrabNet (Taheri et al. ECCV 2020) as OakInk uses them for
// GraspGen, IntGen and HoverGen (OakInk CVPR'22 Sec. 5.3, supplementary D), layer for layer
// as GENERATION.md section 1 specifies them (GN:grabnet/models/models.py#L27-202; OGG:
// lib/models/grabnet/{coarse_intent_net,coarse_handover_net,refine_handover_net}.py):
//
// ResBlock(Fin, Fout): h = LReLU0.2(bn1(fc1 x)), fc1: Fin -> 256; y = bn2(fc2 h), fc2: 256 ->
//   Fout; out = LReLU0.2(LReLU0.2(fc3 x) + y) (every block has Fin != Fout).
// CoarseNet, a cVAE with a 16-D latent (n_neurons 512, in_bps 4096):
//   encoder X = [bps 4096 | R_glob row-major 9 | transl 3] -> X0 = enc_bn1(X) -> enc_rb1(X0)
//   -> enc_rb2([X0, X]) -> mu = enc_mu, std = softplus(enc_var) (16 each)
//   decoder X0 = [z 16 | dec_bn1(bps)] -> dec_rb1 -> dec_rb2([X0, X]) -> dec_pose (96, 6D per
//   joint, rotation6d.hpp) and dec_trans (3). enc_bn0 is built but never used (GN L77).
// IntGen (CoarseIntentNet): intent = intent_embed.weight[intent] (16), encoder X = [intent |
//   bps | R | t] (4124, all through enc_bn1), decoder X0 = [z | intent | dec_bn1(bps)] (4128).
// HoverGen (CoarseHandoverNet): the giver's global rotation (9) and translation (3) appended:
//   encoder [bps | R | t | R_giver | t_giver] (4120, through enc_bn1), decoder X0 = [z |
//   dec_bn1(bps) | R_giver | t_giver] (4124, giver not normalised).
// RefineNet, 3 iterations (in_size 877 = 778 + 96 + 3, h 512; V + 99 for a hand of V
//   vertices, RefineNetConfig::hand_vertices): X0 = [bn1(h2o) 778 | pose 96 | transl 3]
//   -> rb1 -> rb2([X, X0]) -> rb3([X, X0]) (note [X, X0], the reverse of CoarseNet)
//   -> pose += out_p(X), transl += out_t(X); the 6D values accumulate raw and are orthonormalised
//   only when decoded. Dropout 0.3 is inactive (inference).
// RefineHandoverNet (HoverGen): X0 = [bn1(h2o) | h2h 778 (not normalised) | pose | transl]
//   (in_size 1655), h2h the distances to the giver's hand.
// BatchNorm runs on its running statistics (eps 1e-5). Parameter names are the reference
// PyTorch names (enc_rb1.fc1.weight, dec_bn1.running_mean, ...), so state dicts saved by
// torch.save(model.state_dict()) load (load_state_dict).
//
// CPU, float32 inside (libtorch, private to this module: no torch type in this header);
// inputs and outputs are double matrices, one row per sample. Units: metres, radians.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "oakink/gen/rotation6d.hpp"
#include "oakink/gen/state_dict.hpp"
#include "oakink/hand/model.hpp"

namespace oakink::gen {

using hand::RowMatXd;

constexpr int kLatentSize = 16;   // CoarseNet's latentD
constexpr int kHandVertices = 778;  // MANO vertices: the reference RefineNet reads one distance per vertex

namespace detail {
struct NetworkAccess;  // the trainer's access to the torch modules (torch_internal.hpp)
}

// Which of OakInk's generators a network belongs to.
enum class Variant {
  GraspGen,  // GrabNet's CoarseNet / RefineNet (OakInk GraspGen)
  IntGen,    // CoarseIntentNet (intent-conditioned); it reuses GraspGen's RefineNet
  HoverGen,  // CoarseHandoverNet / RefineHandoverNet (conditioned on the giver's hand)
};
const char* variant_name(Variant v);

// The extra inputs of IntGen and HoverGen, one entry / row per sample (empty otherwise).
struct Condition {
  // IntGen: the row of intent_embed, 0 .. num_intents - 1. OakInk's code one-hot encodes
  // intent_id - 1 with OakInk's ids use 1, hold 2, liftup 3, handover 4 (oikit ALL_INTENT),
  // so with the shipped 2 intents 0 = use, 1 = hold.
  std::vector<int> intent;
  RowMatXd giver_rotation;  // HoverGen: B x 9, the giver's global rotation matrix, row-major
  RowMatXd giver_transl;    // HoverGen: B x 3 (m), the giver's translation (OGG: its joint 9)
};

// The network state between decodes: B x 96 raw 6D values and B x 3 translations (m).
struct RawPose {
  RowMatXd pose6d;
  RowMatXd transl;
};
// Decodes every row (decode_pose).
std::vector<HandParams> decode_poses(const RawPose& raw);

struct Posterior {
  RowMatXd mu;   // B x 16
  RowMatXd std;  // B x 16, softplus of enc_var
};

struct CoarseNetConfig {
  Variant variant = Variant::GraspGen;
  int num_intents = 2;  // IntGen only (the shipped trigger-sprayer config: use, hold)
  int threads = 1;      // at::set_num_threads for every call (1: deterministic, fastest here)
};

class CoarseNet {
 public:
  // Freshly initialised weights (PyTorch's default initialisation, torch::manual_seed(seed)).
  // \pre num_intents >= 1 for IntGen; threads >= 1
  explicit CoarseNet(const CoarseNetConfig& config = {}, std::uint64_t seed = 0);
  ~CoarseNet();
  CoarseNet(CoarseNet&&) noexcept;
  CoarseNet& operator=(CoarseNet&&) noexcept;

  // Reads torch.save(model.state_dict()) (coarsenet.pt); see load_state_dict.
  static CoarseNet load(const std::string& path, const CoarseNetConfig& config = {});
  // Copies every parameter and buffer. Throws IOError naming `source` and listing the
  // missing keys, unexpected keys and shape mismatches when the dict does not fit this variant.
  void load_state_dict(const StateDict& dict, const std::string& source = "state dict");

  // q(z | object, hand): bps B x 4096 (m), rotation B x 9 (global orientation, row-major),
  // transl B x 3 (m). \pre matching row counts, condition filled for IntGen / HoverGen
  Posterior encode(const RowMatXd& bps, const RowMatXd& rotation, const RowMatXd& transl,
                   const Condition& condition = {}) const;
  // p(hand | z, object): z B x 16 (sampling: z ~ N(0, I)), bps B x 4096.
  RawPose decode(const RowMatXd& z, const RowMatXd& bps, const Condition& condition = {}) const;

  const CoarseNetConfig& config() const;
  std::int64_t num_parameters() const;          // trainable parameters (14,039,707 for GraspGen)
  std::int64_t num_decoder_parameters() const;  // those sampling uses (7,036,003 for GraspGen)
  std::vector<std::string> state_dict_keys() const;  // parameters and buffers, reference names
  // Every parameter and buffer by reference name (float32 values as double, exact), e.g. to
  // compare two networks or to save them.
  StateDict state_dict() const;

 private:
  friend struct detail::NetworkAccess;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Distances RefineNet reads for one decoded hand: one unsigned distance (m) per hand vertex
// (RefineNetConfig::hand_vertices of them) to the nearest object point, and for HoverGen to
// the nearest vertex of the giver's hand (empty otherwise). See distances.hpp for the
// implementation over a hand layer.
struct HandDistances {
  Eigen::VectorXd to_object;
  Eigen::VectorXd to_giver;
};
// Called with the sample's row index in the batch and its current decoded hand.
using HandDistanceFn = std::function<HandDistances(int sample, const HandParams& hand)>;

struct RefineNetConfig {
  Variant variant = Variant::GraspGen;  // HoverGen: RefineHandoverNet; IntGen uses GraspGen's
  int iterations = 3;                   // n_iters
  int threads = 1;
  // V, the vertex count of the hand model the distances come from: 778 (MANO) for the
  // reference checkpoints; the open hand (1,754) needs a network trained on it (bn1 and rb1..3
  // are sized by V: in_size V + 99, HoverGen 2 V + 99).
  int hand_vertices = kHandVertices;
};

// What a refinement did (per distance evaluation: before iteration 1, 2, ...).
struct RefineReport {
  int iterations = 0;
  std::vector<double> mean_h2o_m;  // mean hand-to-object distance over the batch and vertices
  double seconds = 0;
  std::string summary() const;
};

class RefineNet {
 public:
  // \pre iterations >= 1, threads >= 1, hand_vertices >= 1; variant != IntGen (IntGen reuses
  // GraspGen's RefineNet)
  explicit RefineNet(const RefineNetConfig& config = {}, std::uint64_t seed = 0);
  ~RefineNet();
  RefineNet(RefineNet&&) noexcept;
  RefineNet& operator=(RefineNet&&) noexcept;

  // refinenet.pt; GrabNet's trainer may have saved its MANO layer's `rhm_train.*` parameters
  // with it (GENERATION.md section 1, quirk): those keys are ignored.
  static RefineNet load(const std::string& path, const RefineNetConfig& config = {});
  void load_state_dict(const StateDict& dict, const std::string& source = "state dict");

  // One iteration: h2o B x V (m, unsigned; V = config().hand_vertices, 778 by default), h2h
  // B x V (HoverGen only, else empty), the current state -> the next state.
  RawPose iterate(const RowMatXd& h2o, const RowMatXd& h2h, const RawPose& state) const;
  // The whole refinement (GN models.py#L152-202): starts from `start` (e.g. CoarseNet's
  // decoded hands; their axis-angle is turned back into 6D, encode_pose), asks `distances`
  // for each sample before every iteration, returns the decoded final hands. iterations: -1
  // the config's, 0 none (the start decoded back), else that many. \pre start non-empty
  std::vector<HandParams> refine(const std::vector<HandParams>& start, const HandDistanceFn& distances,
                                 RefineReport* report = nullptr, int iterations = -1) const;

  const RefineNetConfig& config() const;
  std::int64_t num_parameters() const;  // 3,261,047 (GraspGen), 5,053,559 (HoverGen), at V = 778
  std::vector<std::string> state_dict_keys() const;
  StateDict state_dict() const;  // as CoarseNet::state_dict

 private:
  friend struct detail::NetworkAccess;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::gen
