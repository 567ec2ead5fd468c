#pragma once
// The MANO forward pass (manopth / manotorch semantics) with optional analytic Jacobians.
//   v_shaped = v_template + shapedirs * beta;  J = J_regressor * v_shaped
//   v_posed  = v_shaped + posedirs * lrotmin,  lrotmin = (R_j - I) row-major, j = 1..15
//   G_j = G_parent(j) [R_j | J_j - J_parent(j)];  v = sum_j w_vj G_j [I | -J_j] v_posed + tsl
// Parameters: pose = 16 x 3 axis-angle (root first, 48 values, radians), shape = #S, tsl = 3 (m).
// The layer allocates nothing per call: HandOutput holds every buffer and is reused.
#include <array>
#include <string>
#include <vector>

#include "oakink/hand/model.hpp"

namespace oakink::hand {

constexpr int kNumJoints = 16;
constexpr int kPoseDim = 48;
// 21-keypoint order (wrist, then thumb, index, middle, ring, little from root to tip) as
// indices into [16 joints, 5 tips (thumb, index, middle, ring, little)].
constexpr std::array<int, 21> kKeypointOrder{0, 13, 14, 15, 16, 1, 2, 3, 17, 4, 5, 6, 18, 10, 11, 12, 19, 7, 8, 9, 20};

using Pose48 = Eigen::Matrix<double, kPoseDim, 1>;
using Mat16x3 = Eigen::Matrix<double, 16, 3, Eigen::RowMajor>;
using Mat21x3 = Eigen::Matrix<double, 21, 3, Eigen::RowMajor>;

// Rotation matrix of an axis-angle vector (Taylor series near 0, exact at 0).
Eigen::Matrix3d rodrigues(const Eigen::Vector3d& r);
// Same, plus dR/dr_c (c = 0, 1, 2) when dR is not null.
void rodrigues(const Eigen::Vector3d& r, Eigen::Matrix3d& R, std::array<Eigen::Matrix3d, 3>* dR);
// Axis-angle of a rotation matrix (angle in [0, pi]).
Eigen::Vector3d axis_angle(const Eigen::Matrix3d& R);

// Pose inputs -> the 48 axis-angle values the layer runs on.
// Axis-angle 48 values; adds model.hands_mean to values 3..47 when flat_hand_mean is false
// (manopth adds the mean in axis-angle mode too).
Pose48 pose_from_axis_angle(const HandModel& model, const double* aa48, bool flat_hand_mean = true);
// PCA: pose[3:48] = coeffs * hands_components[0:N] (+ hands_mean unless flat_hand_mean);
// root = 3 axis-angle values. \pre N = coeffs.size() <= #components.
Pose48 pose_from_pca(const HandModel& model, const Eigen::Vector3d& root, const Eigen::VectorXd& coeffs,
                     bool flat_hand_mean = true);
// 16 quaternions (w, x, y, z) = 64 values, root first; each is normalised. \pre non-zero.
Pose48 pose_from_quaternions(const double* quat64);

// The left hand as the mirror image (x -> -x) of a right-hand model: vertices, shape and pose
// blend shapes, PCA basis and mean mirrored, faces flipped (still outward), side = Left.
// Pose p on the right hand and mirror_pose(p) on the mirrored model give mirrored meshes.
HandModel mirror_model(const HandModel& model);
// (r_x, -r_y, -r_z) per joint: the axis-angle of M R M for the mirror M = diag(-1, 1, 1).
Pose48 mirror_pose(const Pose48& pose);

// Everything one forward pass produces, plus its workspace. Create with
// HandLayer::make_output() and reuse across calls (no allocation after the first call).
struct HandOutput {
  RowMatXd verts;                            // #V x 3 posed vertices (m)
  Mat16x3 joints;                            // 16 x 3 posed joints (m)
  Mat21x3 keypoints;                         // 21 x 3 in kKeypointOrder (m)
  std::array<Eigen::Matrix4d, 16> transforms;  // global G_j (rest joint frame -> world, tsl included)
  // Jacobians, filled only when asked; columns = [pose 48 | shape #S | tsl 3].
  RowMatXd d_verts;      // 3#V x (51 + #S), row 3 v + c
  RowMatXd d_joints;     // 48 x (51 + #S), row 3 j + c
  RowMatXd d_keypoints;  // 63 x (51 + #S), row 3 k + c (kKeypointOrder)
  bool has_jacobians = false;

  // Workspace (internal).
  RowMatXd v_shaped, v_posed;                     // #V x 3
  std::array<Eigen::Matrix3d, 16> R;              // local rotations R_j
  std::array<std::array<Eigen::Matrix3d, 3>, 16> dR;  // dR_j / dr_jc
  Eigen::Matrix<double, 135, 1> feature;          // lrotmin
  Mat16x3 J;                                      // rest joints of the shaped hand
  Mat16x3 origin;                                 // posed joints without tsl
  std::array<Eigen::Matrix<double, 3, 4>, 16> A;  // G_j [I | -J_j] (without tsl)
  std::array<Eigen::Matrix3d, 16> W;              // world angular velocity per dr_j: G_j.R * Jr(r_j)
  RowMatXd D, E;                                  // 48 x #S: d(G_j.t)/dbeta and d(A_j.t)/dbeta
  std::array<Eigen::Matrix<double, 9, 3>, 16> dvecR;  // dvec(R_k)/dr_k (pose blend term)
  Eigen::VectorXd adjoint_rest;                   // 3#V: T_v.R^T g_v (vjp)
  bool pattern_ready = false;                   // constant Jacobian entries written
};

struct ForwardOptions {
  bool jacobians = false;  // fill d_verts, d_joints, d_keypoints
  // With jacobians: fill d_joints and d_keypoints, and leave the rows of d_verts to
  // HandLayer::vertex_jacobian() for the vertices a solver needs this iteration (anchors,
  // penetrating vertices, contacts), instead of all #V (most of the Jacobians' time). The
  // rows of other vertices are then stale.
  bool vertex_jacobians_on_demand = false;
};

// The floating-point type of a many-hands forward pass (HandLayer::forward_many). float64
// equals the one-hand path to rounding (1e-12 m is tested); float32 runs the blend shapes and
// the skinning in single precision (the chain stays in float64): half the memory traffic and
// twice the SIMD lanes, with an error against float64 of about 1e-7 m on a hand of 10 cm
// (tests/hand/test_batch.cpp measures it; docs/benchmarks.md has the figures).
enum class Precision { Float64, Float32 };
// "float64" | "float32" (InvalidInputError naming both otherwise).
Precision parse_precision(const std::string& name);
const char* precision_name(Precision p);

struct BatchOptions {
  bool jacobians = false;
  int threads = 0;  // 0 = all hardware threads
};

// A prepared model: sparse skinning weights and joint regressor, regressed joint blend shapes.
class HandLayer {
 public:
  // Validates the model (throws InvalidInputError) and precomputes sparse structures.
  explicit HandLayer(HandModel model);

  const HandModel& model() const { return model_; }
  int num_vertices() const { return V_; }
  int num_shape() const { return S_; }
  int num_params() const { return kPoseDim + S_ + 3; }  // Jacobian columns
  bool has_pose_blend_shapes() const { return has_posedirs_; }
  int skin_nonzeros() const { return int(skin_joint_.size()); }

  // Buffers sized for this model (Jacobian buffers only when `jacobians`).
  HandOutput make_output(bool jacobians = false) const;

  // One hand. pose48: full axis-angle (mean already added; see pose_from_*), shape: #S
  // values or nullptr (zeros), tsl: 3 values or nullptr (zeros).
  void forward(const double* pose48, const double* shape, const double* tsl, HandOutput& out,
               const ForwardOptions& options = {}) const;
  void forward(const Pose48& pose, const Eigen::VectorXd& shape, const Eigen::Vector3d& tsl, HandOutput& out,
               const ForwardOptions& options = {}) const;

  // Fills rows 3v .. 3v+2 of out.d_verts, for `out` filled by forward() with jacobians (and
  // vertex_jacobians_on_demand): the same values forward() writes when it fills all rows.
  void vertex_jacobian(HandOutput& out, int v) const;

  // Reverse mode (the backward pass of a training loop): grad (num_params() values,
  // [pose 48 | shape #S | tsl 3]) = d/d params of <grad_verts, verts> + <grad_keypoints, keypoints>,
  // for `out` filled by forward() of the same pose48 (shape and tsl enter through `out`).
  // grad_verts: #V x 3, grad_keypoints: 21 x 3 (kKeypointOrder), row-major; either may be
  // nullptr (zeros). O(#V) work and no Jacobian matrix: one pass over the skinning weights and
  // the transposed blend shapes, the chain by subtree sums. Equals grad^T J of the Jacobians
  // to rounding (tests/hand/test_layer.cpp). `out`'s workspace is reused, nothing allocated
  // after the first call.
  void vjp(const double* pose48, HandOutput& out, const double* grad_verts, const double* grad_keypoints,
           double* grad) const;

  // B hands without Jacobians, written straight into the caller's arrays (no HandOutput per
  // hand): verts B x #V x 3, keypoints B x 21 x 3 (kKeypointOrder), row-major, metres;
  // either may be nullptr. poses B x 48, shapes B x #S or nullptr, tsls B x 3 or nullptr.
  // Blocks of 16 hands run their shape and pose blend shapes as one matrix-matrix product
  // ([shapedirs | posedirs] x 16 columns of [beta; lrotmin]: posedirs is read once per block,
  // not once per hand) and their skinning with the 16 hands as SIMD lanes; a block of fewer
  // than 4 hands runs hand by hand. Kernels are compiled for AVX-512, AVX2 + FMA and the
  // baseline, chosen at load time by the CPU. threads: 0 = all hardware threads; blocks are
  // handed out dynamically. The same bits for any thread count.
  void forward_many(int B, const double* poses, const double* shapes, const double* tsls, double* verts,
                    double* keypoints, int threads = 0) const;
  void forward_many(int B, const double* poses, const double* shapes, const double* tsls, float* verts,
                    float* keypoints, int threads = 0) const;

  // B hands split statically over threads. poses: B x 48, shapes: B x #S (or nullptr),
  // tsls: B x 3 (or nullptr), row-major. outs is resized to B and reused across calls.
  void forward_batch(int B, const double* poses, const double* shapes, const double* tsls,
                     std::vector<HandOutput>& outs, const BatchOptions& options = {}) const;

 private:
  template <class T>
  void forward_many_impl(int B, const double* poses, const double* shapes, const double* tsls, T* verts,
                         T* keypoints, int threads) const;
  // The kinematic chain of one hand from its local rotations R and rest joints J: the posed
  // joint origins (without tsl) and A_j = G_j [I | -J_j].
  void chain(const std::array<Eigen::Matrix3d, 16>& R, const Mat16x3& J, Mat16x3& origin,
             std::array<Eigen::Matrix<double, 3, 4>, 16>& A) const;
  void prepare(HandOutput& out, bool jacobians) const;
  void jacobians(HandOutput& out, bool all_vertices) const;
  void vertex_rows(HandOutput& out, int v) const;  // rows 3v..3v+2 of d_verts (\pre jacobians' prologue)
  // D_j = d(G_j.t)/dbeta into out.D (rows 3j..3j+2), from its parent's (\pre parents done).
  void shape_derivative_of_joint(HandOutput& out, int j) const;

  HandModel model_;
  int V_ = 0, S_ = 0;
  bool has_posedirs_ = false;
  Mat16x3 J_template_;
  RowMatXd J_shapedirs_;  // 48 x #S: J_regressor * shapedirs, row 3 j + c
  // Skinning weights, compressed by vertex: nonzeros skin_begin_[v] .. skin_begin_[v+1].
  std::vector<int> skin_begin_, skin_joint_;
  std::vector<double> skin_weight_;
  // The same weights by joint (for the reverse pass): joint j's vertices
  // joint_skin_vertex_[joint_skin_begin_[j] .. joint_skin_begin_[j+1]], weights alongside.
  std::array<int, 17> joint_skin_begin_{};
  std::vector<int> joint_skin_vertex_;
  std::vector<double> joint_skin_weight_;
  // Joints whose rotation moves vertex v (ancestors of its weighted joints, and those).
  std::vector<int> active_begin_, active_joint_;
  std::array<std::array<bool, 16>, 16> in_subtree_{};  // in_subtree_[k][j]: j is k or below k
  // [shapedirs | posedirs] transposed (blend_cols_ x 3#V, row-major; posedirs only when it is
  // not all zero) in both precisions, and the template and weights in float32, for forward_many.
  int blend_cols_ = 0;
  std::vector<double> blend64_;
  std::vector<float> blend32_, v_template32_, skin_weight32_;
};

}  // namespace oakink::hand
