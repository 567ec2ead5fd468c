// Iterative pose refinement (paper Sec. 3.3, eqs. 4-6) as a nonlinear least-squares problem
// over x = [pose 48 | shape #S | translation 3]:
//   contact (eq. 4): every mapped point j pulls the anchor a(j) it was assigned to on the
//       source, sum_j g_j |A_a(j) - V_j|^2 / sum g. Per anchor a with points J_a this equals,
//       up to a constant, W_a |A_a - c_a|^2 with W_a = sum_{J_a} g_j and c_a the
//       contactness-weighted centroid of J_a: one 3-vector residual per anchor (c_a moved to
//       its closest point on the target when options.centroids_on_surface);
//   anatomy (eq. 5): squared hinges on the twist / spread / bend limits of hand::Anatomy;
//   penetration (eq. 6): the SDF grid value of every hand vertex inside the target (squared),
//       and, the other way round, the depth of every target surface sample inside the hand
//       (signed by the nearest hand vertex's normal, as GrabNet's o2h): hand vertices alone
//       miss a thin handle or wall that cuts between them, the intersection volume does not;
//   regularisers: finger pose, shape (and optionally translation) towards the source grasp.
// The residual code follows ink/synthesis.cpp (Problem::evaluate and its Levenberg-Marquardt
// loop): same hinge, same SDF-grid residual and same damping schedule, copied here so that
// the two modules can change independently.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "oakink/core/errors.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/interior.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/tink/lazy_sdf.hpp"
#include "oakink/tink/transfer.hpp"

namespace oakink::tink {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One anchor's contact target: residual sqrt(weight) * (A_anchor - centre).
struct AnchorTarget {
  int anchor = 0;
  double scale = 0;  // contact_weight * sqrt(relative weight)
  geom::Vec3 centre = geom::Vec3::Zero();
};

Eigen::VectorXd params_to_x(const ink::HandParams& p, int S) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(48 + S + 3);
  x.head<48>() = p.pose;
  const int n = std::min(10, S);
  x.segment(48, n) = p.shape.head(n);
  x.tail<3>() = p.tsl;
  return x;
}

ink::HandParams x_to_params(const Eigen::VectorXd& x, int S, hand::Side side) {
  ink::HandParams p;
  p.side = side;
  p.pose = x.head<48>();
  const int n = std::min(10, S);
  p.shape.head(n) = x.segment(48, n);
  p.tsl = x.tail<3>();
  return p;
}

}  // namespace

nlohmann::json RefineReport::to_json() const {
  auto energy = [](const RefineEnergy& e) {
    return nlohmann::json{{"contact", e.contact},
                          {"anatomy", e.anatomy},
                          {"penetration", e.penetration},
                          {"regulariser", e.regulariser},
                          {"total", e.total()}};
  };
  return {{"solver", solver},
          {"iterations", iterations},
          {"seconds", seconds},
          {"energy_before", energy(before)},
          {"energy_after", energy(after)},
          {"contact_error_mm_before", contact_error_mm_before},
          {"contact_error_mm_after", contact_error_mm_after},
          {"penetration_mm_before", penetration_mm_before},
          {"penetration_mm_after", penetration_mm_after},
          {"termination", termination}};
}

// The penetration terms' weights of one solve: eq. 6's multiplied by the continuation's
// factor, and the object-in-hand term's.
struct Weights {
  double penetration_scale = 1.0;
  double object = 0.0;
};

struct Refiner::Impl {
  const hand::HandLayer* layer = nullptr;
  RefineOptions o;
  std::unique_ptr<detail::LazySdfGrid> grid;
  std::unique_ptr<hand::Anatomy> anatomy;
  geom::MatX3d surface;  // target surface samples for the object-in-hand term
  double build_seconds = 0;

  // The weights of the options (continuation factor 1).
  Weights weights() const { return {1.0, o.object_penetration_weight}; }

  // Anchor targets of a contact set, pairing resolved at the initial hand `x0`.
  std::vector<AnchorTarget> targets(const ContactPoints& mapped, const Eigen::VectorXd& x0) const {
    if (mapped.size() == 0) throw InvalidInputError("pose refinement: the mapped contact is empty");
    if (mapped.points.rows() != mapped.size() || int(mapped.contactness.size()) != mapped.size() ||
        (!mapped.anchor.empty() && int(mapped.anchor.size()) != mapped.size()))
      throw InvalidInputError("pose refinement: contact points, regions, contactness and anchors differ in size");
    const auto& model = layer->model();
    const int S = layer->num_shape();
    hand::HandOutput out = layer->make_output(false);
    layer->forward(x0.data(), x0.data() + 48, x0.data() + 48 + S, out);
    double anchors[96];
    hand::anchor_positions(model, out.verts.data(), anchors);
    std::array<double, hand::kNumAnchors> W{};
    std::array<geom::Vec3, hand::kNumAnchors> sum;
    sum.fill(geom::Vec3::Zero());
    for (int j = 0; j < mapped.size(); ++j) {
      const int r = mapped.region[std::size_t(j)];
      const double g = mapped.contactness[std::size_t(j)];
      if (r < 0 || r >= hand::kNumRegions)
        throw InvalidInputError("pose refinement: contact point " + std::to_string(j) + " has region " +
                                std::to_string(r) + " (0..16 expected)");
      if (!(g > 0) || !std::isfinite(g)) continue;
      const geom::Vec3 p = mapped.points.row(j).transpose();
      int a = mapped.anchor.empty() ? -1 : mapped.anchor[std::size_t(j)];
      if (a < 0 || a >= hand::kNumAnchors || hand::anchor_region(a) != r) {
        double best = std::numeric_limits<double>::infinity();
        for (int c : hand::region_anchors()[std::size_t(r)]) {
          const double d = (geom::Vec3(anchors[3 * c], anchors[3 * c + 1], anchors[3 * c + 2]) - p).squaredNorm();
          if (d < best) best = d, a = c;
        }
      }
      W[std::size_t(a)] += g;
      sum[std::size_t(a)] += g * p;
    }
    double total = 0;
    int n = 0;
    for (double w : W)
      if (w > 0) total += w, ++n;
    if (n == 0) throw InvalidInputError("pose refinement: no mapped point has a positive contactness");
    const double mean = total / n;
    std::vector<AnchorTarget> t;
    for (int a = 0; a < hand::kNumAnchors; ++a) {
      if (!(W[std::size_t(a)] > 0)) continue;
      const double tip = hand::is_tip_region(hand::anchor_region(a)) ? 1.0 : o.non_tip_anchor_weight;
      geom::Vec3 c = sum[std::size_t(a)] / W[std::size_t(a)];
      if (o.centroids_on_surface) c = grid->bvh().closest_point(c).point;
      t.push_back({a, o.contact_weight * std::sqrt(tip * W[std::size_t(a)] / mean), c});
    }
    return t;
  }

  // Energy at x; with jac, its Gauss-Newton gradient g = J^T r (and H = J^T J when H given).
  RefineEnergy evaluate(const Eigen::VectorXd& x, const Eigen::VectorXd& prior, const std::vector<AnchorTarget>& targets,
                        hand::HandOutput& out, Eigen::MatrixXd* H, Eigen::VectorXd* g, double* contact_mm,
                        double* penetration_mm, const Weights& weights) const {
    const double penetration_scale = weights.penetration_scale, object_weight = weights.object;
    const int S = layer->num_shape();
    const int P = layer->num_params();
    const bool jac = g != nullptr;
    // Vertex Jacobian rows only for the vertices a term uses this time (the target anchors'
    // 3 vertices each, penetrating vertices, the hand vertices under object samples): a few
    // hundred of the #V.
    layer->forward(x.data(), x.data() + 48, x.data() + 48 + S, out, hand::ForwardOptions{jac, true});
    std::vector<char> have(jac ? std::size_t(out.verts.rows()) : 0, 0);
    auto vertex_rows = [&](int v) {
      if (!have[std::size_t(v)]) layer->vertex_jacobian(out, v), have[std::size_t(v)] = 1;
      return out.d_verts.middleRows(3 * v, 3);
    };
    RefineEnergy e;
    if (H) H->setZero(P, P);
    if (jac) g->setZero(P);
    auto add_row = [&](double r, const Eigen::RowVectorXd& row, double& term) {
      term += r * r;
      if (H) H->selfadjointView<Eigen::Lower>().rankUpdate(row.transpose());
      *g += r * row.transpose();
    };
    // Contact (eq. 4).
    const auto& model = layer->model();
    double anchors[96];
    hand::anchor_positions(model, out.verts.data(), anchors);
    double dist = 0;
    hand::RowMatXd dA(3, P);
    for (const auto& t : targets) {
      const geom::Vec3 A(anchors[3 * t.anchor], anchors[3 * t.anchor + 1], anchors[3 * t.anchor + 2]);
      dist += (A - t.centre).norm();
      if (jac) {  // the anchor's rows, from its three vertices' rows
        for (int v : model.anchor_vertices[std::size_t(t.anchor)]) vertex_rows(v);
        hand::anchor_jacobian_rows(model, out.d_verts, t.anchor, dA);
      }
      for (int c = 0; c < 3; ++c) {
        const double r = t.scale * (A[c] - t.centre[c]);
        if (jac) add_row(r, t.scale * dA.row(c), e.contact);
        else e.contact += r * r;
      }
    }
    if (contact_mm) *contact_mm = targets.empty() ? 0 : 1000 * dist / double(targets.size());
    // Penetration (eq. 6): hand vertices inside the target.
    double deepest = 0;
    for (int v = 0; v < out.verts.rows(); ++v) {
      geom::Vec3 grad;
      const geom::Vec3 p = out.verts.row(v).transpose();
      const double s = grid->value_and_gradient(p, &grad);
      if (s >= 0) continue;
      deepest = std::max(deepest, -s);
      const double w = penetration_scale * o.penetration_weight;
      const double r = w * s;
      if (jac) add_row(r, w * (grad.transpose() * vertex_rows(v)), e.penetration);
      else e.penetration += r * r;
    }
    if (penetration_mm) *penetration_mm = 1000 * deepest;
    // Penetration the other way: target surface samples inside the hand (hand/interior.hpp).
    if (object_weight > 0 && surface.rows() > 0) {
      geom::Mesh posed;
      posed.V = out.verts;
      posed.F = layer->model().faces;
      const double w = penetration_scale * object_weight;
      for (const auto& q : hand::points_inside_hand(posed, surface, jac)) {
        const double r = w * q.depth;
        if (jac) {
          Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(P);
          for (const auto& [v, d] : q.d_vertex) row += w * (d.transpose() * vertex_rows(v));
          add_row(r, row, e.penetration);
        } else {
          e.penetration += r * r;
        }
      }
    }
    // Anatomy (eq. 5): squared hinge on twist / spread / bend of joints 1..15.
    std::vector<hand::Anatomy::LimitResidual> hinges;
    anatomy->limit_residuals(x.head<48>(), hinges, jac);
    for (const auto& h : hinges) {
      const double r = o.anatomy_weight * h.excess;
      if (jac) {
        Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(P);
        row.segment<3>(3 * h.joint) = o.anatomy_weight * h.d_axis_angle;
        add_row(r, row, e.anatomy);
      } else {
        e.anatomy += r * r;
      }
    }
    // Regularisers towards the source grasp: finger pose, shape, translation.
    for (int i = 3; i < P; ++i) {
      const double w = i < 48 ? o.pose_prior_weight : i < 48 + S ? o.shape_prior_weight : o.translation_prior_weight;
      if (w == 0) continue;
      const double r = w * (x[i] - prior[i]);
      e.regulariser += r * r;
      if (H) (*H)(i, i) += w * w;
      if (jac) (*g)[i] += w * r;
    }
    if (H) *H = H->selfadjointView<Eigen::Lower>();
    return e;
  }

  // Levenberg-Marquardt with multiplicative damping (x 4 on a rejected step, / 3 on an
  // accepted one, up to a damping of 1e10) from x, the penetration weight scaled by `scale`; stops on
  // a relative energy decrease below the tolerance or after max_iterations. Returns the
  // iterations run and says why it stopped in `termination`.
  int solve_lm(Eigen::VectorXd& x, const Eigen::VectorXd& x0, const std::vector<AnchorTarget>& targets,
               hand::HandOutput& out, hand::HandOutput& probe, const Weights& weights, std::string& termination) const {
    const int P = layer->num_params();
    Eigen::MatrixXd H;
    Eigen::VectorXd g;
    RefineEnergy e = evaluate(x, x0, targets, out, &H, &g, nullptr, nullptr, weights);
    double lambda = 1e-3;
    termination = "iteration limit (" + std::to_string(o.max_iterations) + ") reached";
    for (int it = 0; it < o.max_iterations; ++it) {
      if (e.total() <= 0) {
        termination = "energy is zero";
        return it;
      }
      bool accepted = false, converged = false;
      // A rejected step is retried with 4x the damping until one decreases the energy or the
      // damping reaches kMaxDamping (the step is then ~1e-10 of the Gauss-Newton step): after
      // a run of accepted steps lambda sits at its floor (1e-7), where a fixed 8 tries
      // (x 65,536) gave up at 6.6e-3, still almost the Gauss-Newton step.
      constexpr double kMaxDamping = 1e10;
      while (!accepted && lambda <= kMaxDamping) {
        Eigen::MatrixXd A = H;
        A.diagonal() += lambda * H.diagonal() + Eigen::VectorXd::Constant(P, 1e-9);
        const Eigen::VectorXd xn = x - A.ldlt().solve(g);
        if (!xn.allFinite()) {
          lambda *= 4;
          continue;
        }
        const RefineEnergy en = evaluate(xn, x0, targets, probe, nullptr, nullptr, nullptr, nullptr, weights);
        if (en.total() < e.total()) {
          converged = e.total() - en.total() < o.tolerance * e.total();
          x = xn;
          lambda = std::max(lambda / 3, 1e-7);
          accepted = true;
        } else {
          lambda *= 4;
        }
      }
      if (!accepted) {
        termination = "no step decreased the energy (damping " + std::to_string(lambda) + ")";
        return it;
      }
      e = evaluate(x, x0, targets, out, &H, &g, nullptr, nullptr, weights);
      if (converged) {
        termination = "converged: relative energy decrease below the tolerance";
        return it + 1;
      }
    }
    return o.max_iterations;
  }

  // Levenberg-Marquardt from `start`, the regulariser's centre and the contact pairing at
  // `init`, once per stage of the penetration continuation (the penalty grows stage by stage
  // while contact holds on).
  ink::HandParams refine(const ink::HandParams& init, const ink::HandParams& start, const ContactPoints& mapped,
                         double object_weight, double penetration_scale, RefineReport* report) const {
    const auto t0 = std::chrono::steady_clock::now();
    check_init(init);
    const int S = layer->num_shape();
    const Eigen::VectorXd x0 = params_to_x(init, S);
    const auto anchor_targets = targets(mapped, x0);
    hand::HandOutput out = layer->make_output(true);
    hand::HandOutput probe = layer->make_output(false);
    RefineReport rep;
    rep.solver = "lm";
    Eigen::VectorXd x = params_to_x(start, S);
    const Weights base{1.0, object_weight};
    rep.before = evaluate(x, x0, anchor_targets, probe, nullptr, nullptr, &rep.contact_error_mm_before,
                          &rep.penetration_mm_before, base);
    std::vector<double> stages = o.penetration_continuation;
    if (stages.empty()) stages = {1.0};
    int total_iterations = 0;
    for (std::size_t stage = 0; stage < stages.size(); ++stage) {
      const Weights w{penetration_scale * stages[stage], object_weight};
      if (stage > 0 && evaluate(x, x0, anchor_targets, probe, nullptr, nullptr, nullptr, nullptr, w).penetration <= 0)
        break;  // nothing left to push out
      total_iterations += solve_lm(x, x0, anchor_targets, out, probe, w, rep.termination);
    }
    rep.iterations = total_iterations;
    rep.after = evaluate(x, x0, anchor_targets, probe, nullptr, nullptr, &rep.contact_error_mm_after,
                         &rep.penetration_mm_after, base);
    rep.seconds = seconds_since(t0);
    if (report) *report = std::move(rep);
    return x_to_params(x, S, init.side);
  }

  void check_init(const ink::HandParams& init) const {
    if (init.side != layer->model().side)
      throw InvalidInputError(std::string("pose refinement: the hand model is a ") +
                              (layer->model().side == hand::Side::Right ? "right" : "left") +
                              " hand but the grasp's hand is " + (init.side == hand::Side::Right ? "right" : "left"));
    if (!init.pose.allFinite() || !init.shape.allFinite() || !init.tsl.allFinite())
      throw InvalidInputError("pose refinement: the initial hand parameters are not finite");
  }
};

Refiner::Refiner(const hand::HandLayer& layer, const geom::Mesh& target, const RefineOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const auto t0 = std::chrono::steady_clock::now();
  if (target.num_faces() == 0) throw InvalidInputError("pose refinement: the target mesh is empty");
  if (int(layer.model().anchor_vertices.size()) != hand::kNumAnchors)
    throw InvalidInputError("pose refinement: the hand model has " +
                            std::to_string(layer.model().anchor_vertices.size()) + " anchors; 32 are needed");
  const auto& o = options;
  if (o.max_iterations < 0 || !(o.sdf_pitch_m > 0) || o.contact_weight < 0 || o.anatomy_weight < 0 ||
      o.penetration_weight < 0 || o.object_penetration_weight < 0 || o.object_samples < 0 || o.pose_prior_weight < 0 || o.shape_prior_weight < 0 ||
      o.translation_prior_weight < 0 || o.non_tip_anchor_weight < 0 || o.adam_iterations < 0 || !(o.adam_lr > 0) ||
      o.adam_patience < 1 || !(o.adam_factor > 0 && o.adam_factor <= 1) ||
      std::any_of(o.penetration_continuation.begin(), o.penetration_continuation.end(),
                  [](double k) { return !(k > 0) || !std::isfinite(k); }))
    throw InvalidInputError(
        "refine options need max_iterations >= 0, sdf_pitch_m > 0, non-negative weights, adam_iterations >= 0, "
        "adam_lr > 0, adam_patience >= 1, 0 < adam_factor <= 1 and positive penetration continuation factors");
  impl_->layer = &layer;
  impl_->o = options;
  // Outside the grid the value grows with the distance to it (positive): a few cells of
  // padding are enough, nothing outside can penetrate.
  impl_->grid = std::make_unique<detail::LazySdfGrid>(target, o.sdf_pitch_m, std::max(3 * o.sdf_pitch_m, 0.006));
  impl_->anatomy = std::make_unique<hand::Anatomy>(layer.model());
  if (o.object_samples > 0)  // for the object-in-hand term, here or in refine_from
    impl_->surface = geom::sample_uniform(target, o.object_samples, 0).points;
  impl_->build_seconds = seconds_since(t0);
}

Refiner::~Refiner() = default;
Refiner::Refiner(Refiner&&) noexcept = default;
Refiner& Refiner::operator=(Refiner&&) noexcept = default;

double Refiner::signed_distance(const geom::Vec3& p) const { return impl_->grid->value(p); }
int Refiner::sdf_nodes_computed() const { return impl_->grid->computed_nodes(); }
double Refiner::build_seconds() const { return impl_->build_seconds; }
const RefineOptions& Refiner::options() const { return impl_->o; }

RefineEnergy Refiner::energy(const ink::HandParams& params, const ink::HandParams& prior, const ContactPoints& mapped,
                             double* contact_error_mm, double* penetration_mm) const {
  const Impl& m = *impl_;
  m.check_init(params);
  const int S = m.layer->num_shape();
  const Eigen::VectorXd x = params_to_x(params, S), x0 = params_to_x(prior, S);
  const auto targets = m.targets(mapped, x0);
  hand::HandOutput out = m.layer->make_output(false);
  return m.evaluate(x, x0, targets, out, nullptr, nullptr, contact_error_mm, penetration_mm, m.weights());
}

ink::HandParams Refiner::refine(const ink::HandParams& init, const ContactPoints& mapped, RefineReport* report) const {
  return impl_->refine(init, init, mapped, impl_->o.object_penetration_weight, 1.0, report);
}

ink::HandParams Refiner::refine_from(const ink::HandParams& init, const ink::HandParams& start,
                                     const ContactPoints& mapped, double object_penetration_weight,
                                     double penetration_scale, RefineReport* report) const {
  require(object_penetration_weight >= 0 && std::isfinite(object_penetration_weight),
          "refine_from: the object-in-hand weight must be finite and >= 0");
  require(penetration_scale > 0 && std::isfinite(penetration_scale), "refine_from: the penetration scale must be > 0");
  require(impl_->surface.rows() > 0 || object_penetration_weight == 0,
          "refine_from: the refiner has no target samples (object_samples = 0)");
  impl_->check_init(start);
  return impl_->refine(init, start, mapped, object_penetration_weight, penetration_scale, report);
}

ink::HandParams Refiner::refine_adam(const ink::HandParams& init, const ContactPoints& mapped,
                                     RefineReport* report) const {
  const auto t0 = std::chrono::steady_clock::now();
  const Impl& m = *impl_;
  m.check_init(init);
  const int S = m.layer->num_shape();
  const int P = m.layer->num_params();
  const Eigen::VectorXd x0 = params_to_x(init, S);
  const auto targets = m.targets(mapped, x0);
  hand::HandOutput out = m.layer->make_output(true);
  RefineReport rep;
  rep.solver = "adam";
  Eigen::VectorXd x = x0, g, mom = Eigen::VectorXd::Zero(P), vel = Eigen::VectorXd::Zero(P);
  const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  double lr = m.o.adam_lr, best = std::numeric_limits<double>::infinity();
  int since_best = 0;
  for (int it = 0; it < m.o.adam_iterations; ++it) {
    const RefineEnergy e = it == 0 ? m.evaluate(x, x0, targets, out, nullptr, &g, &rep.contact_error_mm_before,
                                                &rep.penetration_mm_before, m.weights())
                                   : m.evaluate(x, x0, targets, out, nullptr, &g, nullptr, nullptr, m.weights());
    if (it == 0) rep.before = e;
    // ReduceLROnPlateau (mode min, relative threshold 1e-4).
    if (e.total() < best * (1 - 1e-4)) {
      best = e.total();
      since_best = 0;
    } else if (++since_best > m.o.adam_patience) {
      lr *= m.o.adam_factor;
      since_best = 0;
    }
    g *= 2;  // d(sum r^2)/dx = 2 J^T r
    mom = b1 * mom + (1 - b1) * g;
    vel = b2 * vel + (1 - b2) * g.cwiseProduct(g);
    const double c1 = 1 - std::pow(b1, it + 1), c2 = 1 - std::pow(b2, it + 1);
    x.array() -= lr * (mom.array() / c1) / ((vel.array() / c2).sqrt() + eps);
  }
  if (m.o.adam_iterations == 0) rep.before = m.evaluate(x, x0, targets, out, nullptr, nullptr,
                                                        &rep.contact_error_mm_before, &rep.penetration_mm_before,
                                                        m.weights());
  rep.iterations = m.o.adam_iterations;
  rep.after = m.evaluate(x, x0, targets, out, nullptr, nullptr, &rep.contact_error_mm_after, &rep.penetration_mm_after,
                         m.weights());
  rep.termination = "ran " + std::to_string(m.o.adam_iterations) + " Adam iterations (final rate " +
                    std::to_string(lr) + ")";
  rep.seconds = seconds_since(t0);
  if (report) *report = std::move(rep);
  return x_to_params(x, S, init.side);
}

}  // namespace oakink::tink
