// Fit-against-truth scores of the synthetic capture benchmark.
#include "oakink/annotate/evaluate.hpp"

#include <Eigen/SVD>
#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/procrustes.hpp"

namespace oakink::annotate {
namespace {

// Running NaN-skipping means of a FrameScore's fields.
struct Means {
  double s[10] = {0};
  int n[10] = {0};
  static double* field(FrameScore& f, int i) {
    double* p[10] = {&f.mpjpe_mm,       &f.mpjpe_rel_mm,         &f.pa_mpjpe_mm, &f.mpvpe_mm,    &f.mpvpe_rel_mm,
                     &f.penetration_mm, &f.truth_penetration_mm, &f.contact_iou, &f.object_t_mm, &f.object_r_deg};
    return p[i];
  }
  void add(FrameScore f) {
    for (int i = 0; i < 10; ++i) {
      const double v = *field(f, i);
      if (std::isfinite(v)) s[i] += v, ++n[i];
    }
  }
  FrameScore mean() const {
    FrameScore m;
    m.frame = "mean";
    for (int i = 0; i < 10; ++i) *field(m, i) = n[i] ? s[i] / n[i] : kNaN;
    return m;
  }
};

double mean_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).rowwise().norm().mean(); }

}  // namespace

double procrustes_error(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& gt) {
  const geom::MatX3d P = pred, G = gt;
  if ((P.rowwise() - P.colwise().mean()).norm() < 1e-12 || (G.rowwise() - G.colwise().mean()).norm() < 1e-12) return kNaN;
  return mean_distance(geom::align_similarity(P, G), gt);
}

SequenceScore score_sequence(const hand::HandLayer& layer, const SimulatedSequence& truth, const FitRecord& fit,
                             const ObjectModel* object) {
  SequenceScore out;
  out.sequence = truth.name;
  out.fit_seconds = fit.times.total_s;
  require(fit.frames.size() == truth.frames.size(), "annotate eval: the fit of " + truth.name + " has " +
                                                        std::to_string(fit.frames.size()) + " frames, the truth " +
                                                        std::to_string(truth.frames.size()));
  Means means;
  const int F = int(truth.frames.size());
  std::vector<hand::Mat21x3> fit_joints(F);
  for (int f = 0; f < F; ++f) {
    const TruthFrame& t = truth.frames[f];
    const FitFrameRecord& r = fit.frames[f];
    require(r.frame == t.frame, "annotate eval: frame " + r.frame + " of the fit is " + t.frame + " in the truth");
    FrameScore s;
    s.frame = t.frame;
    s.flagged = !r.converged || r.too_few_views || r.interpolated;
    if (r.has_hand && (r.too_few_views || r.interpolated)) s.flagged = true;
    fit_joints[f] = r.joints;
    // Joints over the valid ones (all for a MANO fit).
    std::vector<int> valid;
    for (int k = 0; k < 21; ++k)
      if (r.joint_valid(k) > 0) valid.push_back(k);
    if (!valid.empty()) {
      Eigen::MatrixXd P(valid.size(), 3), G(valid.size(), 3);
      for (std::size_t i = 0; i < valid.size(); ++i) P.row(i) = r.joints.row(valid[i]), G.row(i) = t.joints.row(valid[i]);
      s.mpjpe_mm = 1000 * mean_distance(P, G);
      if (valid.size() >= 4) s.pa_mpjpe_mm = 1000 * procrustes_error(P, G);
      if (r.joint_valid(0) > 0) {
        const Eigen::RowVector3d dp = r.joints.row(0), dg = t.joints.row(0);
        s.mpjpe_rel_mm = 1000 * mean_distance(P.rowwise() - dp, G.rowwise() - dg);
      }
    }
    hand::RowMatXd gt_verts = world_vertices(layer, t.pose, truth.shape, t.tsl);
    if (r.has_hand) {
      require(r.verts.rows() == gt_verts.rows(), "annotate eval: the fit's hand has " + std::to_string(r.verts.rows()) +
                                                     " vertices, the truth's model " + std::to_string(gt_verts.rows()));
      s.mpvpe_mm = 1000 * mean_distance(r.verts, gt_verts);
      const Eigen::RowVector3d dp = r.joints.row(0), dg = t.joints.row(0);
      s.mpvpe_rel_mm = 1000 * mean_distance(r.verts.rowwise() - dp, gt_verts.rowwise() - dg);
    }
    if (r.T_world_object) {
      const Eigen::Matrix4d& T = *r.T_world_object;
      s.object_t_mm = 1000 * (T.topRightCorner<3, 1>() - t.T_world_object.topRightCorner<3, 1>()).norm();
      const Eigen::Matrix3d dR = T.topLeftCorner<3, 3>().transpose() * t.T_world_object.topLeftCorner<3, 3>();
      s.object_r_deg = Eigen::AngleAxisd(dR).angle() * 180 / M_PI;
    }
    if (object && object->sdf) {
      // Contact: hand vertices within 2 mm of the object surface (or inside).
      auto contact = [&](const hand::RowMatXd& V, const Eigen::Matrix4d& T_wo, double* deepest) {
        const Eigen::Matrix4d T_ow = T_wo.inverse();
        std::vector<char> c(V.rows(), 0);
        double d = 0;
        for (int v = 0; v < V.rows(); ++v) {
          const Vec3 p = T_ow.topLeftCorner<3, 3>() * V.row(v).transpose() + T_ow.topRightCorner<3, 1>();
          const double sdf = object->sdf->value(p);
          c[v] = sdf < 0.002;
          d = std::max(d, -sdf);
        }
        *deepest = d;
        return c;
      };
      double dt = 0;
      const std::vector<char> ct = contact(gt_verts, t.T_world_object, &dt);
      s.truth_penetration_mm = 1000 * dt;
      if (r.has_hand) {
        double df = 0;
        const std::vector<char> cf = contact(r.verts, r.T_world_object ? *r.T_world_object : t.T_world_object, &df);
        s.penetration_mm = 1000 * df;
        int inter = 0, uni = 0, nt = 0;
        for (std::size_t v = 0; v < ct.size(); ++v) {
          inter += ct[v] && cf[v];
          uni += ct[v] || cf[v];
          nt += ct[v];
        }
        if (nt >= 10) s.contact_iou = double(inter) / double(uni);
      }
    }
    out.flagged += s.flagged;
    means.add(s);
    out.frames.push_back(s);
  }
  out.mean = means.mean();
  // Jitter over frames where every joint is valid in three consecutive frames.
  auto jitter = [&](auto joints_of, auto valid_of) {
    double sum = 0;
    int n = 0;
    for (int f = 1; f + 1 < F; ++f) {
      for (int k = 0; k < 21; ++k) {
        if (!valid_of(f - 1, k) || !valid_of(f, k) || !valid_of(f + 1, k)) continue;
        sum += (joints_of(f + 1).row(k) - 2 * joints_of(f).row(k) + joints_of(f - 1).row(k)).norm();
        ++n;
      }
    }
    return n ? sum / n * fit.fps * fit.fps : kNaN;
  };
  out.jitter_fit = jitter([&](int f) -> const hand::Mat21x3& { return fit_joints[f]; },
                          [&](int f, int k) { return fit.frames[f].joint_valid(k) > 0; });
  out.jitter_truth = jitter([&](int f) -> const hand::Mat21x3& { return truth.frames[f].joints; },
                            [&](int, int) { return true; });
  return out;
}

void summarise(EvalReport& report) {
  Means m;
  double jf = 0, jt = 0, secs = 0;
  int nj = 0, flagged = 0;
  for (const auto& s : report.sequences) {
    for (const auto& f : s.frames) m.add(f);
    if (std::isfinite(s.jitter_fit)) jf += s.jitter_fit, jt += s.jitter_truth, ++nj;
    secs += s.fit_seconds;
    flagged += s.flagged;
  }
  report.overall = SequenceScore();
  report.overall.sequence = "all";
  report.overall.mean = m.mean();
  report.overall.jitter_fit = nj ? jf / nj : kNaN;
  report.overall.jitter_truth = nj ? jt / nj : kNaN;
  report.overall.fit_seconds = secs;
  report.overall.flagged = flagged;
}

}  // namespace oakink::annotate
