#include "oakink/gen/losses.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "oakink/core/errors.hpp"
#include "oakink/gen/torch_internal.hpp"
#include "oakink/geom/sampling.hpp"

namespace oakink::gen {

LossTerms& LossTerms::operator+=(const LossTerms& o) {
  kl += o.kl, h2o += o.h2o, o2h += o.o2h, vertex += o.vertex, edge += o.edge, total += o.total, h2h += o.h2h;
  return *this;
}

LossTerms LossTerms::operator*(double s) const {
  return {kl * s, h2o * s, o2h * s, vertex * s, edge * s, total * s, h2h * s};
}

std::vector<std::array<int, 2>> hand_edges(const geom::MatX3i& faces) {
  std::vector<std::array<int, 2>> edges;
  edges.reserve(std::size_t(faces.rows()) * 3);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = faces(f, c), b = faces(f, (c + 1) % 3);
      if (a < 0 || b < 0 || a == b)
        throw InvalidInputError("hand_edges: face " + std::to_string(f) + " (" + std::to_string(faces(f, 0)) + ", " +
                                std::to_string(faces(f, 1)) + ", " + std::to_string(faces(f, 2)) +
                                ") has a negative or repeated vertex index");
      edges.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

ContactCounter::ContactCounter(int num_vertices, double radius_m) : radius_m_(radius_m) {
  require(num_vertices >= 1, "ContactCounter: num_vertices must be >= 1");
  require(std::isfinite(radius_m) && radius_m > 0, "ContactCounter: radius_m must be a positive distance (m)");
  counts_ = Eigen::VectorXd::Zero(num_vertices);
}

void ContactCounter::add(const Eigen::VectorXd& surface_distance_m) {
  if (surface_distance_m.size() != counts_.size())
    throw InvalidInputError("ContactCounter::add: " + std::to_string(surface_distance_m.size()) +
                            " distances for a hand of " + std::to_string(counts_.size()) + " vertices");
  if (!surface_distance_m.allFinite() || (surface_distance_m.array() < 0).any())
    throw InvalidInputError("ContactCounter::add: the distances must be finite and unsigned (>= 0, m)");
  counts_.array() += (surface_distance_m.array() <= radius_m_).cast<double>();
  ++grasps_;
}

ContactWeights ContactCounter::result() const {
  ContactWeights r;
  r.grasps = grasps_;
  r.radius_m = radius_m_;
  r.frequency = grasps_ > 0 ? Eigen::VectorXd(counts_ / double(grasps_)) : Eigen::VectorXd::Zero(counts_.size());
  const double top = r.frequency.maxCoeff();
  r.weights = top > 0 ? Eigen::VectorXd(r.frequency / top) : Eigen::VectorXd::Ones(counts_.size());
  return r;
}

namespace detail {
namespace {

torch::Tensor norm3(const torch::Tensor& d) {
  const std::int64_t last[] = {-1};
  return torch::linalg_vector_norm(d, 2, at::IntArrayRef(last), false);  // backward is 0 at 0 (not NaN)
}

torch::Tensor gather_points(const torch::Tensor& points, const torch::Tensor& idx) {
  return points.gather(1, idx.unsqueeze(-1).expand({idx.size(0), idx.size(1), 3}));
}

// V per-vertex weights as 1 x V, to broadcast over B x V.
torch::Tensor per_vertex(const torch::Tensor& w) { return w.reshape({1, -1}); }

torch::Tensor edge_vectors(const torch::Tensor& verts, const torch::Tensor& edges) {
  return verts.index_select(1, edges.select(1, 0)) - verts.index_select(1, edges.select(1, 1));
}

}  // namespace

torch::Tensor vertex_normals(const torch::Tensor& verts, const torch::Tensor& faces) {
  const torch::Tensor i0 = faces.select(1, 0), i1 = faces.select(1, 1), i2 = faces.select(1, 2);
  const torch::Tensor v0 = verts.index_select(1, i0);
  const torch::Tensor n = torch::cross(verts.index_select(1, i1) - v0, verts.index_select(1, i2) - v0, -1);  // 2 area
  const torch::Tensor sum = torch::zeros_like(verts).index_add(1, i0, n).index_add(1, i1, n).index_add(1, i2, n);
  const std::int64_t last[] = {-1};
  return sum / torch::linalg_vector_norm(sum, 2, at::IntArrayRef(last), true).clamp_min(1e-6);
}

SignedDistances point2point_signed(const torch::Tensor& hand, const torch::Tensor& hand_normals,
                                   const torch::Tensor& object) {
  const std::int64_t B = hand.size(0), V = hand.size(1), N = object.size(1);
  torch::Tensor hand_nn = torch::empty({B, V}, torch::kLong), object_nn = torch::empty({B, N}, torch::kLong);
  {
    // Nearest neighbours with k-d trees (geom::KdTree, double) per sample: O((V + N) log)
    // instead of the V x N distances of a brute-force search (GN's chamfer kernel), which at
    // training sizes (V 778, N 4,096, batch 256) dominated a step. The distances themselves
    // are recomputed below in float32 from the chosen pairs (differentiable); only a tie
    // between equidistant candidates can pick another index than a brute-force search.
    const torch::Tensor h = hand.detach().to(torch::kFloat64).contiguous(), o = object.detach().to(torch::kFloat64).contiguous();
    const double* hp = h.data_ptr<double>();
    const double* op = o.data_ptr<double>();
    std::int64_t* hn = hand_nn.data_ptr<std::int64_t>();
    std::int64_t* on = object_nn.data_ptr<std::int64_t>();
    const bool finite = torch::isfinite(h).all().item<bool>() && torch::isfinite(o).all().item<bool>();
    if (!finite) {  // a diverged prediction: any index, the distances come out non-finite anyway
      hand_nn.zero_();
      object_nn.zero_();
    }
    for (std::int64_t b = 0; finite && b < B; ++b) {
      const geom::MatX3d hv = Eigen::Map<const geom::MatX3d>(hp + b * V * 3, V, 3);
      const geom::MatX3d ov = Eigen::Map<const geom::MatX3d>(op + b * N * 3, N, 3);
      const geom::KdTree object_tree(ov), hand_tree(hv);
      for (std::int64_t v = 0; v < V; ++v) hn[b * V + v] = object_tree.nearest(hv.row(v).transpose());
      for (std::int64_t n = 0; n < N; ++n) on[b * N + n] = hand_tree.nearest(ov.row(n).transpose());
    }
  }
  SignedDistances out;
  out.h2o = norm3(hand - gather_points(object, hand_nn));
  const torch::Tensor o2h_vec = object - gather_points(hand, object_nn);
  torch::Tensor side;
  {
    torch::NoGradGuard no_grad;  // the sign carries no gradient (as torch.sign)
    side = (gather_points(hand_normals.detach(), object_nn) * o2h_vec.detach()).sum(-1).sign();
  }
  out.o2h = norm3(o2h_vec) * side;
  return out;
}

LossContext make_loss_context(const Eigen::VectorXd& contact_weights, const std::vector<std::array<int, 2>>& edges,
                              const geom::MatX3i& faces) {
  const Eigen::Index V = contact_weights.size();
  if (V < 1 || !contact_weights.allFinite() || (contact_weights.array() < 0).any())
    throw InvalidInputError("losses: the contact weights must be one finite value >= 0 per hand vertex");
  LossContext c;
  c.w = torch::empty({V}, torch::kFloat32);
  auto w = c.w.accessor<float, 1>();
  for (Eigen::Index v = 0; v < V; ++v) w[v] = float(contact_weights[v]);
  c.w2 = c.w.pow(1.0 / 2.5);
  c.edges = torch::empty({std::int64_t(edges.size()), 2}, torch::kLong);
  auto e = c.edges.accessor<std::int64_t, 2>();
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (edges[i][0] < 0 || edges[i][1] < 0 || edges[i][0] >= V || edges[i][1] >= V)
      throw InvalidInputError("losses: edge " + std::to_string(i) + " names a vertex outside 0.." + std::to_string(V - 1));
    e[std::int64_t(i)][0] = edges[i][0];
    e[std::int64_t(i)][1] = edges[i][1];
  }
  if (faces.rows() < 1 || faces.minCoeff() < 0 || faces.maxCoeff() >= V)
    throw InvalidInputError("losses: the hand faces must index the " + std::to_string(V) + " vertices");
  c.faces = torch::empty({faces.rows(), 3}, torch::kLong);
  auto f = c.faces.accessor<std::int64_t, 2>();
  for (Eigen::Index i = 0; i < faces.rows(); ++i)
    for (int k = 0; k < 3; ++k) f[i][k] = faces(i, k);
  return c;
}

LossTerms LossTensorsOut::values() const {
  auto v = [](const torch::Tensor& t) { return t.defined() ? t.item<double>() : 0.0; };
  return {v(kl), v(h2o), v(o2h), v(vertex), v(edge), v(total), v(h2h)};
}

namespace {

// The terms both networks share, each scaled by its weight and (1 - kl_coef): h2o (weighted
// by wh2o: w2, or w for HoverGen's RefineNet), vertex (by wv: w for CoarseNet, w2 for RefineNet) and edge.

void common_terms(LossTensorsOut& out, const LossTensors& in, const LossContext& ctx, const SignedDistances& sd,
                  double a_h2o, double a_vertex, double a_edge, double k, const torch::Tensor& wv,
                  const torch::Tensor& wh2o) {
  const double f = 1.0 - k;
  out.h2o = a_h2o * f * ((sd.h2o.abs() - in.gt_h2o.abs()).abs() * per_vertex(wh2o)).mean();
  out.vertex = a_vertex * f * ((in.gt_verts - in.verts).abs() * wv.reshape({1, -1, 1})).mean();
  out.edge = a_edge * f * (edge_vectors(in.verts, ctx.edges) - edge_vectors(in.gt_verts, ctx.edges)).abs().mean();
}

}  // namespace

LossTensorsOut coarse_loss(const LossTensors& in, const LossContext& ctx, const CoarseLossWeights& w) {
  const double k = w.kl_coef;
  LossTensorsOut out;
  // KL(N(mu, std) || N(0, 1)) per latent dimension, summed over z, averaged over the batch.
  out.kl = k * (-torch::log(in.std) + (in.std * in.std + in.mu * in.mu) / 2 - 0.5).sum(1).mean();
  const SignedDistances sd = point2point_signed(in.verts, vertex_normals(in.verts.detach(), ctx.faces), in.object);
  common_terms(out, in, ctx, sd, w.h2o, w.vertex, w.edge, k, ctx.w, ctx.w2);
  torch::Tensor c;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor in_band = (in.gt_o2h > w.band_low_m).logical_and(in.gt_o2h < w.band_high_m);
    c = torch::where(in_band, torch::ones_like(in.gt_o2h), torch::full_like(in.gt_o2h, w.far_weight));
    c = torch::where(sd.o2h.detach() < 0, torch::full_like(c, w.inside_weight), c);  // overrides the far weight
  }
  out.o2h = w.o2h * (1.0 - k) * ((sd.o2h - in.gt_o2h).abs() * c).mean();
  out.total = out.kl + out.h2o + out.o2h + out.vertex + out.edge;
  return out;
}

LossTensorsOut refine_loss(const LossTensors& in, const LossContext& ctx, const RefineLossWeights& w) {
  LossTensorsOut out;
  const SignedDistances sd = point2point_signed(in.verts, vertex_normals(in.verts.detach(), ctx.faces), in.object);
  // vertex by w2; h2o by w2 (GraspGen) or w (HoverGen)
  common_terms(out, in, ctx, sd, w.h2o, w.vertex, w.edge, w.kl_coef, ctx.w2, w.h2o_raw_weights ? ctx.w : ctx.w2);
  out.total = out.h2o + out.vertex + out.edge;
  if (w.h2h > 0) {
    if (!in.giver.defined() || !in.gt_h2h.defined())
      throw InvalidInputError("refine_loss: the h2h term needs the giver's hand and the ground truth's h2h");
    const torch::Tensor h2h = point2point_signed(in.verts, torch::zeros_like(in.verts), in.giver).h2o;
    out.h2h = w.h2h * (1.0 - w.kl_coef) * ((h2h - in.gt_h2h).abs() * per_vertex(ctx.w)).mean();
    out.total = out.total + out.h2h;
  }
  return out;
}

}  // namespace detail

namespace {

torch::Tensor stack_points(const std::vector<geom::MatX3d>& points) {
  const std::int64_t B = std::int64_t(points.size()), n = points.front().rows();
  torch::Tensor t = torch::empty({B, n, 3}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (const geom::MatX3d& m : points)
    for (Eigen::Index i = 0; i < m.size(); ++i) *p++ = float(m.data()[i]);
  return t;
}

// Checks the Eigen inputs and turns them into the trainer's tensors (ground-truth distances
// included) and context.
std::pair<detail::LossTensors, detail::LossContext> prepare(const LossInput& in, const Eigen::VectorXd& contact_weights,
                                                            const geom::MatX3i& faces, bool coarse) {
  const std::string what = coarse ? "coarse_loss_terms" : "refine_loss_terms";
  const std::size_t B = in.verts.size();
  const Eigen::Index V = contact_weights.size();
  if (B < 1 || in.gt_verts.size() != B || in.object.size() != B)
    throw InvalidInputError(what + ": verts, gt_verts and object need one entry per sample (B >= 1), got " +
                            std::to_string(B) + ", " + std::to_string(in.gt_verts.size()) + ", " +
                            std::to_string(in.object.size()));
  const Eigen::Index N = in.object.front().rows();
  for (std::size_t b = 0; b < B; ++b) {
    if (in.verts[b].rows() != V || in.gt_verts[b].rows() != V)
      throw InvalidInputError(what + ": sample " + std::to_string(b) + " has " + std::to_string(in.verts[b].rows()) +
                              " predicted and " + std::to_string(in.gt_verts[b].rows()) + " ground-truth vertices, the " +
                              "contact weights " + std::to_string(V));
    if (in.object[b].rows() != N || N < 1)
      throw InvalidInputError(what + ": every sample needs the same number (>= 1) of object points; sample " +
                              std::to_string(b) + " has " + std::to_string(in.object[b].rows()) + ", sample 0 " +
                              std::to_string(N));
    if (!in.verts[b].allFinite() || !in.gt_verts[b].allFinite() || !in.object[b].allFinite())
      throw InvalidInputError(what + ": sample " + std::to_string(b) + " holds non-finite coordinates");
  }
  if (coarse) {
    const auto B_ = Eigen::Index(B);
    if (in.mu.rows() != B_ || in.mu.cols() != kLatentSize || in.std.rows() != B_ || in.std.cols() != kLatentSize)
      throw InvalidInputError(what + ": mu and std must be " + std::to_string(B) + " x 16, got " +
                              std::to_string(in.mu.rows()) + " x " + std::to_string(in.mu.cols()) + " and " +
                              std::to_string(in.std.rows()) + " x " + std::to_string(in.std.cols()));
    if (!in.mu.allFinite() || !in.std.allFinite() || !(in.std.array() > 0).all())
      throw InvalidInputError(what + ": mu must be finite and std finite and > 0");
  }
  detail::LossContext ctx = detail::make_loss_context(contact_weights, hand_edges(faces), faces);
  detail::LossTensors t;
  t.verts = stack_points(in.verts);
  t.gt_verts = stack_points(in.gt_verts);
  t.object = stack_points(in.object);
  const detail::SignedDistances gt =
      detail::point2point_signed(t.gt_verts, detail::vertex_normals(t.gt_verts, ctx.faces), t.object);
  t.gt_h2o = gt.h2o;
  t.gt_o2h = gt.o2h;
  if (coarse) {
    t.mu = detail::to_tensor(in.mu);
    t.std = detail::to_tensor(in.std);
  }
  if (!in.giver.empty()) {
    if (in.giver.size() != B)
      throw InvalidInputError(what + ": giver needs one hand per sample (" + std::to_string(B) + "), got " +
                              std::to_string(in.giver.size()));
    for (std::size_t b = 0; b < B; ++b)
      if (in.giver[b].rows() != V || !in.giver[b].allFinite())
        throw InvalidInputError(what + ": the giver of sample " + std::to_string(b) + " must be " + std::to_string(V) +
                                " finite vertices, got " + std::to_string(in.giver[b].rows()));
    t.giver = stack_points(in.giver);
    t.gt_h2h = detail::point2point_signed(t.gt_verts, torch::zeros_like(t.gt_verts), t.giver).h2o;
  }
  return {t, ctx};
}

}  // namespace

LossTerms coarse_loss_terms(const LossInput& in, const Eigen::VectorXd& contact_weights, const geom::MatX3i& faces,
                            const CoarseLossWeights& w) {
  const auto [t, ctx] = prepare(in, contact_weights, faces, true);
  torch::NoGradGuard no_grad;
  return detail::coarse_loss(t, ctx, w).values();
}

LossTerms refine_loss_terms(const LossInput& in, const Eigen::VectorXd& contact_weights, const geom::MatX3i& faces,
                            const RefineLossWeights& w) {
  if (w.h2h > 0 && in.giver.empty())
    throw InvalidInputError("refine_loss_terms: the h2h weight is set (HoverGen), but no giver hands are given");
  const auto [t, ctx] = prepare(in, contact_weights, faces, false);
  torch::NoGradGuard no_grad;
  return detail::refine_loss(t, ctx, w).values();
}

}  // namespace oakink::gen
