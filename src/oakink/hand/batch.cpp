// HandLayer::forward_many: the forward pass of many hands at once, without Jacobians.
//
// Per hand the forward pass is dominated by the pose blend shapes: posedirs (3#V x 135, 2.5 MB
// in float64 for MANO) times lrotmin, about 0.63 MFLOP that read the whole matrix. Hand by
// hand that product is bound by memory: each hand reads posedirs again. Here a block of
// kLanes hands stacks its [beta; lrotmin] as the columns of one matrix, so the blend shapes of
// the block are one matrix-matrix product that reads [shapedirs | posedirs] once and keeps 16
// columns of accumulators in registers: bound by arithmetic instead. The skinning then runs
// over the same block with the hands as SIMD lanes (each vertex's blended transform is 12
// lanes-wide sums). The kinematic chain (16 Rodrigues rotations and 3 x 4 products per hand)
// stays in float64 and per hand; it is a few percent of the time.
//
// The baseline x86-64 build has SSE2 only; the two kernels are compiled three times
// (AVX-512, AVX2 + FMA, baseline: GCC's target_clones) and the loader picks the one the CPU
// runs. This file is compiled with -ffp-contract=fast (hand/CMakeLists.txt) so that the
// multiply-adds become FMAs in the AVX clones.
#include <algorithm>
#include <cstring>
#include <type_traits>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/hand/layer.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define OAKINK_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define OAKINK_SIMD_CLONES
#endif

namespace oakink::hand {

Precision parse_precision(const std::string& name) {
  if (name == "float64") return Precision::Float64;
  if (name == "float32") return Precision::Float32;
  throw InvalidInputError("precision '" + name + "' is not one of float64, float32.");
}

const char* precision_name(Precision p) { return p == Precision::Float64 ? "float64" : "float32"; }

namespace {

constexpr int kLanes = 16;  // hands per block (the SIMD lanes of the kernels)
constexpr int kRows = 4;    // rows of the blend matrix per register block

// out (M x C, row-major) = base (M) broadcast over the columns + Mat X, Mat (M x K) given
// transposed (MatT: K x M, row-major), X (K x C, row-major). Register blocks of kRows rows x
// C columns; the rows left over one by one.
template <class T, int C>
OAKINK_SIMD_CLONES void blend_kernel(int M, int K, const T* __restrict base, const T* __restrict MatT,
                                     const T* __restrict X, T* __restrict out) {
  int i = 0;
  for (; i + kRows <= M; i += kRows) {
    T acc[kRows][C];
    for (int r = 0; r < kRows; ++r)
      for (int c = 0; c < C; ++c) acc[r][c] = base[i + r];
    for (int k = 0; k < K; ++k) {
      const T* m = MatT + std::size_t(k) * M + i;
      const T a0 = m[0], a1 = m[1], a2 = m[2], a3 = m[3];
      const T* x = X + std::size_t(k) * C;
      for (int c = 0; c < C; ++c) {
        acc[0][c] += a0 * x[c];
        acc[1][c] += a1 * x[c];
        acc[2][c] += a2 * x[c];
        acc[3][c] += a3 * x[c];
      }
    }
    for (int r = 0; r < kRows; ++r) std::memcpy(out + std::size_t(i + r) * C, acc[r], sizeof(T) * C);
  }
  for (; i < M; ++i) {
    T acc[C];
    for (int c = 0; c < C; ++c) acc[c] = base[i];
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < C; ++c) acc[c] += MatT[std::size_t(k) * M + i] * X[std::size_t(k) * C + c];
    std::memcpy(out + std::size_t(i) * C, acc, sizeof(T) * C);
  }
}

// One hand (C = 1): out = base + sum_k x_k MatT[k], vector updates over all M rows, four
// columns of Mat per pass (a quarter of the loads and stores of out, which stays in L1 -
// 9 KB in float32 for MANO - while MatT streams).
template <class T>
OAKINK_SIMD_CLONES void blend_vector(int M, int K, const T* __restrict base, const T* __restrict MatT,
                                     const T* __restrict x, T* __restrict out) {
  for (int i = 0; i < M; ++i) out[i] = base[i];
  int k = 0;
  for (; k + 4 <= K; k += 4) {
    const T x0 = x[k], x1 = x[k + 1], x2 = x[k + 2], x3 = x[k + 3];
    const T* m0 = MatT + std::size_t(k) * M;
    const T *m1 = m0 + M, *m2 = m1 + M, *m3 = m2 + M;
    for (int i = 0; i < M; ++i) out[i] += x0 * m0[i] + x1 * m1[i] + x2 * m2[i] + x3 * m3[i];
  }
  for (; k < K; ++k) {
    const T xk = x[k];
    const T* m = MatT + std::size_t(k) * M;
    for (int i = 0; i < M; ++i) out[i] += xk * m[i];
  }
}

// One hand's skinning: T = sum_n w_n A_j in twelve values, x = T [p; 1] + tsl (as forward()).
template <class T>
OAKINK_SIMD_CLONES void skin_one(int V, const int* __restrict begin, const int* __restrict joint,
                                 const T* __restrict weight, const T* __restrict A, const T* __restrict P,
                                 const T* __restrict tsl, T* __restrict verts) {
  for (int v = 0; v < V; ++v) {
    T t[12] = {};
    for (int e = begin[v]; e < begin[v + 1]; ++e) {
      const T w = weight[e];
      const T* a = A + std::size_t(12) * joint[e];
      for (int i = 0; i < 12; ++i) t[i] += w * a[i];
    }
    const T p0 = P[3 * v], p1 = P[3 * v + 1], p2 = P[3 * v + 2];
    for (int r = 0; r < 3; ++r) verts[3 * v + r] = t[r] * p0 + t[3 + r] * p1 + t[6 + r] * p2 + t[9 + r] + tsl[r];
  }
}

// Linear blend skinning of C hands: for each vertex and output row r, the four entries
// (r, 3 + r, 6 + r, 9 + r) of T = sum_n w_n A_j (column-major 3 x 4, one lane per hand), then
// x_r = T_r . [p; 1] + tsl_r, written to hand c's row of `verts` (stride 3#V between hands).
// A: 16 * 12 rows x C; P: 3#V rows x C; tsl: 3 rows x C. Row by row keeps 4 x C accumulators
// in registers (12 x C spilled).
template <class T, int C>
OAKINK_SIMD_CLONES void skin_kernel(int V, int n, const int* __restrict begin, const int* __restrict joint,
                                    const T* __restrict weight, const T* __restrict A, const T* __restrict P,
                                    const T* __restrict tsl, T* __restrict verts) {
  const std::size_t stride = std::size_t(3) * V;
  for (int v = 0; v < V; ++v) {
    const T* p0 = P + std::size_t(3 * v) * C;
    const T* p1 = p0 + C;
    const T* p2 = p1 + C;
    const int e0 = begin[v], e1 = begin[v + 1];
    for (int r = 0; r < 3; ++r) {
      T acc[4][C];
      if (e0 == e1) {
        for (int q = 0; q < 4; ++q)
          for (int c = 0; c < C; ++c) acc[q][c] = T(0);
      } else {
        const T w = weight[e0];
        const T* a = A + std::size_t(12) * joint[e0] * C;
        for (int q = 0; q < 4; ++q)
          for (int c = 0; c < C; ++c) acc[q][c] = w * a[(3 * q + r) * C + c];
      }
      for (int e = e0 + 1; e < e1; ++e) {
        const T w = weight[e];
        const T* a = A + std::size_t(12) * joint[e] * C;
        for (int q = 0; q < 4; ++q)
          for (int c = 0; c < C; ++c) acc[q][c] += w * a[(3 * q + r) * C + c];
      }
      T x[C];
      for (int c = 0; c < C; ++c) x[c] = acc[0][c] * p0[c] + acc[1][c] * p1[c] + acc[2][c] * p2[c] + acc[3][c] + tsl[r * C + c];
      for (int c = 0; c < n; ++c) verts[c * stride + 3 * v + r] = x[c];
    }
  }
}

// Everything one worker needs for a block, reused across the blocks it runs.
template <class T>
struct BlockWork {
  std::vector<T> X, P, A, tsl, hand_verts;  // X: blend inputs, P: blended vertices
  std::array<Eigen::Matrix3d, 16> R;
  Mat16x3 J, origin;
  std::array<Eigen::Matrix<double, 3, 4>, 16> Ahand;
};

}  // namespace

template <class T>
void HandLayer::forward_many_impl(int B, const double* poses, const double* shapes, const double* tsls, T* verts,
                                  T* keypoints, int threads) const {
  if (B < 0) throw InvalidInputError("batch size is negative.");
  if (B == 0) return;
  if (!poses) throw InvalidInputError("forward_many: poses is null.");
  constexpr bool f32 = std::is_same_v<T, float>;
  const T* blend = f32 ? reinterpret_cast<const T*>(blend32_.data()) : reinterpret_cast<const T*>(blend64_.data());  // K x 3#V
  const T* vt = f32 ? reinterpret_cast<const T*>(v_template32_.data()) : reinterpret_cast<const T*>(model_.v_template.data());
  const T* sw = f32 ? reinterpret_cast<const T*>(skin_weight32_.data()) : reinterpret_cast<const T*>(skin_weight_.data());
  const int K = blend_cols_, M = 3 * V_;
  const int blocks = (B + kLanes - 1) / kLanes;
  const int workers = worker_count(threads, blocks);
  std::vector<BlockWork<T>> work(workers);

  parallel_for(blocks, workers, [&](int blk, int w) {
    BlockWork<T>& ws = work[w];
    const int b0 = blk * kLanes, n = std::min(kLanes, B - b0);
    const int C = n < 4 ? 1 : kLanes;  // a few hands: one by one (16 columns would be 16x the work)
    ws.X.assign(std::size_t(K) * C, T(0));
    ws.P.resize(std::size_t(M) * C);
    ws.A.assign(std::size_t(192) * C, T(0));
    ws.tsl.assign(std::size_t(3) * C, T(0));
    if (verts == nullptr) ws.hand_verts.resize(std::size_t(M) * (C == 1 ? 1 : n));  // for the tips
    for (int h = 0; h < n; h += (C == 1 ? 1 : n)) {
      const int lanes = C == 1 ? 1 : n;
      // Per hand: rotations, shaped rest joints, chain; its column of X, A and tsl.
      for (int l = 0; l < lanes; ++l) {
        const int b = b0 + h + l;
        const double* pose = poses + std::size_t(kPoseDim) * b;
        const double* beta = shapes ? shapes + std::size_t(S_) * b : nullptr;
        for (int j = 0; j < 16; ++j) rodrigues(Eigen::Vector3d(pose[3 * j], pose[3 * j + 1], pose[3 * j + 2]), ws.R[j], nullptr);
        ws.J = J_template_;
        if (beta && S_ > 0) {
          Eigen::Map<Eigen::Matrix<double, 48, 1>> Jv(ws.J.data());
          Jv.noalias() += J_shapedirs_ * Eigen::Map<const Eigen::VectorXd>(beta, S_);
        }
        chain(ws.R, ws.J, ws.origin, ws.Ahand);
        for (int s = 0; s < S_; ++s) ws.X[std::size_t(s) * C + l] = beta ? T(beta[s]) : T(0);
        if (has_posedirs_)
          for (int j = 1; j < 16; ++j)
            for (int r = 0; r < 3; ++r)
              for (int c = 0; c < 3; ++c)
                ws.X[std::size_t(S_ + 9 * (j - 1) + 3 * r + c) * C + l] = T(ws.R[j](r, c) - (r == c ? 1.0 : 0.0));
        for (int j = 0; j < 16; ++j)
          for (int i = 0; i < 12; ++i) ws.A[std::size_t(12 * j + i) * C + l] = T(ws.Ahand[j].data()[i]);
        const double* t = tsls ? tsls + std::size_t(3) * b : nullptr;
        for (int r = 0; r < 3; ++r) ws.tsl[std::size_t(r) * C + l] = t ? T(t[r]) : T(0);
        if (keypoints) {
          T* kp = keypoints + std::size_t(63) * b;
          for (int k = 0; k < 21; ++k) {
            const int src = kKeypointOrder[k];
            if (src < 16)
              for (int r = 0; r < 3; ++r) kp[3 * k + r] = T(ws.origin(src, r) + (t ? t[r] : 0.0));
          }
        }
      }
      // Blend shapes, then skinning, for these lanes.
      T* vout = verts ? verts + std::size_t(b0 + h) * M : ws.hand_verts.data();
      if (C == 1) {
        blend_vector<T>(M, K, vt, blend, ws.X.data(), ws.P.data());
        skin_one<T>(V_, skin_begin_.data(), skin_joint_.data(), sw, ws.A.data(), ws.P.data(), ws.tsl.data(), vout);
      } else {
        blend_kernel<T, kLanes>(M, K, vt, blend, ws.X.data(), ws.P.data());
        skin_kernel<T, kLanes>(V_, lanes, skin_begin_.data(), skin_joint_.data(), sw, ws.A.data(), ws.P.data(),
                               ws.tsl.data(), vout);
      }
      // The five tip keypoints are vertices.
      if (keypoints)
        for (int l = 0; l < lanes; ++l) {
          T* kp = keypoints + std::size_t(63) * (b0 + h + l);
          const T* hv = vout + std::size_t(l) * M;
          for (int k = 0; k < 21; ++k) {
            const int src = kKeypointOrder[k];
            if (src >= 16)
              for (int r = 0; r < 3; ++r) kp[3 * k + r] = hv[3 * model_.tip_vertex_ids[src - 16] + r];
          }
        }
    }
  });
}

void HandLayer::forward_many(int B, const double* poses, const double* shapes, const double* tsls, double* verts,
                             double* keypoints, int threads) const {
  forward_many_impl<double>(B, poses, shapes, tsls, verts, keypoints, threads);
}

void HandLayer::forward_many(int B, const double* poses, const double* shapes, const double* tsls, float* verts,
                             float* keypoints, int threads) const {
  forward_many_impl<float>(B, poses, shapes, tsls, verts, keypoints, threads);
}

}  // namespace oakink::hand
