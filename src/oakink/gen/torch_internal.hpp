#pragma once
// INTERNAL to the gen module: included only by gen's .cpp files (networks.cpp, torch_hand.cpp,
// losses.cpp, dataset.cpp, trainer.cpp), never by a public header nor by the tests (gen links
// libtorch privately, so its include paths do not reach them). It names libtorch types, which the rest
// of the project does not see (gen links libtorch privately).
//
// What it holds: the torch modules behind CoarseNet / RefineNet (GENERATION.md section 1),
// the access the trainer needs to them, the differentiable hand layer's implementation and
// the loss terms of GENERATION.md section 2 on tensors.
#include <ATen/Parallel.h>
#include <torch/nn/init.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/embedding.h>
#include <torch/nn/modules/linear.h>
#include <torch/types.h>
#include <torch/utils.h>

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/gen/losses.hpp"
#include "oakink/gen/networks.hpp"
#include "oakink/gen/torch_hand.hpp"
#include "oakink/learn/torch_support.hpp"

namespace oakink::gen::detail {

constexpr std::int64_t kBps = 4096, kHidden = 512, kResHidden = 256, kPoseIn = 12;
constexpr double kSlope = 0.2;     // LeakyReLU negative slope of every ResBlock
constexpr double kDropout = 0.3;   // RefineNet's Dropout after each block (training only)

// Threads of libtorch and of the OpenBLAS under Debian's libtorch.
using learn::torch_support::set_threads;

inline torch::Tensor lrelu(const torch::Tensor& x) { return torch::leaky_relu(x, kSlope); }

// Row-major double matrix <-> float32 tensor (copies).
torch::Tensor to_tensor(const RowMatXd& m);
RowMatXd to_matrix(const torch::Tensor& t);

// GN grabnet/models/models.py#L27-62, with the hidden width always the default 256.
struct ResBlockImpl : torch::nn::Module {
  ResBlockImpl(std::int64_t fin, std::int64_t fout);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Linear fc1{nullptr}, fc2{nullptr}, fc3{nullptr};
  torch::nn::BatchNorm1d bn1{nullptr}, bn2{nullptr};
};
TORCH_MODULE(ResBlock);

// Condition width: IntGen's intent embedding (16), HoverGen's giver rotation + translation (12).
inline std::int64_t condition_size(Variant v) {
  return v == Variant::IntGen ? kLatentSize : v == Variant::HoverGen ? 12 : 0;
}

// GN models.py#L65-149; OGG coarse_intent_net.py#L24-60, coarse_handover_net.py#L22-80.
// Registration order follows the reference constructors, so state_dict keys come in its order.
struct CoarseModule : torch::nn::Module {
  CoarseModule(Variant v, int num_intents);
  std::pair<torch::Tensor, torch::Tensor> encode(const torch::Tensor& bps, const torch::Tensor& rot,
                                                 const torch::Tensor& transl, const torch::Tensor& cond);
  std::pair<torch::Tensor, torch::Tensor> decode(const torch::Tensor& z, const torch::Tensor& bps,
                                                 const torch::Tensor& cond);
  Variant variant;
  torch::nn::BatchNorm1d enc_bn0{nullptr}, enc_bn1{nullptr}, dec_bn1{nullptr};
  ResBlock enc_rb1{nullptr}, enc_rb2{nullptr}, dec_rb1{nullptr}, dec_rb2{nullptr};
  torch::nn::Linear enc_mu{nullptr}, enc_var{nullptr}, dec_pose{nullptr}, dec_trans{nullptr};
  torch::nn::Embedding intent_embed{nullptr};
};

// GN models.py#L152-202; OGG refine_handover_net.py. in_size = V (h2h: 2 V) + 96 + 3 with V
// the hand's vertex count (778 for MANO, the reference). Dropout 0.3 after each block in
// training mode (is_training()), none in eval mode.
struct RefineModule : torch::nn::Module {
  RefineModule(Variant v, int hand_vertices);
  std::pair<torch::Tensor, torch::Tensor> iterate(const torch::Tensor& h2o, const torch::Tensor& h2h,
                                                  const torch::Tensor& pose, const torch::Tensor& transl);
  Variant variant;
  int hand_vertices;
  torch::nn::BatchNorm1d bn1{nullptr};
  ResBlock rb1{nullptr}, rb2{nullptr}, rb3{nullptr};
  torch::nn::Linear out_p{nullptr}, out_t{nullptr};
};

// Parameters then buffers, with their reference names.
std::vector<std::pair<std::string, torch::Tensor>> named_state(const torch::nn::Module& m);

// What the trainer reaches behind the pimpl of the public classes (friend of both).
struct NetworkAccess {
  static std::shared_ptr<CoarseModule> module(const CoarseNet& net);
  static std::shared_ptr<RefineModule> module(const RefineNet& net);
};

// ---------------------------------------------------------------------------- 6D rotations

// B x 96 raw network values -> B x 16 x 3 x 3 rotation matrices (GN CRot2rotmat, Gram-Schmidt
// on the columns (a0, a2, a4), (a1, a3, a5), norms clamped at 1e-12), differentiable.
torch::Tensor rotmat_from_6d(const torch::Tensor& pose6d);
// B x 16 x 3 x 3 -> B x 96 (R[:, :2] row-major per joint). Both are the trainer's (RefineNet's
// start state, the decode of CoarseNet's and RefineNet's outputs).
torch::Tensor rotmat_to_6d(const torch::Tensor& R);
// B x J x 3 axis-angle -> B x J x 3 x 3 (Rodrigues, exact and differentiable at 0).
torch::Tensor rodrigues(const torch::Tensor& aa);

}  // namespace oakink::gen::detail

// ---------------------------------------------------------------------------- hand layer

namespace oakink::gen {

struct TorchHandLayer::Impl {
  std::string name;
  int V = 0, S = 0;
  std::vector<int> parents;
  bool has_posedirs = false;
  torch::Tensor v_template;   // V x 3
  torch::Tensor shapedirs;    // 3V x S (row 3 v + c)
  torch::Tensor posedirs;     // 3V x 135
  torch::Tensor J_regressor;  // 16 x V
  torch::Tensor weights;      // V x 16
  torch::Tensor faces;        // F x 3 (int64)

  explicit Impl(const hand::HandModel& model);
  // Rotations B x 16 x 3 x 3, shape B x S (undefined: zeros; fewer columns: padded with
  // zeros), transl B x 3 (undefined: zeros) -> {verts B x V x 3, joints B x 16 x 3}.
  std::pair<torch::Tensor, torch::Tensor> forward_rotmat(const torch::Tensor& R, const torch::Tensor& shape,
                                                         const torch::Tensor& transl) const;
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& pose48, const torch::Tensor& shape,
                                                  const torch::Tensor& transl) const {
    return forward_rotmat(detail::rodrigues(pose48.reshape({pose48.size(0), 16, 3})), shape, transl);
  }
};

}  // namespace oakink::gen

// ---------------------------------------------------------------------------- losses

namespace oakink::gen::detail {

// Per-vertex normals of B x V x 3 meshes (faces F x 3 int64): the sum of the incident faces'
// cross products (area-weighted, pytorch3d verts_normals_packed), normalised (eps 1e-6).
torch::Tensor vertex_normals(const torch::Tensor& verts, const torch::Tensor& faces);

// GN point2point_signed(hand, object, hand_normals) on B x V x 3 hand vertices and B x N x 3
// object points: h2o B x V (unsigned, hand vertex -> nearest object point) and o2h B x N
// (object point -> nearest hand vertex, negative where the object point is behind that hand
// vertex's normal, i.e. inside the hand). Nearest neighbours by k-d trees (geom::KdTree, per
// sample, indices without gradient); the distances are differentiable in the hand vertices.
struct SignedDistances {
  torch::Tensor h2o, o2h;
};
SignedDistances point2point_signed(const torch::Tensor& hand, const torch::Tensor& hand_normals,
                                   const torch::Tensor& object);

// The per-sample tensors the loss terms read.
struct LossTensors {
  torch::Tensor verts, gt_verts;     // B x V x 3 (predicted with gradient, ground truth)
  torch::Tensor object;              // B x N x 3 object points (same frame)
  torch::Tensor gt_h2o, gt_o2h;      // B x V, B x N: point2point_signed of the ground truth
  torch::Tensor mu, std;             // B x 16 (CoarseNet only)
  torch::Tensor giver, gt_h2h;       // B x V x 3, B x V (HoverGen's RefineNet only)
};
struct LossContext {
  torch::Tensor w, w2;   // V contact weights and w^(1/2.5)
  torch::Tensor edges;   // E x 2 int64
  torch::Tensor faces;   // F x 3 int64
};
// Terms as tensors (scalars), weights already applied; total = their sum.
struct LossTensorsOut {
  torch::Tensor kl, h2o, o2h, vertex, edge, total, h2h;
  LossTerms values() const;
};
LossTensorsOut coarse_loss(const LossTensors& in, const LossContext& ctx, const CoarseLossWeights& w);
LossTensorsOut refine_loss(const LossTensors& in, const LossContext& ctx, const RefineLossWeights& w);
LossContext make_loss_context(const Eigen::VectorXd& contact_weights, const std::vector<std::array<int, 2>>& edges,
                              const geom::MatX3i& faces);

}  // namespace oakink::gen::detail
