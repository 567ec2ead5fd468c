#include "oakink/learn/reconstruct.hpp"

#include <algorithm>
#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/marching_cubes.hpp"
#include "oakink/geom/sampling.hpp"

namespace oakink::learn {

namespace {

struct GridValues {
  std::vector<float> values;
  std::vector<char> exact;  // 1: decoded, 0: interpolated
};

// The SDF on the N^3 nodes of [-1, 1]^3 (normalised units), decoded wherever the surface may
// be and interpolated elsewhere (ReconstructOptions::coarse_step). The coarse grid of every
// s-th node is itself made this way while it is large, so far from the surface only a few
// nodes are decoded: the nodes interpolated in an inactive coarse cell keep its corners' sign
// and at least its half diagonal in |value|, more than a finer cell's, so no finer cell made
// of them is active. \pre N = (nc - 1) * s + 1
GridValues grid_values(const DeepSdf& model, const std::vector<float>& code, int N, int s, int threads) {
  const double pitch = 2.0 / (N - 1);
  auto coord = [&](int i) { return float(-1.0 + pitch * i); };
  auto fidx = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(N) * (std::size_t(j) + std::size_t(N) * k); };
  std::vector<float> pts;
  if (s == 1) {
    pts.reserve(std::size_t(N) * N * N * 3);
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i) pts.insert(pts.end(), {coord(i), coord(j), coord(k)});
    return {model.decode(code, pts, threads), std::vector<char>(std::size_t(N) * N * N, 1)};
  }
  const int nc = (N - 1) / s + 1;
  constexpr int kSmallest = 17;  // coarse grids of fewer nodes per axis are decoded whole
  const GridValues coarse = grid_values(model, code, nc, (nc >= kSmallest && (nc - 1) % s == 0) ? s : 1, threads);
  auto cidx = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(nc) * (std::size_t(j) + std::size_t(nc) * k); };
  auto cv = [&](int i, int j, int k) { return coarse.values[cidx(i, j, k)]; };
  std::vector<float> values(std::size_t(N) * N * N, 0.f);
  // Every fine node starts with the trilinear interpolation of its coarse cell; the nodes on
  // coarse nodes are what the coarse grid holds (exact where it decoded them).
  const int cells = nc - 1;
  auto ccell = [&](int i) { return std::min(i / s, cells - 1); };
  std::vector<char> exact(values.size(), 0);
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        const int ci = ccell(i), cj = ccell(j), ck = ccell(k);
        const float u = float(i - ci * s) / s, v = float(j - cj * s) / s, w = float(k - ck * s) / s;
        float val = 0;
        for (int c = 0; c < 8; ++c) {
          const int a = c & 1, b = (c >> 1) & 1, d = (c >> 2) & 1;
          val += (a ? u : 1 - u) * (b ? v : 1 - v) * (d ? w : 1 - w) * cv(ci + a, cj + b, ck + d);
        }
        const bool on_coarse = i % s == 0 && j % s == 0 && k % s == 0;
        values[fidx(i, j, k)] = on_coarse ? cv(i / s, j / s, k / s) : val;
        exact[fidx(i, j, k)] = on_coarse && coarse.exact[cidx(i / s, j / s, k / s)];
      }
  // Seeds: the fine nodes of coarse cells that may hold surface (corner signs differ or some
  // |sdf| is below half the cell diagonal: a 1-Lipschitz SDF cannot change sign in a cell
  // whose corners are all farther than that).
  const float near = float(0.5 * std::sqrt(3.0) * pitch * s);
  std::vector<std::size_t> todo;
  std::vector<char> queued(values.size(), 0);
  auto want = [&](std::size_t n) {
    if (!exact[n] && !queued[n]) {
      queued[n] = 1;
      todo.push_back(n);
    }
  };
  for (int k = 0; k < cells; ++k)
    for (int j = 0; j < cells; ++j)
      for (int i = 0; i < cells; ++i) {
        float lo = 1e30f, hi = -1e30f, amin = 1e30f;
        for (int c = 0; c < 8; ++c) {
          const float v = cv(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          lo = std::min(lo, v);
          hi = std::max(hi, v);
          amin = std::min(amin, std::abs(v));
        }
        if (!((lo < 0 && hi >= 0) || amin < near)) continue;
        for (int c = 0; c <= s; ++c)
          for (int b = 0; b <= s; ++b)
            for (int a = 0; a <= s; ++a) want(fidx(i * s + a, j * s + b, k * s + c));
      }
  // Decode, then follow the surface: a fine cell with a decoded corner and a sign change (as
  // marching cubes sees it: inside is < 0) gets all its corners decoded, until no cell with
  // a sign change has an interpolated corner. The surface is then made of decoded values
  // only, as if every node had been decoded, wherever it leaves the seeded cells.
  while (!todo.empty()) {
    pts.clear();
    for (const std::size_t n : todo) {
      const int i = int(n % std::size_t(N)), j = int((n / std::size_t(N)) % std::size_t(N)), k = int(n / (std::size_t(N) * N));
      pts.insert(pts.end(), {coord(i), coord(j), coord(k)});
    }
    const std::vector<float> fine = model.decode(code, pts, threads);
    const std::vector<std::size_t> done = std::move(todo);
    todo.clear();
    for (std::size_t t = 0; t < done.size(); ++t) {
      values[done[t]] = fine[t];
      exact[done[t]] = 1;
    }
    for (const std::size_t n : done) {
      const int i = int(n % std::size_t(N)), j = int((n / std::size_t(N)) % std::size_t(N)), k = int(n / (std::size_t(N) * N));
      for (int ck = std::max(0, k - 1); ck <= std::min(k, N - 2); ++ck)
        for (int cj = std::max(0, j - 1); cj <= std::min(j, N - 2); ++cj)
          for (int ci = std::max(0, i - 1); ci <= std::min(i, N - 2); ++ci) {
            bool in = false, out = false, all = true;
            for (int c = 0; c < 8; ++c) {
              const std::size_t m = fidx(ci + (c & 1), cj + ((c >> 1) & 1), ck + ((c >> 2) & 1));
              (values[m] < 0 ? in : out) = true;
              all = all && exact[m];
            }
            if (in && out && !all)
              for (int c = 0; c < 8; ++c) want(fidx(ci + (c & 1), cj + ((c >> 1) & 1), ck + ((c >> 2) & 1)));
          }
    }
  }
  return {std::move(values), std::move(exact)};
}

}  // namespace

geom::Mesh reconstruct_mesh(const DeepSdf& model, const std::vector<float>& code, const ReconstructOptions& o) {
  require(o.resolution >= 8, "reconstruct_mesh: resolution must be >= 8 (got " + std::to_string(o.resolution) + ")");
  require(o.coarse_step >= 1, "reconstruct_mesh: coarse_step must be >= 1");
  require(o.threads >= 1, "reconstruct_mesh: threads must be >= 1");
  require(int(code.size()) == model.options().code_size,
          "reconstruct_mesh: the code has " + std::to_string(code.size()) + " values, the model expects " +
              std::to_string(model.options().code_size));
  const int s = o.coarse_step;
  const int nc = (o.resolution - 1 + s - 1) / s + 1;  // coarse nodes per axis
  const int N = (nc - 1) * s + 1;                      // fine nodes per axis
  const double pitch = 2.0 / (N - 1);                  // normalised units
  auto fidx = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(N) * (std::size_t(j) + std::size_t(N) * k); };
  const std::vector<float> values = grid_values(model, code, N, s, o.threads).values;

  // Metres: x = x_n / scale + centre; distances / scale. The border is forced outside so the
  // surface closes.
  const Normalization& nz = model.normalization();
  geom::Grid3 grid;
  grid.origin = nz.to_metres(geom::Vec3(-1, -1, -1));
  grid.pitch = pitch / nz.scale_per_m;
  grid.nx = grid.ny = grid.nz = N;
  grid.values.resize(values.size());
  const double outside = pitch;
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        double v = values[fidx(i, j, k)];
        if (i == 0 || j == 0 || k == 0 || i == N - 1 || j == N - 1 || k == N - 1) v = std::max(v, outside);
        grid.values[fidx(i, j, k)] = v / nz.scale_per_m;
      }
  return geom::marching_cubes(grid, 0.0);
}

ChamferResult chamfer_distance(const geom::Mesh& a, const geom::Mesh& b, int samples, std::uint64_t seed) {
  require(samples >= 1, "chamfer_distance: samples must be >= 1");
  require(!a.empty() && geom::surface_area(a) > 0, "chamfer_distance: the first mesh is empty or has zero area");
  require(!b.empty() && geom::surface_area(b) > 0, "chamfer_distance: the second mesh is empty or has zero area");
  const geom::SurfaceSamples sa = geom::sample_uniform(a, samples, seed);
  const geom::SurfaceSamples sb = geom::sample_uniform(b, samples, seed + 1);
  const geom::KdTree ta(sa.points), tb(sb.points);
  auto mean_nn = [](const geom::MatX3d& P, const geom::KdTree& tree) {
    double sum = 0;
    for (int i = 0; i < P.rows(); ++i) {
      double d2 = 0;
      tree.nearest(P.row(i).transpose(), &d2);
      sum += std::sqrt(d2);
    }
    return sum / double(P.rows());
  };
  ChamferResult r;
  r.samples = samples;
  r.a_to_b_mm = 1e3 * mean_nn(sa.points, tb);
  r.b_to_a_mm = 1e3 * mean_nn(sb.points, ta);
  r.chamfer_mm = 0.5 * (r.a_to_b_mm + r.b_to_a_mm);
  return r;
}

}  // namespace oakink::learn
