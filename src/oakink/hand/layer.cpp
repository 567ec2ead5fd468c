#include "oakink/hand/layer.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"

namespace oakink::hand {
namespace {

// The scalar functions of Rodrigues' formula and their derivatives, t2 = theta^2:
// a = sin t / t, b = (1 - cos t) / t^2, c = (t - sin t) / t^3, da = a'(t) / t, db = b'(t) / t.
// Below t = 0.1 the direct formulas lose digits to cancellation (db: eps / t^4), so a
// Taylor series is used there; 7 terms leave a truncation error below 1e-20.
struct RodriguesCoeffs {
  double a, b, c, da, db;
};

RodriguesCoeffs rodrigues_coeffs(double t2) {
  RodriguesCoeffs k{};
  if (t2 < 0.01) {
    // Series in t2: a = sum (-1)^n t2^n / (2n+1)!, b = .../(2n+2)!, c = .../(2n+3)!,
    // da = sum_{n>=1} (-1)^n 2n t2^(n-1) / (2n+1)!, db = sum_{n>=1} (-1)^n 2n t2^(n-1) / (2n+2)!.
    double pw = 1.0;  // (-t2)^n
    double fact = 1.0;  // (2n+1)!
    for (int n = 0; n < 8; ++n) {
      if (n > 0) fact *= double(2 * n) * double(2 * n + 1);
      const double f1 = fact, f2 = fact * double(2 * n + 2), f3 = f2 * double(2 * n + 3);
      k.a += pw / f1;
      k.b += pw / f2;
      k.c += pw / f3;
      // derivative terms use (-1)^(n+1) 2(n+1) t2^n / (2n+3)! and / (2n+4)!
      k.da += -pw * double(2 * (n + 1)) / f3;
      k.db += -pw * double(2 * (n + 1)) / (f3 * double(2 * n + 4));
      pw *= -t2;
    }
    return k;
  }
  const double t = std::sqrt(t2), s = std::sin(t), co = std::cos(t);
  k.a = s / t;
  k.b = (1.0 - co) / t2;
  k.c = (t - s) / (t2 * t);
  k.da = (t * co - s) / (t2 * t);
  k.db = (t * s - 2.0 * (1.0 - co)) / (t2 * t2);
  return k;
}

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d K;
  K << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return K;
}

Eigen::Vector3d quaternion_to_axis_angle(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (!(n > 0) || !std::isfinite(n)) throw InvalidInputError("quaternion has zero or non-finite norm.");
  w /= n, x /= n, y /= n, z /= n;
  if (w < 0) w = -w, x = -x, y = -y, z = -z;
  const double s = std::sqrt(x * x + y * y + z * z);
  // theta = 2 atan2(s, w); r = v * theta / s, with theta / s -> 2 / w as s -> 0.
  const double scale = s < 1e-12 ? 2.0 / w : 2.0 * std::atan2(s, w) / s;
  return Eigen::Vector3d(x, y, z) * scale;
}

// R, optionally dR/dr_c and the right Jacobian Jr = I - b K + c K^2 (dR/dr_c = R [Jr e_c]x).
void rodrigues_full(const Eigen::Vector3d& r, Eigen::Matrix3d& R, std::array<Eigen::Matrix3d, 3>* dR,
                    Eigen::Matrix3d* Jr) {
  const RodriguesCoeffs k = rodrigues_coeffs(r.squaredNorm());
  const Eigen::Matrix3d K = skew(r);
  const Eigen::Matrix3d K2 = K * K;
  R = Eigen::Matrix3d::Identity() + k.a * K + k.b * K2;
  if (Jr) *Jr = Eigen::Matrix3d::Identity() - k.b * K + k.c * K2;
  if (!dR) return;
  for (int c = 0; c < 3; ++c) {
    const Eigen::Matrix3d Ec = skew(Eigen::Vector3d::Unit(c));
    (*dR)[c] = (k.da * r[c]) * K + k.a * Ec + (k.db * r[c]) * K2 + k.b * (Ec * K + K * Ec);
  }
}
}  // namespace

void rodrigues(const Eigen::Vector3d& r, Eigen::Matrix3d& R, std::array<Eigen::Matrix3d, 3>* dR) {
  rodrigues_full(r, R, dR, nullptr);
}

Eigen::Matrix3d rodrigues(const Eigen::Vector3d& r) {
  Eigen::Matrix3d R;
  rodrigues(r, R, nullptr);
  return R;
}

Eigen::Vector3d axis_angle(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return quaternion_to_axis_angle(q.w(), q.x(), q.y(), q.z());
}

Pose48 pose_from_axis_angle(const HandModel& model, const double* aa48, bool flat_hand_mean) {
  Pose48 p = Eigen::Map<const Pose48>(aa48);
  if (!p.allFinite()) throw InvalidInputError("pose holds non-finite values.");
  if (!flat_hand_mean) {
    if (model.hands_mean.size() != 45)
      throw InvalidInputError("flat_hand_mean = false needs the model's hands_mean (45 values); model '" +
                              model.name + "' has none.");
    p.tail<45>() += model.hands_mean;
  }
  return p;
}

Pose48 pose_from_pca(const HandModel& model, const Eigen::Vector3d& root, const Eigen::VectorXd& coeffs,
                     bool flat_hand_mean) {
  const Eigen::Index C = model.hands_components.rows();
  if (coeffs.size() > C)
    throw InvalidInputError("pca has " + std::to_string(coeffs.size()) + " coefficients, but model '" + model.name +
                            "' has " + std::to_string(C) + " components.");
  if (!coeffs.allFinite() || !root.allFinite()) throw InvalidInputError("pca pose holds non-finite values.");
  Pose48 p;
  p.head<3>() = root;
  p.tail<45>().setZero();
  for (Eigen::Index i = 0; i < coeffs.size(); ++i) p.tail<45>() += coeffs[i] * model.hands_components.row(i).transpose();
  if (!flat_hand_mean) {
    if (model.hands_mean.size() != 45)
      throw InvalidInputError("flat_hand_mean = false needs the model's hands_mean (45 values).");
    p.tail<45>() += model.hands_mean;
  }
  return p;
}

Pose48 pose_from_quaternions(const double* q) {
  Pose48 p;
  for (int j = 0; j < 16; ++j) p.segment<3>(3 * j) = quaternion_to_axis_angle(q[4 * j], q[4 * j + 1], q[4 * j + 2], q[4 * j + 3]);
  return p;
}

HandModel mirror_model(const HandModel& in) {
  HandModel m = in;
  m.side = in.side == Side::Right ? Side::Left : Side::Right;
  for (const auto& [a, b] : {std::pair<std::string, std::string>{"right", "left"}, {"RIGHT", "LEFT"}, {"Right", "Left"}}) {
    const auto pos = in.name.find(in.side == Side::Right ? a : b);
    if (pos != std::string::npos) {
      m.name = in.name;
      m.name.replace(pos, (in.side == Side::Right ? a : b).size(), in.side == Side::Right ? b : a);
      break;
    }
  }
  const int V = in.num_vertices();
  m.v_template.col(0) *= -1;
  for (int v = 0; v < V; ++v) m.shapedirs.row(3 * v) *= -1;
  // M P f = P' f' with f' = vec(M (R - I) M): entry (c, (j, a, b)) picks up m_c m_a m_b.
  const double mm[3] = {-1, 1, 1};
  for (int v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c)
      for (int j = 0; j < 15; ++j)
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) m.posedirs(3 * v + c, 9 * j + 3 * a + b) *= mm[c] * mm[a] * mm[b];
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) std::swap(m.faces(f, 1), m.faces(f, 2));
  for (int k = 0; k < 15; ++k)
    for (int c = 1; c < 3; ++c) {
      if (m.hands_components.rows() > 0) m.hands_components.col(3 * k + c) *= -1;
      if (m.hands_mean.size() == 45) m.hands_mean[3 * k + c] *= -1;
    }
  return m;
}

Pose48 mirror_pose(const Pose48& pose) {
  Pose48 p = pose;
  for (int j = 0; j < 16; ++j) p[3 * j + 1] *= -1, p[3 * j + 2] *= -1;
  return p;
}

HandLayer::HandLayer(HandModel model) : model_(std::move(model)) {
  validate(model_);
  V_ = model_.num_vertices();
  S_ = model_.num_shape();
  has_posedirs_ = (model_.posedirs.array() != 0.0).any();
  J_template_ = model_.J_regressor * model_.v_template;
  // J_shapedirs(3j + c, s) = sum_v Jreg(j, v) shapedirs(3v + c, s).
  J_shapedirs_ = RowMatXd::Zero(48, S_);
  for (int j = 0; j < 16; ++j)
    for (int v = 0; v < V_; ++v) {
      const double w = model_.J_regressor(j, v);
      if (w == 0.0) continue;
      for (int c = 0; c < 3; ++c) J_shapedirs_.row(3 * j + c) += w * model_.shapedirs.row(3 * v + c);
    }
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 16; ++j) {
      int a = j;
      while (a != -1 && a != k) a = model_.parents[a];
      in_subtree_[k][j] = (a == k);
    }
  skin_begin_.assign(V_ + 1, 0);
  active_begin_.assign(V_ + 1, 0);
  for (int v = 0; v < V_; ++v) {
    std::array<bool, 16> active{};
    for (int j = 0; j < 16; ++j) {
      const double w = model_.weights(v, j);
      if (w == 0.0) continue;  // exact zeros only: every nonzero weight is kept
      skin_joint_.push_back(j);
      skin_weight_.push_back(w);
      for (int a = j; a != -1; a = model_.parents[a]) active[a] = true;
    }
    skin_begin_[v + 1] = int(skin_joint_.size());
    for (int k = 0; k < 16; ++k)
      if (active[k]) active_joint_.push_back(k);
    active_begin_[v + 1] = int(active_joint_.size());
  }
  for (int j = 0; j < 16; ++j) {
    joint_skin_begin_[j] = int(joint_skin_vertex_.size());
    for (int v = 0; v < V_; ++v)
      if (model_.weights(v, j) != 0.0) joint_skin_vertex_.push_back(v), joint_skin_weight_.push_back(model_.weights(v, j));
  }
  joint_skin_begin_[16] = int(joint_skin_vertex_.size());
  // forward_many's blend matrix [shapedirs | posedirs] and its float32 copies.
  blend_cols_ = S_ + (has_posedirs_ ? 135 : 0);
  const std::size_t M = std::size_t(3) * V_;
  blend64_.resize(M * blend_cols_);
  for (std::size_t i = 0; i < M; ++i) {
    for (int s = 0; s < S_; ++s) blend64_[s * M + i] = model_.shapedirs(Eigen::Index(i), s);
    if (has_posedirs_)
      for (int k = 0; k < 135; ++k) blend64_[(S_ + k) * M + i] = model_.posedirs(Eigen::Index(i), k);
  }
  blend32_.assign(blend64_.begin(), blend64_.end());
  v_template32_.assign(model_.v_template.data(), model_.v_template.data() + 3 * V_);
  skin_weight32_.assign(skin_weight_.begin(), skin_weight_.end());
}

HandOutput HandLayer::make_output(bool jac) const {
  HandOutput out;
  prepare(out, jac);
  return out;
}

void HandLayer::prepare(HandOutput& out, bool jac) const {
  if (out.verts.rows() != V_) {
    out.verts.setZero(V_, 3);
    out.v_shaped.setZero(V_, 3);
    out.v_posed.setZero(V_, 3);
    out.pattern_ready = false;
    out.feature.setZero();
  }
  if (!jac) {
    out.has_jacobians = false;
    return;
  }
  const int P = num_params();
  if (out.d_verts.rows() != 3 * V_ || out.d_verts.cols() != P || out.d_joints.cols() != P ||
      out.d_keypoints.cols() != P || out.D.cols() != S_)
    out.pattern_ready = false;
  if (!out.pattern_ready) {
    // Entries that never change (zeros outside each vertex's active joints, tsl identity).
    out.d_verts.setZero(3 * V_, P);
    out.d_joints.setZero(48, P);
    out.d_keypoints.setZero(63, P);
    out.D.setZero(48, S_);
    out.E.setZero(48, S_);
    const int t0 = kPoseDim + S_;
    for (int v = 0; v < V_; ++v)
      for (int c = 0; c < 3; ++c) out.d_verts(3 * v + c, t0 + c) = 1.0;
    for (int j = 0; j < 16; ++j)
      for (int c = 0; c < 3; ++c) out.d_joints(3 * j + c, t0 + c) = 1.0;
    for (int k = 0; k < 21; ++k)
      for (int c = 0; c < 3; ++c) out.d_keypoints(3 * k + c, t0 + c) = 1.0;
    out.pattern_ready = true;
  }
}

// Kinematic chain: G_j = G_parent [R_j | J_j - J_parent].
void HandLayer::chain(const std::array<Eigen::Matrix3d, 16>& R, const Mat16x3& J, Mat16x3& origin,
                      std::array<Eigen::Matrix<double, 3, 4>, 16>& A) const {
  std::array<Eigen::Matrix3d, 16> Grot;
  for (int j = 0; j < 16; ++j) {
    const int p = model_.parents[j];
    const Eigen::Vector3d Jj = J.row(j).transpose();
    Eigen::Vector3d t;
    if (p < 0) {
      Grot[j] = R[j];
      t = Jj;
    } else {
      Grot[j].noalias() = Grot[p] * R[j];
      t = origin.row(p).transpose() + Grot[p] * (Jj - J.row(p).transpose());
    }
    origin.row(j) = t.transpose();
    A[j].leftCols<3>() = Grot[j];
    A[j].col(3) = t - Grot[j] * Jj;
  }
}

void HandLayer::forward(const Pose48& pose, const Eigen::VectorXd& shape, const Eigen::Vector3d& tsl,
                        HandOutput& out, const ForwardOptions& options) const {
  if (shape.size() != 0 && shape.size() != S_)
    throw InvalidInputError("shape has " + std::to_string(shape.size()) + " values, expected " + std::to_string(S_) +
                            ".");
  forward(pose.data(), shape.size() ? shape.data() : nullptr, tsl.data(), out, options);
}

void HandLayer::forward(const double* pose, const double* shape, const double* tsl_ptr, HandOutput& out,
                        const ForwardOptions& options) const {
  const bool jac = options.jacobians;
  prepare(out, jac);
  const Eigen::Vector3d tsl = tsl_ptr ? Eigen::Vector3d(tsl_ptr[0], tsl_ptr[1], tsl_ptr[2]) : Eigen::Vector3d::Zero();

  // Local rotations (and their derivatives when Jacobians are wanted).
  for (int j = 0; j < 16; ++j)
    rodrigues_full(Eigen::Vector3d(pose[3 * j], pose[3 * j + 1], pose[3 * j + 2]), out.R[j],
                   jac ? &out.dR[j] : nullptr, jac ? &out.W[j] : nullptr);

  // Shape: v_shaped = v_template + shapedirs * beta, J = J_regressor * v_shaped.
  Eigen::Map<Eigen::VectorXd> vs(out.v_shaped.data(), 3 * V_);
  const Eigen::Map<const Eigen::VectorXd> vt(model_.v_template.data(), 3 * V_);
  out.J = J_template_;
  if (shape && S_ > 0) {
    const Eigen::Map<const Eigen::VectorXd> beta(shape, S_);
    vs.noalias() = model_.shapedirs * beta;
    vs += vt;
    Eigen::Map<Eigen::Matrix<double, 48, 1>> Jv(out.J.data());
    Jv.noalias() += J_shapedirs_ * beta;
  } else {
    vs = vt;
  }

  // Pose blend shapes (skipped when posedirs is all zero, e.g. the open hand).
  const double* vp = out.v_shaped.data();
  if (has_posedirs_) {
    for (int j = 1; j < 16; ++j) {
      Eigen::Matrix3d M = out.R[j] - Eigen::Matrix3d::Identity();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out.feature[9 * (j - 1) + 3 * r + c] = M(r, c);
    }
    Eigen::Map<Eigen::VectorXd> vpm(out.v_posed.data(), 3 * V_);
    vpm.noalias() = model_.posedirs * out.feature;
    vpm += vs;
    vp = out.v_posed.data();
  }

  chain(out.R, out.J, out.origin, out.A);
  for (int j = 0; j < 16; ++j) {
    const Eigen::Vector3d t = out.origin.row(j).transpose() + tsl;
    Eigen::Matrix4d& T = out.transforms[j];
    T.setIdentity();
    T.topLeftCorner<3, 3>() = out.A[j].leftCols<3>();
    T.block<3, 1>(0, 3) = t;
    out.joints.row(j) = t.transpose();
  }

  // Linear blend skinning over the nonzero weights.
  double* vo = out.verts.data();
  // T = sum_n w_n A_j (column-major 3 x 4) in twelve scalars the compiler keeps in registers
  // (an Eigen temporary went through the stack, and its reloads stalled).
  for (int v = 0; v < V_; ++v) {
    double T[12] = {};
    for (int n = skin_begin_[v]; n < skin_begin_[v + 1]; ++n) {
      const double w = skin_weight_[n];
      const double* a = out.A[skin_joint_[n]].data();
      for (int i = 0; i < 12; ++i) T[i] += w * a[i];
    }
    const double p0 = vp[3 * v], p1 = vp[3 * v + 1], p2 = vp[3 * v + 2];
    // The sums in the order Eigen's 3 x 3 product took (rows 0-1 as one packet, row 2 reduced),
    // so the vertices keep their last bits.
    for (int r = 0; r < 2; ++r) vo[3 * v + r] = T[r] * p0 + T[3 + r] * p1 + T[6 + r] * p2 + T[9 + r] + tsl[r];
    vo[3 * v + 2] = T[2] * p0 + (T[5] * p1 + T[8] * p2) + T[11] + tsl[2];
  }

  // 21 keypoints.
  for (int k = 0; k < 21; ++k) {
    const int src = kKeypointOrder[k];
    if (src < 16)
      out.keypoints.row(k) = out.joints.row(src);
    else
      out.keypoints.row(k) = out.verts.row(model_.tip_vertex_ids[src - 16]);
  }
  out.has_jacobians = jac;
  if (jac) jacobians(out, !options.vertex_jacobians_on_demand);
}

// Derivation (see layer.hpp for the forward equations).
// Pose: perturbing r_k by dr turns everything below joint k about the posed joint
// o_k = G_k.t with world angular velocity W_k dr, W_k = G_k.R Jr(r_k) (Jr: right Jacobian of
// SO(3), since dR/dr_c = R [Jr e_c]x). A vertex v = sum_j w_j A_j p moves by
// W_k dr x q_k with q_k = sum_{j below k} w_j (A_j p - o_k); so dv/dr_k = -[q_k]x W_k.
// Pose blend shapes add T.R posedirs_k dvec(R_k)/dr_k with T = sum_j w_j A_j.
// Shape: dp/dbeta = shapedirs_v, dJ/dbeta = J_regressor shapedirs; rotations do not depend
// on beta, so d(G_j.t) = D_j = D_p + G_p.R (dJ_j - dJ_p) and d(A_j.t) = E_j = D_j - G_j.R dJ_j;
// dv/dbeta = T.R shapedirs_v + sum_j w_j E_j.
void HandLayer::shape_derivative_of_joint(HandOutput& out, int j) const {
  const int p = model_.parents[j];
  // Written as copies and in-place products so that no temporary is allocated.
  const auto dJj = J_shapedirs_.middleRows(3 * j, 3);
  auto Dj = out.D.middleRows(3 * j, 3);
  if (p < 0) {
    Dj = dJj;
  } else {
    const Eigen::Matrix3d Gp = out.A[p].leftCols<3>();
    Dj = out.D.middleRows(3 * p, 3);
    Dj.noalias() += Gp * dJj;
    Dj.noalias() -= Gp * J_shapedirs_.middleRows(3 * p, 3);
  }
}

void HandLayer::jacobians(HandOutput& out, bool all_vertices) const {
  // W_k = G_k.R Jr(r_k); forward() left Jr(r_k) in W_k.
  for (int k = 0; k < 16; ++k) out.W[k] = out.A[k].leftCols<3>() * Eigen::Matrix3d(out.W[k]);
  // Shape: D_j, E_j (3 x #S each).
  if (S_ > 0) {
    for (int j = 0; j < 16; ++j) {
      shape_derivative_of_joint(out, j);
      const auto dJj = J_shapedirs_.middleRows(3 * j, 3);
      const auto Dj = out.D.middleRows(3 * j, 3);
      auto Ej = out.E.middleRows(3 * j, 3);
      Ej = Dj;
      Ej.noalias() -= Eigen::Matrix3d(out.A[j].leftCols<3>()) * dJj;
    }
  }
  // dvec(R_k)/dr_k as 9 x 3 (row-major vec), for the pose blend term.
  if (has_posedirs_)
    for (int k = 1; k < 16; ++k)
      for (int c = 0; c < 3; ++c)
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) out.dvecR[k](3 * a + b, c) = out.dR[k][c](a, b);

  if (all_vertices) {
    for (int v = 0; v < V_; ++v) vertex_rows(out, v);
  } else {
    for (int t : model_.tip_vertex_ids) vertex_rows(out, t);  // for d_keypoints below
  }

  // Joints: o_j moves with every strict ancestor k: do_j/dr_k = -[o_j - o_k]x W_k.
  const int s0 = kPoseDim;
  for (int j = 0; j < 16; ++j) {
    auto rows = out.d_joints.middleRows(3 * j, 3);
    for (int k = model_.parents[j]; k != -1; k = model_.parents[k])
      rows.middleCols<3>(3 * k) = -skew((out.origin.row(j) - out.origin.row(k)).transpose()) * out.W[k];
    if (S_ > 0) rows.middleCols(s0, S_) = out.D.middleRows(3 * j, 3);
  }
  for (int k = 0; k < 21; ++k) {
    const int src = kKeypointOrder[k];
    if (src < 16)
      out.d_keypoints.middleRows(3 * k, 3) = out.d_joints.middleRows(3 * src, 3);
    else
      out.d_keypoints.middleRows(3 * k, 3) = out.d_verts.middleRows(3 * model_.tip_vertex_ids[src - 16], 3);
  }
}

void HandLayer::vertex_rows(HandOutput& out, int v) const {
  const int s0 = kPoseDim;
  const double* vp = has_posedirs_ ? out.v_posed.data() : out.v_shaped.data();
  std::array<Eigen::Vector3d, 16> y;  // A_j p for this vertex's weighted joints
  const Eigen::Vector3d p(vp[3 * v], vp[3 * v + 1], vp[3 * v + 2]);
  Eigen::Matrix3d TR = Eigen::Matrix3d::Zero();
  const int n0 = skin_begin_[v], n1 = skin_begin_[v + 1];
  for (int n = n0; n < n1; ++n) {
    const int j = skin_joint_[n];
    y[n - n0] = out.A[j].leftCols<3>() * p + out.A[j].col(3);
    TR += skin_weight_[n] * out.A[j].leftCols<3>();
  }
  auto rows = out.d_verts.middleRows(3 * v, 3);
  if (has_posedirs_) rows.leftCols<kPoseDim>().setZero();
  for (int a = active_begin_[v]; a < active_begin_[v + 1]; ++a) {
    const int k = active_joint_[a];
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    double wsum = 0;
    for (int n = n0; n < n1; ++n) {
      if (!in_subtree_[k][skin_joint_[n]]) continue;
      q += skin_weight_[n] * y[n - n0];
      wsum += skin_weight_[n];
    }
    q -= wsum * out.origin.row(k).transpose();
    rows.middleCols<3>(3 * k) = -skew(q) * out.W[k];
  }
  if (has_posedirs_) {
    const auto Pv = model_.posedirs.middleRows(3 * v, 3);  // 3 x 135
    for (int k = 1; k < 16; ++k) {
      const Eigen::Matrix3d blend = Pv.middleCols<9>(9 * (k - 1)) * out.dvecR[k];
      rows.middleCols<3>(3 * k).noalias() += TR * blend;
    }
  }
  if (S_ > 0) {
    auto sh = rows.middleCols(s0, S_);
    sh.noalias() = TR * model_.shapedirs.middleRows(3 * v, 3);
    for (int n = n0; n < n1; ++n) sh += skin_weight_[n] * out.E.middleRows(3 * skin_joint_[n], 3);
  }
}

void HandLayer::vertex_jacobian(HandOutput& out, int v) const {
  if (!out.has_jacobians) throw InvalidInputError("vertex_jacobian: the forward pass ran without jacobians.");
  if (v < 0 || v >= V_)
    throw InvalidInputError("vertex_jacobian: vertex " + std::to_string(v) + " outside 0.." + std::to_string(V_ - 1) + ".");
  vertex_rows(out, v);
}

// Reverse mode of the derivation above. With g_v the gradient of vertex v, y_vj = A_j p_v and
// o_k the posed joints (no tsl): sum_v g_v^T dv/dr_k = W_k^T sum_{j below k} (M_j - o_k x m_j)
// where M_j = sum_v w_vj y_vj x g_v and m_j = sum_v w_vj g_v (M_j from the 3 x 3 sums below); the blend shapes contribute
// through h_v = T_v.R^T g_v: posedirs^T h (then dvec(R_k)/dr_k^T) and shapedirs^T h; the shape
// through the joints sum_j (m_j + g_j)^T D_j - m_j^T G_j.R dJ_j (E_j = D_j - G_j.R dJ_j).
void HandLayer::vjp(const double* pose, HandOutput& out, const double* gv, const double* gk, double* grad) const {
  const int P = num_params();
  std::fill(grad, grad + P, 0.0);
  const bool blends = has_posedirs_ || S_ > 0;
  if (blends) {
    if (out.adjoint_rest.size() != 3 * V_) out.adjoint_rest.resize(3 * V_);
    out.adjoint_rest.setZero();
  }
  // Per joint: C_j = sum_v w_vj p_v g_v^T and m_j = sum_v w_vj g_v, summed joint by joint
  // (the sums stay in registers); then M_j = sum_v w_vj (R_j p_v + a_j) x g_v
  // = vee(R_j C_j) + a_j x m_j (vee(X)_i = eps_ikl X_kl). h_v = sum_j w_vj R_j^T g_v.
  std::array<Eigen::Matrix3d, 16> C;
  std::array<Eigen::Vector3d, 16> m;
  Eigen::Vector3d g_tsl = Eigen::Vector3d::Zero();
  const double* vp = has_posedirs_ ? out.v_posed.data() : out.v_shaped.data();
  double* h = blends ? out.adjoint_rest.data() : nullptr;
  for (int j = 0; j < 16; ++j) {
    Eigen::Matrix3d Cj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d mj = Eigen::Vector3d::Zero();
    const Eigen::Matrix3d Rt = out.A[j].leftCols<3>().transpose();
    if (gv)
      for (int n = joint_skin_begin_[j]; n < joint_skin_begin_[j + 1]; ++n) {
        const int v = joint_skin_vertex_[n];
        const Eigen::Vector3d wg = joint_skin_weight_[n] * Eigen::Map<const Eigen::Vector3d>(gv + 3 * v);
        Cj.noalias() += Eigen::Map<const Eigen::Vector3d>(vp + 3 * v) * wg.transpose();
        mj += wg;
        if (h) Eigen::Map<Eigen::Vector3d>(h + 3 * v).noalias() += Rt * wg;
      }
    C[j] = Cj;
    m[j] = mj;
  }
  if (gv)
    for (int v = 0; v < V_; ++v) g_tsl += Eigen::Map<const Eigen::Vector3d>(gv + 3 * v);
  // The fingertip keypoints are vertices.
  auto add_vertex = [&](int v, const Eigen::Vector3d& g) {
    for (int n = skin_begin_[v]; n < skin_begin_[v + 1]; ++n) {
      const int j = skin_joint_[n];
      const Eigen::Vector3d wg = skin_weight_[n] * g;
      C[j].noalias() += Eigen::Map<const Eigen::Vector3d>(vp + 3 * v) * wg.transpose();
      m[j] += wg;
      if (h) Eigen::Map<Eigen::Vector3d>(h + 3 * v).noalias() += out.A[j].leftCols<3>().transpose() * wg;
    }
    g_tsl += g;
  };
  Mat16x3 gj = Mat16x3::Zero();
  if (gk)
    for (int k = 0; k < 21; ++k) {
      const Eigen::Vector3d g(gk[3 * k], gk[3 * k + 1], gk[3 * k + 2]);
      const int src = kKeypointOrder[k];
      if (src < 16) {
        gj.row(src) += g.transpose();
        g_tsl += g;
      } else {
        add_vertex(model_.tip_vertex_ids[src - 16], g);
      }
    }
  // Pose through the chain: joint k turns its subtree (vertices) and its strict descendants'
  // origins (joints) about o_k.
  std::array<Eigen::Vector3d, 16> M;
  for (int j = 0; j < 16; ++j) {
    const Eigen::Matrix3d X = out.A[j].leftCols<3>() * C[j];
    M[j] = Eigen::Vector3d(X(1, 2) - X(2, 1), X(2, 0) - X(0, 2), X(0, 1) - X(1, 0)) +
           Eigen::Vector3d(out.A[j].col(3)).cross(m[j]);
  }
  Eigen::Matrix<double, 48, 1> g_pose = Eigen::Matrix<double, 48, 1>::Zero();
  std::array<std::array<Eigen::Matrix3d, 3>, 16> dR;  // dR_k / dr_kc, for the pose blend shapes
  for (int k = 0; k < 16; ++k) {
    const Eigen::Vector3d ok = out.origin.row(k).transpose();
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    for (int j = 0; j < 16; ++j) {
      if (!in_subtree_[k][j]) continue;
      u += M[j] - ok.cross(m[j]);
      if (j != k) u += (out.origin.row(j).transpose() - ok).cross(gj.row(j).transpose());
    }
    Eigen::Matrix3d R, Jr;
    rodrigues_full(Eigen::Vector3d(pose[3 * k], pose[3 * k + 1], pose[3 * k + 2]), R, has_posedirs_ ? &dR[k] : nullptr, &Jr);
    g_pose.segment<3>(3 * k) = (out.A[k].leftCols<3>() * Jr).transpose() * u;
  }
  // Pose blend shapes: d feature / d r_k = dvec(R_k) / d r_k.
  if (has_posedirs_) {
    const Eigen::Matrix<double, 135, 1> H = model_.posedirs.transpose() * out.adjoint_rest;
    for (int k = 1; k < 16; ++k)
      for (int c = 0; c < 3; ++c)
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) g_pose[3 * k + c] += dR[k][c](a, b) * H[9 * (k - 1) + 3 * a + b];
  }
  std::copy_n(g_pose.data(), kPoseDim, grad);
  // Shape: the rest vertices, and the joints through D_j (forward over the chain, 3 x #S each).
  if (S_ > 0) {
    Eigen::Map<Eigen::VectorXd> g_shape(grad + kPoseDim, S_);
    g_shape.noalias() = model_.shapedirs.transpose() * out.adjoint_rest;
    if (out.D.rows() != 48 || out.D.cols() != S_) out.D.resize(48, S_);
    for (int j = 0; j < 16; ++j) {
      shape_derivative_of_joint(out, j);
      const auto dJj = J_shapedirs_.middleRows(3 * j, 3);
      const auto Dj = out.D.middleRows(3 * j, 3);
      const Eigen::Vector3d a = m[j] + gj.row(j).transpose();
      const Eigen::Vector3d b = Eigen::Matrix3d(out.A[j].leftCols<3>()).transpose() * m[j];
      g_shape.noalias() += Dj.transpose() * a;
      g_shape.noalias() -= dJj.transpose() * b;
    }
  }
  for (int c = 0; c < 3; ++c) grad[kPoseDim + S_ + c] = g_tsl[c];
}

void HandLayer::forward_batch(int B, const double* poses, const double* shapes, const double* tsls,
                              std::vector<HandOutput>& outs, const BatchOptions& options) const {
  if (B < 0) throw InvalidInputError("batch size is negative.");
  if (int(outs.size()) != B) outs.resize(B);
  int T = options.threads > 0 ? options.threads : hardware_threads();
  T = std::max(1, std::min(T, B));
  const ForwardOptions fo{options.jacobians};
  auto run = [&](int begin, int end) {
    for (int b = begin; b < end; ++b)
      forward(poses + std::size_t(kPoseDim) * b, shapes ? shapes + std::size_t(S_) * b : nullptr,
              tsls ? tsls + std::size_t(3) * b : nullptr, outs[b], fo);
  };
  if (T == 1) {
    run(0, B);
    return;
  }
  std::vector<std::thread> workers;
  workers.reserve(T - 1);
  for (int t = 1; t < T; ++t) workers.emplace_back(run, int(std::int64_t(B) * t / T), int(std::int64_t(B) * (t + 1) / T));
  run(0, int(std::int64_t(B) / T));
  for (auto& w : workers) w.join();
}

}  // namespace oakink::hand
