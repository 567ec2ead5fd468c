// The multi-view MANO fit of a sequence: the per-frame energy and its normal equations,
// Levenberg-Marquardt and the Adam reference, the shape fits and the temporal stages.
#include "oakink/annotate/fit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "oakink/annotate/mocap.hpp"
#include "oakink/annotate/temporal.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"

namespace oakink::annotate {
namespace {

constexpr int kP = 51;  // per-frame parameters: pose 48 | wrist translation 3
using Normal = Eigen::Matrix<double, kP, kP>;
using Grad = Eigen::Matrix<double, kP, 1>;
using Block3 = Eigen::Matrix<double, 3, kP>;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Rows 3 i .. 3 i + 2 of a layer Jacobian restricted to the per-frame columns.
Block3 frame_block(const hand::RowMatXd& D, int i, int S) {
  Block3 b;
  b.leftCols<48>() = D.block(3 * i, 0, 3, 48);
  b.rightCols<3>() = D.block(3 * i, 48 + S, 3, 3);
  return b;
}

// Normal equations of a sum of squared residuals.
struct Lsq {
  Normal JtJ = Normal::Zero();
  Grad Jtr = Grad::Zero();
  template <class JacRows, class Res>
  void add(const JacRows& J, const Res& r) {
    JtJ.noalias() += J.transpose() * J;
    Jtr.noalias() += J.transpose() * r;
  }
};

struct Context {
  const hand::HandLayer& layer;
  const FitInput& in;
  const FitOptions& o;
  hand::Anatomy anatomy;
  int S = 0;
  std::vector<int> sil_vertices;
  std::vector<Eigen::Matrix4d> T_object_world;  // per frame
  // The labels' noise (px per coordinate, >= 1) and the robust scale (px): measured on the
  // initialisation when options.adaptive_noise, else 1 and options.robust_px.
  double label_sigma_px = 1, robust_px = 10;
};

// Calls fn(camera, label (px), joint, confidence, X_cam) for every label of frame f that
// counts: confidence at or above the threshold, the fitted joint in front of the camera.
template <class Fn>
void for_each_label(const Context& cx, int f, const hand::Mat21x3& joints, Fn&& fn) {
  const auto& views = cx.in.keypoints.views[f];
  for (std::size_t c = 0; c < cx.in.cameras.size(); ++c) {
    const CaptureCamera& cam = cx.in.cameras[c];
    for (int j = 0; j < 21; ++j) {
      const double conf = views[c].uvc(j, 2);
      if (conf < cx.o.triangulate.min_conf || conf <= 0) continue;
      const Vec3 Xc = cam.to_camera(joints.row(j).transpose());
      if (Xc.z() < 1e-3) continue;
      fn(cam, Vec2(views[c].uvc.row(j).head<2>().transpose()), j, conf, Xc);
    }
  }
}

// One frame's energy. Modes: k3d (against triangulated joints) or the full energy.
struct FrameProblem {
  const Context* ctx = nullptr;
  int f = 0;
  bool k3d = false;
  const TriangulatedHand* tri = nullptr;
  const hand::Mat21x3* prev = nullptr;  // temporal neighbours (second difference)
  const hand::Mat21x3* next = nullptr;
  const Eigen::VectorXd* shape = nullptr;
};

// Energy at (pose, tsl); with `lsq` the Gauss-Newton normal equations (IRLS weights for the
// robust term); with `terms` the per-term report.
double evaluate(const FrameProblem& pr, const hand::Pose48& pose, const Vec3& tsl, hand::HandOutput& out, Lsq* lsq,
                FrameTerms* terms) {
  const Context& cx = *pr.ctx;
  const FitOptions& o = cx.o;
  const int S = cx.S;
  hand::ForwardOptions fo;
  fo.jacobians = lsq != nullptr;
  fo.vertex_jacobians_on_demand = true;  // rows for the silhouette and penetrating vertices only
  cx.layer.forward(pose.data(), pr.shape->data(), tsl.data(), out, fo);
  std::vector<char> have(lsq ? std::size_t(out.verts.rows()) : 0, 0);
  auto vertex_block = [&](int v) {
    if (!have[std::size_t(v)]) cx.layer.vertex_jacobian(out, v), have[std::size_t(v)] = 1;
    return frame_block(out.d_verts, v, S);
  };
  double E = 0;
  if (pr.k3d) {
    for (int j = 0; j < 21; ++j) {
      const double c = pr.tri->conf(j);
      if (c <= 0) continue;
      // Plain least squares: a robust kernel here would freeze the fingers of the flat
      // initial hand, whose joints start centimetres away (measured: 2.7 -> 3.7 mm MPJPE).
      const double s = std::sqrt(c) / o.sigma_k3d_m;
      const Vec3 e = s * (out.keypoints.row(j) - pr.tri->X.row(j)).transpose();
      E += e.squaredNorm();
      if (lsq) lsq->add((s * frame_block(out.d_keypoints, j, S)).eval(), e);
    }
  } else {
    // E_repj: Geman-McClure on the pixel error in units of the labels' noise, weighted by
    // confidence.
    const double ip = 1.0 / cx.label_sigma_px, s2 = (cx.robust_px * ip) * (cx.robust_px * ip);
    double err_sum = 0;
    int err_n = 0;
    for_each_label(cx, pr.f, out.keypoints, [&](const CaptureCamera& cam, const Vec2& label, int j, double conf,
                                                const Vec3& Xc) {
      Eigen::Matrix<double, 2, 3> Jp;
      const Vec2 e = ip * (cam.project_camera(Xc, lsq ? &Jp : nullptr) - label);
      const double sq = e.squaredNorm();
      E += conf * s2 * sq / (s2 + sq);
      err_sum += std::sqrt(sq) * cx.label_sigma_px;
      ++err_n;
      if (lsq) {
        const double w = std::sqrt(conf) * s2 / (s2 + sq);  // sqrt(conf * rho'(sq))
        const Eigen::Matrix<double, 2, kP> J = (w * ip) * (Jp * cam.R * frame_block(out.d_keypoints, j, S));
        lsq->add(J, (w * e).eval());
      }
    });
    if (terms) terms->repj_px = err_n ? err_sum / err_n : 0;
    // E_sh: the tested vertices outside the masks.
    if (o.use_silhouette && !cx.in.masks.empty()) {
      double d_sum = 0;
      int d_n = 0;
      const auto& fields = cx.in.masks[pr.f];
      for (std::size_t c = 0; c < fields.size(); ++c) {
        if (fields[c].empty()) continue;
        const CaptureCamera& cam = cx.in.cameras[c];
        for (int v : cx.sil_vertices) {
          const Vec3 Xc = cam.to_camera(out.verts.row(v).transpose());
          if (Xc.z() < 1e-3) continue;
          Eigen::Matrix<double, 2, 3> Jp;
          const Vec2 uv = cam.project_camera(Xc, lsq ? &Jp : nullptr);
          Vec2 g;
          const double d = fields[c].sample(uv, &g, o.silhouette_cap_px);
          d_sum += d;
          ++d_n;
          if (d <= 0) continue;
          const double r = d / o.sigma_sh_px;
          E += r * r;
          if (lsq && g.squaredNorm() > 0) {
            const Eigen::Matrix<double, 1, kP> J =
                (g.transpose() * Jp * cam.R * vertex_block(v)) / o.sigma_sh_px;
            lsq->add(J, Eigen::Matrix<double, 1, 1>(r));
          }
        }
      }
      if (terms) terms->sh_px = d_n ? d_sum / d_n : 0;
    }
    // E_intp: hand vertices inside the object at its pose.
    if (o.use_penetration && cx.in.object_sdf) {
      const Eigen::Matrix4d& T = cx.T_object_world[pr.f];
      const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
      const Vec3 t = T.topRightCorner<3, 1>();
      double deepest = 0;
      for (int v = 0; v < out.verts.rows(); ++v) {
        const Vec3 p = R * out.verts.row(v).transpose() + t;
        Vec3 g;
        const double sdf = cx.in.object_sdf->value_and_gradient(p, lsq ? &g : nullptr);
        if (sdf >= 0) continue;
        deepest = std::max(deepest, -sdf);
        const double r = -sdf / o.sigma_intp_m;
        E += r * r;
        if (lsq) {
          const Eigen::Matrix<double, 1, kP> J = (-(g.transpose() * R) * vertex_block(v)) / o.sigma_intp_m;
          lsq->add(J, Eigen::Matrix<double, 1, 1>(r));
        }
      }
      if (terms) terms->intp_mm = deepest * 1000;
    }
    // E_smooth: second difference of the joints against the fixed neighbours.
    if (pr.prev && pr.next) {
      double sum = 0;
      for (int j = 0; j < 21; ++j) {
        const Vec3 d = (out.keypoints.row(j) - 0.5 * (pr.prev->row(j) + pr.next->row(j))).transpose();
        sum += d.norm();
        const Vec3 r = d / o.sigma_smooth_m;
        E += r.squaredNorm();
        if (lsq) lsq->add((frame_block(out.d_keypoints, j, S) / o.sigma_smooth_m).eval(), r);
      }
      if (terms) terms->smooth_mm = sum / 21 * 1000;
    }
  }
  // E_anat: joint-limit hinges, and the weak prior on the finger pose.
  thread_local std::vector<hand::Anatomy::LimitResidual> limits;
  cx.anatomy.limit_residuals(pose, limits, lsq != nullptr);
  double worst = 0;
  for (const auto& l : limits) {
    const double r = l.excess / o.sigma_anat_rad;
    E += r * r;
    worst = std::max(worst, std::abs(l.excess));
    if (lsq) {
      Eigen::Matrix<double, 1, kP> J = Eigen::Matrix<double, 1, kP>::Zero();
      J.middleCols<3>(3 * l.joint) = l.d_axis_angle / o.sigma_anat_rad;
      lsq->add(J, Eigen::Matrix<double, 1, 1>(r));
    }
  }
  if (terms) terms->anat_deg = worst * 180 / M_PI;
  const double ip2 = 1.0 / (o.sigma_pose_rad * o.sigma_pose_rad);
  for (int i = 3; i < 48; ++i) {
    E += pose(i) * pose(i) * ip2;
    if (lsq) {
      lsq->JtJ(i, i) += ip2;
      lsq->Jtr(i) += pose(i) * ip2;
    }
  }
  if (terms) terms->energy = E;
  return E;
}

struct SolveResult {
  int iterations = 0;
  bool converged = false;
};

SolveResult solve_lm(const FrameProblem& pr, hand::Pose48& pose, Vec3& tsl, int max_iters, hand::HandOutput& out) {
  SolveResult res;
  Lsq lsq;
  double E = evaluate(pr, pose, tsl, out, &lsq, nullptr);
  double lambda = 1e-3;
  for (int it = 0; it < max_iters; ++it) {
    res.iterations = it + 1;
    Normal A = lsq.JtJ;
    A.diagonal() += lambda * lsq.JtJ.diagonal() + Grad::Constant(1e-9);
    const Grad dx = -A.ldlt().solve(lsq.Jtr);
    const hand::Pose48 pose_new = pose + dx.head<48>();
    const Vec3 tsl_new = tsl + dx.tail<3>();
    Lsq trial;
    const double En = evaluate(pr, pose_new, tsl_new, out, &trial, nullptr);
    if (std::isfinite(En) && En < E) {
      const double rel = (E - En) / std::max(E, 1e-12);
      pose = pose_new;
      tsl = tsl_new;
      E = En;
      lsq = trial;
      lambda = std::max(lambda / 3, 1e-7);
      if (rel < 1e-5 || dx.norm() < 1e-7) {
        res.converged = true;
        break;
      }
    } else {
      lambda *= 4;
      if (lambda > 1e8) {
        res.converged = true;  // no step decreases the energy: a minimum to the solver's precision
        break;
      }
    }
  }
  return res;
}

// POEM's protocol: Adam, gradient norm clipped at 0.1, the rate halved after 50 iterations
// without a relative improvement of 1e-4 (ReduceLROnPlateau), down to 1e-5.
SolveResult solve_adam(const FrameProblem& pr, hand::Pose48& pose, Vec3& tsl, const FitOptions& o,
                       hand::HandOutput& out) {
  Grad m = Grad::Zero(), v = Grad::Zero();
  double lr = o.adam_lr, best = std::numeric_limits<double>::infinity();
  int bad = 0;
  const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  for (int it = 1; it <= o.adam_iters; ++it) {
    Lsq lsq;
    const double E = evaluate(pr, pose, tsl, out, &lsq, nullptr);
    Grad g = 2 * lsq.Jtr;
    const double gn = g.norm();
    if (gn > 0.1) g *= 0.1 / gn;
    m = b1 * m + (1 - b1) * g;
    v = b2 * v + (1 - b2) * g.cwiseProduct(g);
    const Grad mh = m / (1 - std::pow(b1, it)), vh = v / (1 - std::pow(b2, it));
    const Grad step = -lr * mh.cwiseQuotient((vh.cwiseSqrt().array() + eps).matrix());
    pose += step.head<48>();
    tsl += step.tail<3>();
    if (E < best * (1 - 1e-4)) {
      best = E;
      bad = 0;
    } else if (++bad > 50) {
      lr = std::max(lr * 0.5, 1e-5);
      bad = 0;
    }
  }
  return {o.adam_iters, false};
}

// Root rotation and wrist translation that put the shaped rest hand's palm keypoints (wrist
// and the four finger MCPs, or every triangulated joint when they are missing) onto the
// triangulated ones.
void init_root(const Context& cx, const TriangulatedHand& tri, const hand::Mat21x3& rest, hand::Pose48& pose, Vec3& tsl) {
  std::vector<Vec3> model, observed;
  std::vector<double> w;
  for (int j : {0, 5, 9, 13, 17, 1}) {
    if (tri.conf(j) <= 0) continue;
    model.push_back(rest.row(j).transpose());
    observed.push_back(tri.X.row(j).transpose());
    w.push_back(tri.conf(j));
  }
  if (model.size() < 4) {
    model.clear(), observed.clear(), w.clear();
    for (int j = 0; j < 21; ++j) {
      if (tri.conf(j) <= 0) continue;
      model.push_back(rest.row(j).transpose());
      observed.push_back(tri.X.row(j).transpose());
      w.push_back(tri.conf(j));
    }
  }
  RigidFitOptions ro;
  ro.outlier_m = 1e9;  // the k3d stage that follows is the robust one
  const RigidFit rf = fit_rigid(model, observed, w, ro);
  pose.setZero();
  tsl.setZero();
  if (!rf.ok) return;
  const Eigen::Matrix3d R = rf.T.topLeftCorner<3, 3>();
  const Vec3 t = rf.T.topRightCorner<3, 1>();
  const Vec3 J0 = rest.row(0).transpose();  // the root joint is keypoint 0 (wrist)
  pose.head<3>() = hand::axis_angle(R);
  tsl = R * J0 + t - J0;
  (void)cx;
}

// Levenberg-Marquardt over the shape alone: energy(beta, JtJ, Jtr) gives the energy and,
// when JtJ is not null, the normal equations.
template <class Energy>
Eigen::VectorXd solve_shape_lm(const Energy& energy, Eigen::VectorXd beta, int max_iters, double rel_tol) {
  Eigen::MatrixXd JtJ;
  Eigen::VectorXd Jtr;
  double E = energy(beta, &JtJ, &Jtr), lambda = 1e-3;
  for (int it = 0; it < max_iters; ++it) {
    Eigen::MatrixXd A = JtJ;
    A.diagonal() += lambda * JtJ.diagonal();
    const Eigen::VectorXd nb = beta - A.ldlt().solve(Jtr);
    Eigen::MatrixXd J2;
    Eigen::VectorXd g2;
    const double En = energy(nb, &J2, &g2);
    if (En < E) {
      const double rel = (E - En) / std::max(E, 1e-12);
      beta = nb, E = En, JtJ = J2, Jtr = g2;
      lambda = std::max(lambda / 3, 1e-7);
      if (rel < rel_tol) break;
    } else {
      lambda *= 4;
      if (lambda > 1e8) break;
    }
  }
  return beta;
}

// Shape from the median bone lengths of the triangulated joints over the sequence.
Eigen::VectorXd shape_from_bones(const Context& cx, const std::vector<TriangulatedHand>& tri, const std::vector<char>& ok) {
  const int S = cx.S;
  const auto& bones = keypoint_bones();
  std::vector<double> target(bones.size(), -1);
  for (std::size_t b = 0; b < bones.size(); ++b) {
    std::vector<double> L;
    for (std::size_t f = 0; f < tri.size(); ++f) {
      if (!ok[f]) continue;
      const auto [a, c] = bones[b];
      if (tri[f].conf(a) > 0 && tri[f].conf(c) > 0) L.push_back((tri[f].X.row(a) - tri[f].X.row(c)).norm());
    }
    if (L.size() < 3) continue;
    std::nth_element(L.begin(), L.begin() + L.size() / 2, L.end());
    target[b] = L[L.size() / 2];
  }
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(S);
  if (S == 0) return beta;
  hand::HandOutput out = cx.layer.make_output(true);
  const hand::Pose48 zero = hand::Pose48::Zero();
  auto energy = [&](const Eigen::VectorXd& b, Eigen::MatrixXd* JtJ, Eigen::VectorXd* Jtr) {
    hand::ForwardOptions fo;
    fo.jacobians = JtJ != nullptr;
    fo.vertex_jacobians_on_demand = true;  // the keypoints' rows only
    cx.layer.forward(zero.data(), b.data(), nullptr, out, fo);
    double E = (b / cx.o.sigma_shape).squaredNorm();
    if (JtJ) {
      *JtJ = Eigen::MatrixXd::Identity(S, S) / (cx.o.sigma_shape * cx.o.sigma_shape);
      *Jtr = b / (cx.o.sigma_shape * cx.o.sigma_shape);
    }
    for (std::size_t k = 0; k < bones.size(); ++k) {
      if (target[k] < 0) continue;
      const auto [a, c] = bones[k];
      const Vec3 d = (out.keypoints.row(a) - out.keypoints.row(c)).transpose();
      const double r = (d.norm() - target[k]) / cx.o.sigma_bone_m;
      E += r * r;
      if (JtJ) {
        const Eigen::RowVectorXd J = (d.transpose() / d.norm()) *
                                     (out.d_keypoints.block(3 * a, 48, 3, S) - out.d_keypoints.block(3 * c, 48, 3, S)) /
                                     cx.o.sigma_bone_m;
        *JtJ += J.transpose() * J;
        *Jtr += J.transpose() * r;
      }
    }
    return E;
  };
  return solve_shape_lm(energy, beta, 20, 1e-7);
}

// The shape jointly over the frames: reprojection (IRLS) with the poses fixed.
Eigen::VectorXd refine_shape(const Context& cx, const std::vector<FrameFit>& fits, const std::vector<char>& ok,
                             Eigen::VectorXd beta) {
  const int S = cx.S, F = int(fits.size());
  if (S == 0) return beta;
  const FitOptions& o = cx.o;
  const int W = worker_count(o.threads, F);
  std::vector<hand::HandOutput> outs;
  for (int w = 0; w < W; ++w) outs.push_back(cx.layer.make_output(true));
  auto energy = [&](const Eigen::VectorXd& b, Eigen::MatrixXd* JtJ, Eigen::VectorXd* Jtr) {
    std::vector<Eigen::MatrixXd> A(W, Eigen::MatrixXd::Zero(S, S));
    std::vector<Eigen::VectorXd> g(W, Eigen::VectorXd::Zero(S));
    std::vector<double> e(W, 0.0);
    const double ip = 1.0 / cx.label_sigma_px, s2 = (cx.robust_px * ip) * (cx.robust_px * ip);
    parallel_for(F, o.threads, [&](int f, int w) {
      if (!ok[f]) return;
      hand::HandOutput& out = outs[w];
      hand::ForwardOptions fo;
      fo.jacobians = JtJ != nullptr;
      fo.vertex_jacobians_on_demand = true;  // the keypoints' rows only
      cx.layer.forward(fits[f].pose.data(), b.data(), fits[f].tsl.data(), out, fo);
      for_each_label(cx, f, out.keypoints, [&](const CaptureCamera& cam, const Vec2& label, int j, double conf,
                                               const Vec3& Xc) {
        Eigen::Matrix<double, 2, 3> Jp;
        const Vec2 ev = ip * (cam.project_camera(Xc, &Jp) - label);
        const double sq = ev.squaredNorm();
        e[w] += conf * s2 * sq / (s2 + sq);
        if (JtJ) {
          const double wt = std::sqrt(conf) * s2 / (s2 + sq);
          const Eigen::MatrixXd J = (wt * ip) * (Jp * cam.R * out.d_keypoints.block(3 * j, 48, 3, S));
          A[w].noalias() += J.transpose() * J;
          g[w].noalias() += J.transpose() * (wt * ev);
        }
      });
    });
    double E = (b / o.sigma_shape).squaredNorm();
    for (int w = 0; w < W; ++w) E += e[w];
    if (JtJ) {
      *JtJ = Eigen::MatrixXd::Identity(S, S) / (o.sigma_shape * o.sigma_shape);
      *Jtr = b / (o.sigma_shape * o.sigma_shape);
      for (int w = 0; w < W; ++w) *JtJ += A[w], *Jtr += g[w];
    }
    return E;
  };
  return solve_shape_lm(energy, beta, o.iters_shape, 1e-6);
}

}  // namespace

std::string temporal_name(Temporal t) {
  switch (t) {
    case Temporal::None: return "none";
    case Temporal::SecondDifference: return "second-difference";
    case Temporal::Rts: return "rts";
  }
  return "none";
}

Temporal parse_temporal(const std::string& name) {
  if (name == "none") return Temporal::None;
  if (name == "second-difference" || name == "smooth") return Temporal::SecondDifference;
  if (name == "rts" || name == "kalman") return Temporal::Rts;
  throw InvalidInputError("unknown temporal mode '" + name + "' (none, second-difference, rts)");
}

const std::vector<std::pair<int, int>>& keypoint_bones() {
  static const std::vector<std::pair<int, int>> bones = [] {
    std::vector<std::pair<int, int>> b;
    for (int f = 0; f < 5; ++f)
      for (int k = 0; k < 4; ++k) b.emplace_back(k == 0 ? 0 : 1 + 4 * f + k - 1, 1 + 4 * f + k);
    return b;
  }();
  return bones;
}

SequenceFit fit_sequence(const hand::HandLayer& layer, const FitInput& in, const FitOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  const int F = int(in.keypoints.frames.size()), C = int(in.cameras.size());
  require(C >= 2, "annotate fit: at least 2 cameras are needed, " + std::to_string(C) + " given");
  require(F >= 1, "annotate fit: no frames");
  require(int(in.keypoints.views.size()) == F, "annotate fit: one keypoint set per frame");
  for (int f = 0; f < F; ++f)
    require(int(in.keypoints.views[f].size()) == C,
            "annotate fit: frame " + in.keypoints.frames[f] + " has keypoints for " +
                std::to_string(in.keypoints.views[f].size()) + " cameras, " + std::to_string(C) + " expected");
  require(in.masks.empty() || int(in.masks.size()) == F, "annotate fit: masks must be given for every frame or none");
  require(!in.object_sdf || int(in.T_world_object.size()) == F,
          "annotate fit: the object needs one pose per frame (" + std::to_string(in.T_world_object.size()) + " for " +
              std::to_string(F) + " frames)");

  Context cx{layer, in, o, hand::Anatomy(layer.model()), layer.num_shape(), {}, {}, 1.0, o.robust_px};
  for (int v = 0; v < layer.num_vertices(); v += std::max(1, o.silhouette_stride)) cx.sil_vertices.push_back(v);
  for (const auto& T : in.T_world_object) cx.T_object_world.push_back(T.inverse());

  SequenceFit result;
  result.side = layer.model().side == hand::Side::Right ? "right" : "left";
  result.frames.resize(F);
  std::vector<TriangulatedHand> tri(F);
  std::vector<char> ok(F, 0);
  auto t = std::chrono::steady_clock::now();
  parallel_for(F, o.threads, [&](int f, int) {
    tri[f] = triangulate_hand(in.cameras, in.keypoints.views[f], o.triangulate);
    FrameFit& fr = result.frames[f];
    fr.frame = in.keypoints.frames[f];
    for (const auto& v : in.keypoints.views[f])
      if ((v.uvc.col(2).array() >= std::max(o.triangulate.min_conf, 1e-12)).count() >= 6) ++fr.views;
    fr.triangulated = tri[f].joints();
    fr.dropped = tri[f].dropped;
    ok[f] = fr.views >= o.min_views && fr.triangulated >= o.min_joints;
    fr.too_few_views = !ok[f];
  });
  result.times.triangulate_s = seconds_since(t);
  const int n_ok = int(std::count(ok.begin(), ok.end(), 1));
  require(n_ok > 0, "annotate fit: no frame has " + std::to_string(o.min_views) + " views with 6 keypoints and " +
                        std::to_string(o.min_joints) + " triangulated joints");

  t = std::chrono::steady_clock::now();
  Eigen::VectorXd shape = shape_from_bones(cx, tri, ok);
  result.times.shape_s = seconds_since(t);

  const int W = worker_count(o.threads, F);
  std::vector<hand::HandOutput> outs;
  for (int w = 0; w < W; ++w) outs.push_back(layer.make_output(true));
  auto problem = [&](int f, bool k3d) {
    FrameProblem pr;
    pr.ctx = &cx;
    pr.f = f;
    pr.k3d = k3d;
    pr.tri = &tri[f];
    pr.shape = &shape;
    return pr;
  };

  // Initialisation: root by Kabsch, then pose + wrist against the triangulated joints.
  t = std::chrono::steady_clock::now();
  {
    hand::HandOutput rest = layer.make_output(false);
    const hand::Pose48 zero = hand::Pose48::Zero();
    layer.forward(zero.data(), shape.data(), nullptr, rest);
    const hand::Mat21x3 rest_kp = rest.keypoints;
    parallel_for(F, o.threads, [&](int f, int w) {
      if (!ok[f]) return;
      FrameFit& fr = result.frames[f];
      init_root(cx, tri[f], rest_kp, fr.pose, fr.tsl);
      solve_lm(problem(f, true), fr.pose, fr.tsl, o.iters_init, outs[w]);
    });
  }
  // The labels' noise from the initialisation's reprojection errors: their median is
  // 1.1774 sigma for Gaussian noise of sigma per coordinate (Rayleigh).
  if (o.adaptive_noise) {
    std::vector<double> errs;
    hand::HandOutput& out = outs[0];
    for (int f = 0; f < F; ++f) {
      if (!ok[f]) continue;
      layer.forward(result.frames[f].pose.data(), shape.data(), result.frames[f].tsl.data(), out);
      for_each_label(cx, f, out.keypoints, [&](const CaptureCamera& cam, const Vec2& label, int, double, const Vec3& Xc) {
        errs.push_back((cam.project_camera(Xc) - label).norm());
      });
    }
    if (!errs.empty()) {
      std::nth_element(errs.begin(), errs.begin() + errs.size() / 2, errs.end());
      cx.label_sigma_px = std::max(1.0, errs[errs.size() / 2] / 1.1774);
      cx.robust_px = std::max(o.robust_px, 3 * cx.label_sigma_px);
    }
  }
  result.label_sigma_px = cx.label_sigma_px;
  result.robust_px = cx.robust_px;
  result.times.init_s = seconds_since(t);

  // Per frame, the full energy.
  t = std::chrono::steady_clock::now();
  const bool adam = o.solver == Solver::Adam;
  parallel_for(F, o.threads, [&](int f, int w) {
    if (!ok[f]) return;
    FrameFit& fr = result.frames[f];
    const SolveResult s = adam ? solve_adam(problem(f, false), fr.pose, fr.tsl, o, outs[w])
                               : solve_lm(problem(f, false), fr.pose, fr.tsl, o.iters_frame, outs[w]);
    fr.iterations = s.iterations;
    fr.converged = s.converged;
  });
  result.times.frames_s = seconds_since(t);

  t = std::chrono::steady_clock::now();
  if (!adam) {
    if (o.iters_shape > 0) shape = refine_shape(cx, result.frames, ok, shape);
    std::vector<hand::Mat21x3> joints(F);
    auto snapshot = [&] {
      parallel_for(F, o.threads, [&](int f, int w) {
        if (!ok[f]) return;
        layer.forward(result.frames[f].pose.data(), shape.data(), result.frames[f].tsl.data(), outs[w]);
        joints[f] = outs[w].keypoints;
      });
    };
    const int sweeps = o.temporal == Temporal::SecondDifference ? std::max(1, o.sweeps) : 1;
    for (int s = 0; s < sweeps; ++s) {
      if (o.temporal == Temporal::SecondDifference) snapshot();
      parallel_for(F, o.threads, [&](int f, int w) {
        if (!ok[f]) return;
        FrameProblem pr = problem(f, false);
        if (o.temporal == Temporal::SecondDifference && f > 0 && f + 1 < F && ok[f - 1] && ok[f + 1]) {
          pr.prev = &joints[f - 1];
          pr.next = &joints[f + 1];
        }
        FrameFit& fr = result.frames[f];
        const SolveResult r = solve_lm(pr, fr.pose, fr.tsl, o.iters_sweep, outs[w]);
        fr.iterations += r.iterations;
        fr.converged = fr.converged || r.converged;
      });
    }
    if (o.temporal == Temporal::Rts) {
      // Each run of consecutive fitted frames, parameter by parameter.
      for (int a = 0; a < F;) {
        if (!ok[a]) {
          ++a;
          continue;
        }
        int b = a;
        while (b < F && ok[b]) ++b;
        // The root rotation relative to the run's first frame (axis-angle near pi flips).
        const Eigen::Matrix3d R0 = hand::rodrigues(result.frames[a].pose.head<3>());
        for (int f = a; f < b; ++f)
          result.frames[f].pose.head<3>() =
              hand::axis_angle(R0.transpose() * hand::rodrigues(result.frames[f].pose.head<3>()));
        for (int p = 0; p < kP; ++p) {
          std::vector<double> x;
          for (int f = a; f < b; ++f) x.push_back(p < 48 ? result.frames[f].pose(p) : result.frames[f].tsl(p - 48));
          if (p < 48)
            rts_smooth(x, 1.0 / o.fps, o.rts_pose_rad, o.rts_accel_pose);
          else
            rts_smooth(x, 1.0 / o.fps, o.rts_tsl_m, o.rts_accel_tsl);
          for (int f = a; f < b; ++f) (p < 48 ? result.frames[f].pose(p) : result.frames[f].tsl(p - 48)) = x[f - a];
        }
        for (int f = a; f < b; ++f)
          result.frames[f].pose.head<3>() = hand::axis_angle(R0 * hand::rodrigues(result.frames[f].pose.head<3>()));
        a = b;
      }
    }
  }
  result.times.temporal_s = seconds_since(t);

  // Frames with too few views: linear between the nearest fitted frames (or the nearest one).
  for (int f = 0; f < F; ++f) {
    if (ok[f]) continue;
    int a = f - 1, b = f + 1;
    while (a >= 0 && !ok[a]) --a;
    while (b < F && !ok[b]) ++b;
    FrameFit& fr = result.frames[f];
    if (a >= 0 && b < F) {
      const double s = double(f - a) / double(b - a);
      fr.pose = (1 - s) * result.frames[a].pose + s * result.frames[b].pose;
      fr.tsl = (1 - s) * result.frames[a].tsl + s * result.frames[b].tsl;
    } else {
      const int n = a >= 0 ? a : b;
      fr.pose = result.frames[n].pose;
      fr.tsl = result.frames[n].tsl;
    }
    fr.interpolated = true;
  }

  // Outputs and the per-term report at the final parameters.
  parallel_for(F, o.threads, [&](int f, int w) {
    FrameFit& fr = result.frames[f];
    FrameProblem pr = problem(f, false);
    evaluate(pr, fr.pose, fr.tsl, outs[w], nullptr, &fr.terms);
    fr.joints = outs[w].keypoints;
    fr.verts = outs[w].verts;
  });
  // Second differences of the final joints, for the report.
  for (int f = 1; f + 1 < F; ++f) {
    double sum = 0;
    for (int j = 0; j < 21; ++j)
      sum += (result.frames[f].joints.row(j) - 0.5 * (result.frames[f - 1].joints.row(j) + result.frames[f + 1].joints.row(j)))
                 .norm();
    result.frames[f].terms.smooth_mm = sum / 21 * 1000;
  }
  result.shape = shape;
  result.times.total_s = seconds_since(t_start);
  return result;
}

}  // namespace oakink::annotate
