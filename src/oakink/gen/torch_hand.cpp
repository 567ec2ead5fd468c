#include "oakink/gen/torch_hand.hpp"

#include <torch/autograd.h>

#include <string>

#include "oakink/core/errors.hpp"
#include "oakink/gen/torch_internal.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::gen {
namespace detail {
namespace {

// The 3 x 3 skew matrices [r]x of B x J x 3 vectors: B x J x 3 x 3.
torch::Tensor skew(const torch::Tensor& r) {
  const torch::Tensor x = r.select(-1, 0), y = r.select(-1, 1), z = r.select(-1, 2), o = torch::zeros_like(x);
  return torch::stack({o, -z, y, z, o, -x, -y, x, o}, -1).reshape({r.size(0), r.size(1), 3, 3});
}

torch::Tensor normalize(const torch::Tensor& v) {
  // torch.nn.functional.normalize(v, dim=-1, eps=1e-12), as GN's CRot2rotmat.
  const std::int64_t last[] = {-1};
  return v / torch::linalg_vector_norm(v, 2, at::IntArrayRef(last), true).clamp_min(1e-12);
}

}  // namespace

// R = I + a K + b K^2, a = sin t / t, b = (1 - cos t) / t^2 = 2 sin^2(t/2) / t^2 (no
// cancellation), t = |r|, K = [r]x; below t^2 = 0.01 the Taylor series (truncation below 1e-13),
// so the value and its gradient are exact at r = 0. Dtype and device follow aa.
torch::Tensor rodrigues(const torch::Tensor& aa) {
  if (aa.dim() != 3 || aa.size(2) != 3) throw InvalidInputError("rodrigues: expected B x J x 3 axis-angle vectors");
  const torch::Tensor t2 = (aa * aa).sum(-1, true).unsqueeze(-1);  // B x J x 1 x 1
  const torch::Tensor small = t2 < 0.01;
  const torch::Tensor t2s = torch::where(small, torch::ones_like(t2), t2);  // no 0 / 0 in the unused branch
  const torch::Tensor t = torch::sqrt(t2s), h = torch::sin(t / 2);
  const torch::Tensor a_series = 1 - t2 / 6 * (1 - t2 / 20 * (1 - t2 / 42 * (1 - t2 / 72)));
  const torch::Tensor b_series = 0.5 * (1 - t2 / 12 * (1 - t2 / 30 * (1 - t2 / 56 * (1 - t2 / 90))));
  const torch::Tensor a = torch::where(small, a_series, torch::sin(t) / t);
  const torch::Tensor b = torch::where(small, b_series, 2 * h * h / t2s);
  const torch::Tensor K = skew(aa);
  const torch::Tensor I = torch::eye(3, aa.options()).expand_as(K);
  return I + a * K + b * torch::matmul(K, K);
}

torch::Tensor rotmat_from_6d(const torch::Tensor& pose6d) {
  const torch::Tensor a = pose6d.reshape({pose6d.size(0), -1, 3, 2});
  const torch::Tensor c0 = a.select(-1, 0), c1 = a.select(-1, 1);
  const torch::Tensor b1 = normalize(c0);
  const torch::Tensor b2 = normalize(c1 - (b1 * c1).sum(-1, true) * b1);
  const torch::Tensor b3 = torch::cross(b1, b2, -1);
  return torch::stack({b1, b2, b3}, -1);  // columns
}

torch::Tensor rotmat_to_6d(const torch::Tensor& R) {
  return R.narrow(-1, 0, 2).reshape({R.size(0), -1});
}

}  // namespace detail

TorchHandLayer::Impl::Impl(const hand::HandModel& model) {
  hand::validate(model);
  name = model.name;
  V = model.num_vertices();
  S = model.num_shape();
  parents = model.parents;
  has_posedirs = (model.posedirs.array() != 0.0).any();  // as hand::HandLayer
  v_template = detail::to_tensor(model.v_template);
  shapedirs = detail::to_tensor(model.shapedirs);
  posedirs = has_posedirs ? detail::to_tensor(model.posedirs) : torch::Tensor();
  J_regressor = detail::to_tensor(model.J_regressor);
  weights = detail::to_tensor(model.weights);
  faces = torch::empty({model.faces.rows(), 3}, torch::kLong);
  auto f = faces.accessor<std::int64_t, 2>();
  for (Eigen::Index i = 0; i < model.faces.rows(); ++i)
    for (int c = 0; c < 3; ++c) f[i][c] = model.faces(i, c);
}

namespace {

// B x S shape coefficients: undefined -> zeros, fewer columns padded with zeros.
torch::Tensor full_shape(const torch::Tensor& shape, std::int64_t B, std::int64_t S, const torch::TensorOptions& o) {
  if (!shape.defined() || shape.size(1) == 0) return torch::zeros({B, S}, o);
  if (shape.size(1) > S)
    throw InvalidInputError("TorchHandLayer: " + std::to_string(shape.size(1)) + " shape coefficients, the model has " +
                            std::to_string(S));
  if (shape.size(1) == S) return shape;
  return torch::cat({shape, torch::zeros({B, S - shape.size(1)}, o)}, 1);
}

}  // namespace

// hand::HandLayer::forward (layer.hpp) on a batch:
//   v_shaped = v_template + shapedirs beta, J = J_regressor v_shaped,
//   v_posed = v_shaped + posedirs vec(R_j - I, j = 1..15) (row-major),
//   G_j = G_parent [R_j | J_j - J_parent], A_j = G_j [I | -J_j],
//   v = sum_j w_vj A_j v_posed + transl, joints = G_j.t + transl.
std::pair<torch::Tensor, torch::Tensor> TorchHandLayer::Impl::forward_rotmat(const torch::Tensor& R,
                                                                            const torch::Tensor& shape,
                                                                            const torch::Tensor& transl) const {
  if (R.dim() != 4 || R.size(1) != 16 || R.size(2) != 3 || R.size(3) != 3)
    throw InvalidInputError("TorchHandLayer: expected B x 16 x 3 x 3 rotations");
  const std::int64_t B = R.size(0);
  const auto o = v_template.options();
  const torch::Tensor beta = full_shape(shape, B, S, o);
  const torch::Tensor v_shaped = v_template + torch::matmul(beta, shapedirs.t()).reshape({B, V, 3});
  const torch::Tensor J = torch::matmul(J_regressor, v_shaped);  // B x 16 x 3
  torch::Tensor v_posed = v_shaped;
  if (has_posedirs) {
    const torch::Tensor feature = (R.narrow(1, 1, 15) - torch::eye(3, o)).reshape({B, 135});
    v_posed = v_shaped + torch::matmul(feature, posedirs.t()).reshape({B, V, 3});
  }
  std::vector<torch::Tensor> Grot(16), origin(16), A(16);
  for (int j = 0; j < 16; ++j) {
    const int p = parents[std::size_t(j)];
    const torch::Tensor Rj = R.select(1, j), Jj = J.select(1, j).unsqueeze(-1);  // B x 3 x 3, B x 3 x 1
    if (p < 0) {
      Grot[j] = Rj;
      origin[j] = Jj;
    } else {
      Grot[j] = torch::matmul(Grot[p], Rj);
      origin[j] = origin[p] + torch::matmul(Grot[p], Jj - J.select(1, p).unsqueeze(-1));
    }
    A[j] = torch::cat({Grot[j], origin[j] - torch::matmul(Grot[j], Jj)}, 2);  // B x 3 x 4
  }
  // T_v = sum_j w_vj A_j: (V x 16) (B x 16 x 12) -> B x V x 3 x 4.
  const torch::Tensor T = torch::matmul(weights, torch::stack(A, 1).reshape({B, 16, 12})).reshape({B, V, 3, 4});
  const torch::Tensor t = transl.defined() && transl.size(0) > 0 ? transl : torch::zeros({B, 3}, o);
  torch::Tensor verts = torch::matmul(T.narrow(3, 0, 3), v_posed.unsqueeze(-1)).squeeze(-1) + T.select(3, 3);
  verts = verts + t.unsqueeze(1);
  const torch::Tensor joints = torch::stack(origin, 1).squeeze(-1) + t.unsqueeze(1);
  return {verts, joints};
}

namespace {

// Checks the Eigen inputs of TorchHandLayer::forward / gradient; returns B.
Eigen::Index check_inputs(const TorchHandLayer& layer, const RowMatXd& pose, const RowMatXd& shape,
                          const RowMatXd& transl) {
  const Eigen::Index B = pose.rows();
  if (B < 1 || pose.cols() != hand::kPoseDim)
    throw InvalidInputError("TorchHandLayer: pose must be B x 48 axis-angle (B >= 1), got " + std::to_string(pose.rows()) +
                            " x " + std::to_string(pose.cols()));
  if (shape.cols() != 0 && (shape.rows() != B || shape.cols() > layer.num_shape()))
    throw InvalidInputError("TorchHandLayer: shape must be " + std::to_string(B) + " x (up to " +
                            std::to_string(layer.num_shape()) + ") or have no columns, got " +
                            std::to_string(shape.rows()) + " x " + std::to_string(shape.cols()));
  if (transl.rows() != 0 && (transl.rows() != B || transl.cols() != 3))
    throw InvalidInputError("TorchHandLayer: transl must be " + std::to_string(B) + " x 3 (m) or empty, got " +
                            std::to_string(transl.rows()) + " x " + std::to_string(transl.cols()));
  if (!pose.allFinite() || !shape.allFinite() || !transl.allFinite())
    throw InvalidInputError("TorchHandLayer: pose, shape or transl holds non-finite values");
  return B;
}

}  // namespace

using detail::to_matrix;
using detail::to_tensor;

TorchHandLayer::TorchHandLayer(const hand::HandModel& model) : impl_(std::make_unique<Impl>(model)) {}
TorchHandLayer::~TorchHandLayer() = default;
TorchHandLayer::TorchHandLayer(TorchHandLayer&&) noexcept = default;
TorchHandLayer& TorchHandLayer::operator=(TorchHandLayer&&) noexcept = default;

int TorchHandLayer::num_vertices() const { return impl_->V; }
int TorchHandLayer::num_shape() const { return impl_->S; }

TorchHandOutput TorchHandLayer::forward(const RowMatXd& pose, const RowMatXd& shape, const RowMatXd& transl) const {
  const Eigen::Index B = check_inputs(*this, pose, shape, transl);
  torch::NoGradGuard no_grad;
  const auto [verts, joints] = impl_->forward(to_tensor(pose), shape.cols() ? to_tensor(shape) : torch::Tensor(),
                                              transl.rows() ? to_tensor(transl) : torch::Tensor());
  return {to_matrix(verts.reshape({B, -1})), to_matrix(joints.reshape({B, -1}))};
}

TorchHandGradient TorchHandLayer::gradient(const RowMatXd& pose, const RowMatXd& shape, const RowMatXd& transl,
                                           const RowMatXd& seed) const {
  const Eigen::Index B = check_inputs(*this, pose, shape, transl);
  if (seed.rows() != B || seed.cols() != 3 * Eigen::Index(impl_->V))
    throw InvalidInputError("TorchHandLayer::gradient: seed must be " + std::to_string(B) + " x " +
                            std::to_string(3 * impl_->V) + " (one value per vertex coordinate), got " +
                            std::to_string(seed.rows()) + " x " + std::to_string(seed.cols()));
  // Every input is a leaf: missing shape / transl are zeros, so their gradient exists too.
  RowMatXd s = RowMatXd::Zero(B, impl_->S), t = RowMatXd::Zero(B, 3);
  if (shape.cols()) s.leftCols(shape.cols()) = shape;
  if (transl.rows()) t = transl;
  const torch::Tensor p_t = to_tensor(pose).requires_grad_(true), s_t = to_tensor(s).requires_grad_(true),
                      t_t = to_tensor(t).requires_grad_(true);
  const auto fwd = impl_->forward(p_t, s_t, t_t);
  const torch::Tensor objective = (fwd.first.reshape({B, -1}) * to_tensor(seed)).sum();
  const auto grads = torch::autograd::grad({objective}, {p_t, s_t, t_t}, {}, false, false, true);
  auto grad_or_zero = [](const torch::Tensor& g, Eigen::Index rows, Eigen::Index cols) {
    return g.defined() ? to_matrix(g.reshape({rows, cols})) : RowMatXd(RowMatXd::Zero(rows, cols));
  };
  return {grad_or_zero(grads[0], B, hand::kPoseDim), grad_or_zero(grads[1], B, impl_->S), grad_or_zero(grads[2], B, 3)};
}

}  // namespace oakink::gen
