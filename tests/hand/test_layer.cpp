// The forward pass against independent references: a literal dense implementation written
// here, and (when python3 + numpy are present) a numpy transcription of manopth's math.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "random_model.hpp"
#include "testing/jacobian_check.hpp"
#include "testing/testing.hpp"

#if __has_include("oakink/hand/model_io.hpp") && __has_include("pickle_fixtures.hpp")
#include "oakink/hand/model_io.hpp"
#include "pickle_fixtures.hpp"
#define OAKINK_HAVE_MANO_FIXTURES 1
#endif

using namespace oakink::hand;
using oakink::hand::testing_models::random_model;
using oakink::testing::check_jacobian;

namespace {

Pose48 random_pose(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Pose48 p;
  for (int i = 0; i < 48; ++i) p[i] = scale * U(rng);
  return p;
}

struct RefOut {
  RowMatXd verts;
  Mat16x3 joints;
};

// The forward pass written as literally as possible: dense loops, 4x4 matrices, Eigen's
// AngleAxis for the rotations, all 16 weights of every vertex.
RefOut reference_forward(const HandModel& m, const Pose48& pose, const Eigen::VectorXd& beta,
                         const Eigen::Vector3d& tsl) {
  const int V = m.num_vertices();
  RowMatXd v_shaped(V, 3);
  for (int v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c) {
      double s = m.v_template(v, c);
      for (int k = 0; k < beta.size(); ++k) s += m.shapedirs(3 * v + c, k) * beta[k];
      v_shaped(v, c) = s;
    }
  RowMatXd J = RowMatXd::Zero(16, 3);
  for (int j = 0; j < 16; ++j)
    for (int v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) J(j, c) += m.J_regressor(j, v) * v_shaped(v, c);
  std::vector<Eigen::Matrix3d> R(16);
  for (int j = 0; j < 16; ++j) {
    Eigen::Vector3d r = pose.segment<3>(3 * j);
    R[j] = r.norm() == 0 ? Eigen::Matrix3d::Identity()
                         : Eigen::AngleAxisd(r.norm(), r / r.norm()).toRotationMatrix();
  }
  std::vector<double> feat(135);
  for (int j = 1; j < 16; ++j)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) feat[9 * (j - 1) + 3 * a + b] = R[j](a, b) - (a == b ? 1.0 : 0.0);
  RowMatXd v_posed = v_shaped;
  for (int v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c)
      for (int f = 0; f < 135; ++f) v_posed(v, c) += m.posedirs(3 * v + c, f) * feat[f];
  std::vector<Eigen::Matrix4d> G(16);
  for (int j = 0; j < 16; ++j) {
    Eigen::Matrix4d L = Eigen::Matrix4d::Identity();
    L.topLeftCorner<3, 3>() = R[j];
    const int p = m.parents[j];
    L.block<3, 1>(0, 3) = J.row(j).transpose() - (p >= 0 ? Eigen::Vector3d(J.row(p).transpose()) : Eigen::Vector3d::Zero());
    G[j] = p >= 0 ? Eigen::Matrix4d(G[p] * L) : L;
  }
  RefOut out;
  out.verts.resize(V, 3);
  for (int j = 0; j < 16; ++j) out.joints.row(j) = G[j].block<3, 1>(0, 3).transpose() + tsl.transpose();
  std::vector<Eigen::Matrix4d> A(16);
  for (int j = 0; j < 16; ++j) {
    Eigen::Vector4d Jh(J(j, 0), J(j, 1), J(j, 2), 0.0);
    A[j] = G[j];
    A[j].col(3) -= G[j] * Jh;
  }
  for (int v = 0; v < V; ++v) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Zero();
    for (int j = 0; j < 16; ++j) T += m.weights(v, j) * A[j];
    Eigen::Vector4d ph(v_posed(v, 0), v_posed(v, 1), v_posed(v, 2), 1.0);
    out.verts.row(v) = (T * ph).head<3>().transpose() + tsl.transpose();
  }
  return out;
}

Eigen::VectorXd random_vec(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x[i] = scale * U(rng);
  return x;
}

}  // namespace

TEST(Rodrigues, MatchesAngleAxisAndIsExactNearZero) {
  std::mt19937 rng(1);
  for (double mag : {0.0, 1e-12, 1e-7, 1e-3, 0.0999, 0.1001, 0.7, 3.0}) {
    for (int t = 0; t < 5; ++t) {
      Eigen::Vector3d axis = random_vec(rng, 3, 1.0).normalized();
      const Eigen::Vector3d r = mag * axis;
      const Eigen::Matrix3d R = rodrigues(r);
      const Eigen::Matrix3d ref = Eigen::AngleAxisd(mag, axis).toRotationMatrix();
      EXPECT_LT((R - ref).cwiseAbs().maxCoeff(), 1e-15) << "angle " << mag;
      EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
    }
  }
}

TEST(Rodrigues, DerivativeMatchesFiniteDifferences) {
  std::mt19937 rng(2);
  for (double mag : {0.0, 1e-6, 0.05, 0.0999, 0.1001, 1.3, 3.1}) {
    const Eigen::Vector3d r = mag * random_vec(rng, 3, 1.0).normalized();
    Eigen::Matrix3d R;
    std::array<Eigen::Matrix3d, 3> dR;
    rodrigues(r, R, &dR);
    Eigen::MatrixXd Jan(9, 3);
    for (int c = 0; c < 3; ++c) Jan.col(c) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(dR[c].data());
    auto f = [](const Eigen::VectorXd& x) {
      Eigen::Matrix3d M = rodrigues(Eigen::Vector3d(x));
      return Eigen::VectorXd(Eigen::Map<Eigen::Matrix<double, 9, 1>>(M.data()));
    };
    auto res = check_jacobian(f, Eigen::VectorXd(r), Jan);
    EXPECT_LT(res.max_abs_error, 1e-9) << "angle " << mag << ": " << res.summary();
  }
}

TEST(Rodrigues, AxisAngleAndQuaternionRoundTrip) {
  std::mt19937 rng(3);
  for (double mag : {0.0, 1e-9, 0.3, 2.0, 3.1}) {
    const Eigen::Vector3d r = mag * random_vec(rng, 3, 1.0).normalized();
    EXPECT_LT((axis_angle(rodrigues(r)) - r).norm(), 1e-12) << mag;
  }
  // 16 quaternions (w, x, y, z), unnormalised, some with w < 0.
  std::vector<double> q(64);
  Pose48 expect;
  for (int j = 0; j < 16; ++j) {
    const Eigen::Vector3d r = (0.2 * j) * random_vec(rng, 3, 1.0).normalized();
    Eigen::Quaterniond qq(Eigen::AngleAxisd(r.norm(), r.norm() > 0 ? Eigen::Vector3d(r.normalized()) : Eigen::Vector3d::UnitX()));
    const double s = (j % 3 == 0 ? -2.5 : 1.7);
    q[4 * j] = s * qq.w(), q[4 * j + 1] = s * qq.x(), q[4 * j + 2] = s * qq.y(), q[4 * j + 3] = s * qq.z();
    expect.segment<3>(3 * j) = r;
  }
  EXPECT_LT((pose_from_quaternions(q.data()) - expect).cwiseAbs().maxCoeff(), 1e-12);
  std::vector<double> zero(64, 0.0);
  EXPECT_THROW(pose_from_quaternions(zero.data()), oakink::InvalidInputError);
}

TEST(HandLayer, MatchesLiteralReferenceOnRandomModels) {
  std::mt19937 rng(4);
  int cases = 0;
  for (bool blends : {false, true})
    for (bool dense : {false, true}) {
      const HandModel m = random_model(97, 10 + cases, blends, dense);
      const HandLayer layer(m);
      HandOutput out = layer.make_output();
      for (int t = 0; t < 4; ++t) {
        const Pose48 pose = random_pose(rng, t == 0 ? 0.0 : 1.5);
        const Eigen::VectorXd beta = random_vec(rng, 10, 2.0);
        const Eigen::Vector3d tsl = random_vec(rng, 3, 0.3);
        layer.forward(pose, beta, tsl, out);
        const RefOut ref = reference_forward(m, pose, beta, tsl);
        EXPECT_LT((out.verts - ref.verts).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT((out.joints - ref.joints).cwiseAbs().maxCoeff(), 1e-9);
        for (int k = 0; k < 21; ++k) {
          const int src = kKeypointOrder[k];
          const Eigen::RowVector3d expect =
              src < 16 ? Eigen::RowVector3d(ref.joints.row(src)) : Eigen::RowVector3d(ref.verts.row(m.tip_vertex_ids[src - 16]));
          EXPECT_LT((out.keypoints.row(k) - expect).norm(), 1e-9);
        }
        for (int j = 0; j < 16; ++j)
          EXPECT_LT((out.transforms[j].block<3, 1>(0, 3).transpose() - out.joints.row(j)).norm(), 1e-15);
      }
      ++cases;
    }
  EXPECT_EQ(cases, 4);
}

TEST(HandLayer, KeypointOrderIsWristThenFingersRootToTip) {
  // Thumb joints 13, 14, 15 then the thumb tip (16 = tip 0), index 1, 2, 3, tip 17, ...
  EXPECT_EQ(kKeypointOrder[1], 13);
  EXPECT_EQ(kKeypointOrder[4], 16);
  EXPECT_EQ(kKeypointOrder[5], 1);
  EXPECT_EQ(kKeypointOrder[20], 20);
}

TEST(HandLayer, NullShapeAndTslMeanZeros) {
  const HandModel m = random_model(40, 5, true, false);
  const HandLayer layer(m);
  std::mt19937 rng(5);
  const Pose48 pose = random_pose(rng, 1.0);
  HandOutput a = layer.make_output(), b = layer.make_output();
  layer.forward(pose.data(), nullptr, nullptr, a);
  layer.forward(pose, Eigen::VectorXd::Zero(10), Eigen::Vector3d::Zero(), b);
  EXPECT_EQ((a.verts - b.verts).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_THROW(layer.forward(pose, Eigen::VectorXd::Zero(9), Eigen::Vector3d::Zero(), b), oakink::InvalidInputError);
}

TEST(HandLayer, PcaAndFlatHandMean) {
  const HandModel m = random_model(30, 6, false, false);
  std::mt19937 rng(6);
  const Eigen::VectorXd coeffs = random_vec(rng, 12, 1.0);
  const Eigen::Vector3d root(0.1, -0.2, 0.3);
  const Pose48 p = pose_from_pca(m, root, coeffs, true);
  Pose48 expect = Pose48::Zero();
  expect.head<3>() = root;
  for (int i = 0; i < 12; ++i)
    for (int k = 0; k < 45; ++k) expect[3 + k] += coeffs[i] * m.hands_components(i, k);
  EXPECT_LT((p - expect).cwiseAbs().maxCoeff(), 1e-14);
  const Pose48 pm = pose_from_pca(m, root, coeffs, false);
  EXPECT_LT((pm.tail<45>() - expect.tail<45>() - m.hands_mean).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(pm.head<3>(), root);
  const Pose48 aa = pose_from_axis_angle(m, expect.data(), false);
  EXPECT_LT((aa - pm).cwiseAbs().maxCoeff(), 1e-14);
  try {
    pose_from_pca(m, root, Eigen::VectorXd::Zero(46), true);
    FAIL() << "expected an error";
  } catch (const oakink::InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("46 coefficients"), std::string::npos) << e.what();
  }
}

TEST(HandLayer, JacobiansMatchFiniteDifferences) {
  std::mt19937 rng(7);
  int checked = 0;
  for (bool blends : {false, true})
    for (bool dense : {false, true}) {
      const HandModel m = random_model(35, 20 + checked, blends, dense);
      const HandLayer layer(m);
      for (double scale : {0.0, 1.2}) {
        Eigen::VectorXd x(layer.num_params());
        x.head<48>() = random_pose(rng, scale);
        x.segment(48, 10) = random_vec(rng, 10, 1.5);
        x.tail<3>() = random_vec(rng, 3, 0.2);
        HandOutput out = layer.make_output(true);
        layer.forward(x.data(), x.data() + 48, x.data() + 58, out, {true});
        HandOutput tmp = layer.make_output();
        auto fv = [&](const Eigen::VectorXd& y) {
          layer.forward(y.data(), y.data() + 48, y.data() + 58, tmp);
          return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(tmp.verts.data(), tmp.verts.size()));
        };
        auto fj = [&](const Eigen::VectorXd& y) {
          layer.forward(y.data(), y.data() + 48, y.data() + 58, tmp);
          return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(tmp.joints.data(), 48));
        };
        auto fk = [&](const Eigen::VectorXd& y) {
          layer.forward(y.data(), y.data() + 48, y.data() + 58, tmp);
          return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(tmp.keypoints.data(), 63));
        };
        const auto rv = check_jacobian(fv, x, out.d_verts);
        const auto rj = check_jacobian(fj, x, out.d_joints);
        const auto rk = check_jacobian(fk, x, out.d_keypoints);
        EXPECT_LT(rv.max_abs_error, 1e-7) << "verts: " << rv.summary();
        EXPECT_LT(rj.max_abs_error, 1e-7) << "joints: " << rj.summary();
        EXPECT_LT(rk.max_abs_error, 1e-7) << "keypoints: " << rk.summary();
        EXPECT_GT(rv.max_abs_numeric, 1e-3);  // the check is not vacuous
        // A second call with Jacobians gives the same result (the reused buffers hold no state).
        const RowMatXd first = out.d_verts;
        layer.forward(x.data(), x.data() + 48, x.data() + 58, out, {true});
        EXPECT_EQ((out.d_verts - first).cwiseAbs().maxCoeff(), 0.0);
        ++checked;
      }
    }
  EXPECT_EQ(checked, 8);
}

// The reverse pass equals the Jacobians (themselves checked against finite differences above)
// contracted with random output gradients, for every kind of model, with and without each
// gradient, and reusing one output.
TEST(HandLayer, VjpEqualsJacobianTransposeTimesGradient) {
  std::mt19937 rng(17);
  int checked = 0;
  for (bool blends : {false, true})
    for (bool dense : {false, true}) {
      const HandModel m = random_model(41, 40 + checked, blends, dense);
      const HandLayer layer(m);
      HandOutput out = layer.make_output(true), plain = layer.make_output();
      for (int which = 0; which < 3; ++which) {  // 0 both, 1 vertices only, 2 keypoints only
        Eigen::VectorXd x(layer.num_params());
        x.head<48>() = random_pose(rng, 1.0);
        x.segment(48, 10) = random_vec(rng, 10, 1.5);
        x.tail<3>() = random_vec(rng, 3, 0.2);
        const Eigen::VectorXd gv = random_vec(rng, 3 * layer.num_vertices(), 1.0), gk = random_vec(rng, 63, 1.0);
        layer.forward(x.data(), x.data() + 48, x.data() + 58, out, {true});
        Eigen::RowVectorXd want = Eigen::RowVectorXd::Zero(layer.num_params());
        if (which != 2) want += gv.transpose() * out.d_verts;
        if (which != 1) want += gk.transpose() * out.d_keypoints;
        layer.forward(x.data(), x.data() + 48, x.data() + 58, plain);
        Eigen::RowVectorXd got(layer.num_params());
        layer.vjp(x.data(), plain, which != 2 ? gv.data() : nullptr, which != 1 ? gk.data() : nullptr, got.data());
        const double err = (got - want).cwiseAbs().maxCoeff();
        EXPECT_LT(err, 1e-11 * std::max(1.0, want.cwiseAbs().maxCoeff())) << "model " << checked << " case " << which
                                                                         << "\nwant " << want << "\ngot  " << got;
        EXPECT_GT(want.cwiseAbs().maxCoeff(), 1e-3);
      }
      ++checked;
    }
  EXPECT_EQ(checked, 4);
}

// vertex_jacobians_on_demand: d_joints / d_keypoints as the full pass, and vertex_jacobian(v)
// writes exactly the rows the full pass writes, for any vertex, in any order, repeatedly.
TEST(HandLayer, VertexJacobiansOnDemandEqualTheFullPass) {
  std::mt19937 rng(23);
  int checked = 0;
  for (bool blends : {false, true})
    for (bool dense : {false, true}) {
      const HandLayer layer(random_model(47, 60 + checked, blends, dense));
      HandOutput full = layer.make_output(true), lazy = layer.make_output(true);
      for (int round = 0; round < 2; ++round) {
        Eigen::VectorXd x(layer.num_params());
        x.head<48>() = random_pose(rng, 1.0);
        x.segment(48, 10) = random_vec(rng, 10, 1.5);
        x.tail<3>() = random_vec(rng, 3, 0.2);
        layer.forward(x.data(), x.data() + 48, x.data() + 58, full, {true});
        layer.forward(x.data(), x.data() + 48, x.data() + 58, lazy, {true, true});
        EXPECT_EQ(lazy.verts, full.verts);
        EXPECT_EQ(lazy.d_joints, full.d_joints);
        EXPECT_EQ(lazy.d_keypoints, full.d_keypoints);
        for (int v : {46, 0, 13, 13, 30}) {
          layer.vertex_jacobian(lazy, v);
          EXPECT_EQ(lazy.d_verts.middleRows(3 * v, 3), full.d_verts.middleRows(3 * v, 3)) << "vertex " << v;
        }
      }
      EXPECT_THROW(layer.vertex_jacobian(lazy, 47), oakink::InvalidInputError);
      HandOutput plain = layer.make_output();
      layer.forward(Pose48::Zero().eval().data(), nullptr, nullptr, plain);
      EXPECT_THROW(layer.vertex_jacobian(plain, 0), oakink::InvalidInputError);
      ++checked;
    }
  EXPECT_EQ(checked, 4);
}

TEST(HandLayer, OutputBuffersAreReused) {
  const HandModel m = random_model(50, 8, true, false);
  const HandLayer layer(m);
  HandOutput out = layer.make_output(true);
  const double* pv = out.verts.data();
  const double* pj = out.d_verts.data();
  std::mt19937 rng(8);
  for (int t = 0; t < 3; ++t) {
    const Pose48 pose = random_pose(rng, 1.0);
    layer.forward(pose.data(), nullptr, nullptr, out, {true});
    layer.forward(pose.data(), nullptr, nullptr, out, {false});
  }
  EXPECT_EQ(pv, out.verts.data());
  EXPECT_EQ(pj, out.d_verts.data());
}

TEST(HandLayer, BatchMatchesSingleCalls) {
  const HandModel m = random_model(60, 9, true, false);
  const HandLayer layer(m);
  std::mt19937 rng(9);
  const int B = 13;
  std::vector<double> poses(B * 48), shapes(B * 10), tsls(B * 3);
  for (auto& v : poses) v = std::uniform_real_distribution<double>(-1, 1)(rng);
  for (auto& v : shapes) v = std::uniform_real_distribution<double>(-1, 1)(rng);
  for (auto& v : tsls) v = std::uniform_real_distribution<double>(-0.1, 0.1)(rng);
  std::vector<HandOutput> outs;
  for (int threads : {1, 2, 5}) {
    layer.forward_batch(B, poses.data(), shapes.data(), tsls.data(), outs, {true, threads});
    ASSERT_EQ(int(outs.size()), B);
    HandOutput one = layer.make_output(true);
    for (int b = 0; b < B; ++b) {
      layer.forward(poses.data() + 48 * b, shapes.data() + 10 * b, tsls.data() + 3 * b, one, {true});
      EXPECT_EQ((outs[b].verts - one.verts).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ((outs[b].d_keypoints - one.d_keypoints).cwiseAbs().maxCoeff(), 0.0);
    }
  }
}

TEST(HandLayer, LeftHandIsTheMirrorImage) {
  const HandModel right = random_model(45, 11, true, false);
  const HandModel left = mirror_model(right);
  EXPECT_EQ(left.side, Side::Left);
  const HandLayer lr(right), ll(left);
  std::mt19937 rng(11);
  const Pose48 pose = random_pose(rng, 1.0);
  const Eigen::VectorXd beta = random_vec(rng, 10, 1.0);
  const Eigen::Vector3d tsl = random_vec(rng, 3, 0.1);
  HandOutput a = lr.make_output(), b = ll.make_output();
  lr.forward(pose, beta, tsl, a);
  ll.forward(mirror_pose(pose), beta, Eigen::Vector3d(-tsl.x(), tsl.y(), tsl.z()), b);
  RowMatXd mirrored = a.verts;
  mirrored.col(0) *= -1;
  EXPECT_LT((b.verts - mirrored).cwiseAbs().maxCoeff(), 1e-12);
  // Faces are flipped so that the mirrored surface still faces outward.
  EXPECT_EQ(left.faces(0, 0), right.faces(0, 0));
  EXPECT_EQ(left.faces(0, 1), right.faces(0, 2));
}

TEST(HandModelValidate, ReportsTheKeyAndExpectedShape) {
  const HandModel good = random_model(20, 12, false, false);
  EXPECT_NO_THROW(validate(good));
  auto expect_msg = [](HandModel m, const std::string& what) {
    try {
      validate(m);
      ADD_FAILURE() << "no error for " << what;
    } catch (const oakink::InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  HandModel m = good;
  m.posedirs.resize(60, 134);
  expect_msg(m, "'posedirs' is 60 x 134, expected 60 x 135");
  m = good;
  m.J_regressor.resize(15, 20);
  expect_msg(m, "'J_regressor'");
  m = good;
  m.weights(3, 2) += 0.5;
  expect_msg(m, "row 3 sums to");
  m = good;
  m.parents[5] = 9;
  expect_msg(m, "parent of joint 5");
  m = good;
  m.faces(2, 1) = 20;
  expect_msg(m, "'f' has a vertex index");
  m = good;
  m.tip_vertex_ids[2] = -1;
  expect_msg(m, "tip vertex id");
  m = good;
  m.v_template(1, 1) = NAN;
  expect_msg(m, "non-finite");
  m = good;
  m.hands_mean.resize(44);
  expect_msg(m, "'hands_mean' has 44 values");
  EXPECT_THROW(HandLayer{m}, oakink::InvalidInputError);
}

// ---- numpy reference (manopth's math transcribed) ----
namespace {

const char* kManopthNumpy = R"PY(
import json, sys
import numpy as np
d = sys.argv[1]
meta = json.load(open(d + '/meta.json'))
def load(name):
    return np.fromfile(d + '/' + name + '.bin', dtype='<f8').reshape(meta[name])
v_template = load('v_template'); shapedirs = load('shapedirs'); posedirs = load('posedirs')
J_regressor = load('J_regressor'); weights = load('weights')
betas = load('betas'); tsls = load('tsls')
parents = meta['parents']
ncomps = meta['ncomps']
V = v_template.shape[0]
shapedirs = shapedirs.reshape(V, 3, -1)
posedirs = posedirs.reshape(V, 3, 135)

def quat2mat(quat):
    # manopth.rodrigues_layer.quat2mat
    norm_quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    w, x, y, z = norm_quat[:, 0], norm_quat[:, 1], norm_quat[:, 2], norm_quat[:, 3]
    w2, x2, y2, z2 = w * w, x * x, y * y, z * z
    wx, wy, wz = w * x, w * y, w * z
    xy, xz, yz = x * y, x * z, y * z
    return np.stack([w2 + x2 - y2 - z2, 2 * xy - 2 * wz, 2 * wy + 2 * xz,
                     2 * wz + 2 * xy, w2 - x2 + y2 - z2, 2 * yz - 2 * wx,
                     2 * xz - 2 * wy, 2 * wx + 2 * yz, w2 - x2 - y2 + z2], axis=1).reshape(-1, 3, 3)

def batch_rodrigues(axisang):
    # manopth adds 1e-8 to every component before the norm; here the exact norm is used.
    angle = np.linalg.norm(axisang, axis=1, keepdims=True)
    safe = np.where(angle > 0, angle, 1.0)
    normalized = axisang / safe
    half = angle * 0.5
    quat = np.concatenate([np.cos(half), np.sin(half) * normalized], axis=1)
    return quat2mat(quat)

def with_zeros(t):
    return np.concatenate([t, np.array([[0.0, 0.0, 0.0, 1.0]])], axis=0)

def rotations(mode):
    # The three pose inputs, each as its reference layer turns it into 16 rotations.
    if mode == 'aa':
        return [batch_rodrigues(p.reshape(16, 3)) for p in load('poses')]
    if mode == 'quat':  # manotorch's quaternion mode: quaternion -> matrix directly
        return [quat2mat(q.reshape(16, 4)) for q in load('quats')]
    # manopth use_pca: full = root ++ (hands_mean if not flat) + coeffs @ components[:ncomps]
    comps = load('hands_components'); mean = load('hands_mean').reshape(45)
    flat = load('pca_flat'); root = load('pca_root'); coeffs = load('pca_coeffs')
    out = []
    for b in range(coeffs.shape[0]):
        hand = coeffs[b] @ comps[:ncomps]
        if flat[b] == 0:
            hand = hand + mean
        out.append(batch_rodrigues(np.concatenate([root[b], hand]).reshape(16, 3)))
    return out

for mode in ('aa', 'pca', 'quat'):
  out_v, out_j = [], []
  for b, rots in enumerate(rotations(mode)):
    beta = betas[b]; tsl = tsls[b]
    pose_map = (rots[1:] - np.eye(3)).reshape(-1)          # th_pose_map
    v_shaped = np.matmul(shapedirs, beta) + v_template       # th_v_shaped
    j = np.matmul(J_regressor, v_shaped)                      # th_j
    v_posed = v_shaped + np.matmul(posedirs, pose_map)        # th_v_posed
    results = [None] * 16
    results[0] = with_zeros(np.concatenate([rots[0], j[0].reshape(3, 1)], axis=1))
    for i in range(1, 16):
        p = parents[i]
        results[i] = results[p] @ with_zeros(np.concatenate([rots[i], (j[i] - j[p]).reshape(3, 1)], axis=1))
    results = np.stack(results)                               # 16 x 4 x 4
    jtr = results[:, :3, 3] + tsl
    j_h = np.concatenate([j, np.zeros((16, 1))], axis=1)
    tmp = np.einsum('kab,kb->ka', results, j_h)               # th_results @ [J, 0]
    results2 = results.copy(); results2[:, :, 3] -= tmp       # th_results2
    T = np.einsum('vk,kab->vab', weights, results2)           # th_T
    rest_h = np.concatenate([v_posed, np.ones((V, 1))], axis=1)
    verts = np.einsum('vab,vb->va', T, rest_h)[:, :3] + tsl
    out_v.append(verts); out_j.append(jtr)
  np.asarray(out_v, dtype='<f8').tofile(d + '/out_verts_' + mode + '.bin')
  np.asarray(out_j, dtype='<f8').tofile(d + '/out_joints_' + mode + '.bin')
)PY";

std::string python_with_numpy() {
  for (const char* py : {"/usr/bin/python3", "python3"}) {
    const std::string cmd = std::string(py) + " -c \"import numpy\" > /dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return {};
}

void write_bin(const std::string& path, const double* data, std::size_t n) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(data), std::streamsize(n * sizeof(double)));
}

// Runs the numpy reference on `m` for B random parameter sets, each given three ways
// (axis-angle; PCA coefficients with flat_hand_mean alternating; quaternions), and compares.
void compare_with_numpy(const HandModel& m, const std::string& dir, int B, unsigned seed) {
  namespace fs = std::filesystem;
  const std::string py = python_with_numpy();
  ASSERT_FALSE(py.empty());
  ASSERT_EQ(m.hands_components.cols(), 45);
  ASSERT_EQ(m.hands_mean.size(), 45);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const int V = m.num_vertices(), S = m.num_shape();
  const int C = int(std::min<Eigen::Index>(12, m.hands_components.rows()));
  std::vector<double> poses(B * 48), betas(B * S), tsls(B * 3), quats(B * 64), pca_root(B * 3), pca_coeffs(B * C),
      pca_flat(B);
  for (int b = 0; b < B; ++b) {
    const Pose48 p = random_pose(rng, b == 0 ? 0.0 : 1.4);
    std::copy(p.data(), p.data() + 48, poses.begin() + 48 * b);
    for (int s = 0; s < S; ++s) betas[b * S + s] = 2.0 * U(rng);
    for (int c = 0; c < 3; ++c) tsls[b * 3 + c] = 0.2 * U(rng);
    for (int i = 0; i < 64; ++i) quats[b * 64 + i] = U(rng);  // unnormalised, any sign of w
    for (int c = 0; c < 3; ++c) pca_root[b * 3 + c] = U(rng);
    for (int i = 0; i < C; ++i) pca_coeffs[b * C + i] = 1.5 * U(rng);
    pca_flat[b] = b % 2;
  }
  std::ostringstream meta;
  meta << "{\"v_template\": [" << V << ", 3], \"shapedirs\": [" << 3 * V << ", " << S << "], \"posedirs\": ["
       << 3 * V << ", 135], \"J_regressor\": [16, " << V << "], \"weights\": [" << V << ", 16], \"poses\": [" << B
       << ", 48], \"betas\": [" << B << ", " << S << "], \"tsls\": [" << B << ", 3], \"quats\": [" << B
       << ", 64], \"pca_root\": [" << B << ", 3], \"pca_coeffs\": [" << B << ", " << C << "], \"pca_flat\": [" << B
       << "], \"hands_components\": [" << m.hands_components.rows() << ", 45], \"hands_mean\": [45], \"ncomps\": "
       << C << ", \"parents\": [";
  for (int j = 0; j < 16; ++j) meta << (j ? ", " : "") << m.parents[j];
  meta << "]}";
  std::ofstream(dir + "/meta.json") << meta.str();
  std::ofstream(dir + "/manopth_numpy.py") << kManopthNumpy;
  write_bin(dir + "/v_template.bin", m.v_template.data(), m.v_template.size());
  write_bin(dir + "/shapedirs.bin", m.shapedirs.data(), m.shapedirs.size());
  write_bin(dir + "/posedirs.bin", m.posedirs.data(), m.posedirs.size());
  write_bin(dir + "/J_regressor.bin", m.J_regressor.data(), m.J_regressor.size());
  write_bin(dir + "/weights.bin", m.weights.data(), m.weights.size());
  write_bin(dir + "/hands_components.bin", m.hands_components.data(), m.hands_components.size());
  write_bin(dir + "/hands_mean.bin", m.hands_mean.data(), 45);
  write_bin(dir + "/poses.bin", poses.data(), poses.size());
  write_bin(dir + "/betas.bin", betas.data(), betas.size());
  write_bin(dir + "/tsls.bin", tsls.data(), tsls.size());
  write_bin(dir + "/quats.bin", quats.data(), quats.size());
  write_bin(dir + "/pca_root.bin", pca_root.data(), pca_root.size());
  write_bin(dir + "/pca_coeffs.bin", pca_coeffs.data(), pca_coeffs.size());
  write_bin(dir + "/pca_flat.bin", pca_flat.data(), pca_flat.size());
  const std::string cmd = py + " " + dir + "/manopth_numpy.py " + dir;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  // The same parameters through the C++ pose conversions.
  std::vector<double> from_pca(B * 48), from_quat(B * 48);
  for (int b = 0; b < B; ++b) {
    const Pose48 pp = pose_from_pca(m, Eigen::Vector3d(pca_root.data() + 3 * b),
                                    Eigen::Map<const Eigen::VectorXd>(pca_coeffs.data() + C * b, C), pca_flat[b] != 0);
    const Pose48 pq = pose_from_quaternions(quats.data() + 64 * b);
    std::copy(pp.data(), pp.data() + 48, from_pca.begin() + 48 * b);
    std::copy(pq.data(), pq.data() + 48, from_quat.begin() + 48 * b);
  }
  const HandLayer layer(m);
  for (const auto& [mode, input] : {std::pair<std::string, const std::vector<double>*>{"aa", &poses},
                                    {"pca", &from_pca}, {"quat", &from_quat}}) {
    std::vector<double> rv(std::size_t(B) * V * 3), rj(std::size_t(B) * 48);
    std::ifstream(dir + "/out_verts_" + mode + ".bin", std::ios::binary)
        .read(reinterpret_cast<char*>(rv.data()), std::streamsize(rv.size() * 8));
    std::ifstream(dir + "/out_joints_" + mode + ".bin", std::ios::binary)
        .read(reinterpret_cast<char*>(rj.data()), std::streamsize(rj.size() * 8));
    std::vector<HandOutput> outs;
    layer.forward_batch(B, input->data(), betas.data(), tsls.data(), outs);
    double max_v = 0, max_j = 0, max_k = 0, scale = 0;
    for (int b = 0; b < B; ++b) {
      const double* ref_v = rv.data() + std::size_t(b) * V * 3;
      const double* ref_j = rj.data() + std::size_t(b) * 48;
      for (int i = 0; i < V * 3; ++i) {
        max_v = std::max(max_v, std::abs(outs[b].verts.data()[i] - ref_v[i]));
        scale = std::max(scale, std::abs(ref_v[i]));
      }
      for (int i = 0; i < 48; ++i) max_j = std::max(max_j, std::abs(outs[b].joints.data()[i] - ref_j[i]));
      // 21 keypoints: the reference joints and tip vertices in FACTS.md's order.
      for (int k = 0; k < 21; ++k) {
        const int src = kKeypointOrder[k];
        const double* e = src < 16 ? ref_j + 3 * src : ref_v + 3 * m.tip_vertex_ids[src - 16];
        for (int c = 0; c < 3; ++c) max_k = std::max(max_k, std::abs(outs[b].keypoints(k, c) - e[c]));
      }
    }
    EXPECT_GT(scale, 0.01) << mode;  // the reference produced real coordinates
    EXPECT_LT(max_v, 1e-9) << mode;
    EXPECT_LT(max_j, 1e-9) << mode;
    EXPECT_LT(max_k, 1e-9) << mode;
  }
  fs::remove_all(dir);
}

}  // namespace

TEST(HandLayer, MatchesNumpyManopthTranscription) {
  if (python_with_numpy().empty()) GTEST_SKIP() << "python3 with numpy not found";
  compare_with_numpy(random_model(120, 30, true, false), oakink::testing::temp_dir(), 6, 31);
  compare_with_numpy(random_model(80, 32, false, true), oakink::testing::temp_dir(), 4, 33);
}

TEST(HandLayer, OpenHandMatchesNumpyManopthTranscription) {
  if (python_with_numpy().empty()) GTEST_SKIP() << "python3 with numpy not found";
  compare_with_numpy(open_hand(Side::Right), oakink::testing::temp_dir(), 3, 34);
  compare_with_numpy(open_hand(Side::Left), oakink::testing::temp_dir(), 2, 35);
}

#ifdef OAKINK_HAVE_MANO_FIXTURES
// The layer on MANO-structured models read from pickles (tests/hand/fixtures/make_fixtures.py,
// MANO-sized: 778 vertices, dense posedirs) against the numpy transcription of manopth.
TEST(HandLayer, ManoPickleFixturesMatchNumpyManopthTranscription) {
  if (python_with_numpy().empty()) GTEST_SKIP() << "python3 with numpy not found";
  OAKINK_REQUIRE_MANO_FIXTURES(dir);
  for (const char* file : {"MANO_RIGHT.pkl", "MANO_LEFT.pkl"}) {
    const HandModel m = load_model(dir + "/" + file);
    EXPECT_EQ(m.num_vertices(), 778);
    EXPECT_TRUE(HandLayer(m).has_pose_blend_shapes());
    compare_with_numpy(m, oakink::testing::temp_dir(), 4, 40);
  }
  // Jacobians on the MANO-sized model (pose blend shapes on).
  const HandModel m = load_model(dir + "/MANO_RIGHT.pkl");
  const HandLayer layer(m);
  std::mt19937 rng(41);
  Eigen::VectorXd x(layer.num_params());
  x.head<48>() = random_pose(rng, 0.8);
  x.segment(48, 10) = random_vec(rng, 10, 1.0);
  x.tail<3>() = random_vec(rng, 3, 0.1);
  HandOutput out = layer.make_output(true), tmp = layer.make_output();
  layer.forward(x.data(), x.data() + 48, x.data() + 58, out, {true});
  auto fk = [&](const Eigen::VectorXd& y) {
    layer.forward(y.data(), y.data() + 48, y.data() + 58, tmp);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(tmp.verts.data(), tmp.verts.size()));
  };
  const auto r = check_jacobian(fk, x, out.d_verts);
  EXPECT_LT(r.max_abs_error, 1e-7) << r.summary();
}
#endif
