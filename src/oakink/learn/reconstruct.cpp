#include "oakink/learn/reconstruct.hpp"

#include <algorithm>
#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/marching_cubes.hpp"
#include "oakink/geom/sampling.hpp"

namespace oakink::learn {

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
  auto coord = [&](int i) { return float(-1.0 + pitch * i); };
  auto fidx = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(N) * (std::size_t(j) + std::size_t(N) * k); };
  std::vector<float> values(std::size_t(N) * N * N, 0.f);

  // Coarse pass.
  std::vector<float> pts;
  pts.reserve(std::size_t(nc) * nc * nc * 3);
  for (int k = 0; k < nc; ++k)
    for (int j = 0; j < nc; ++j)
      for (int i = 0; i < nc; ++i) pts.insert(pts.end(), {coord(i * s), coord(j * s), coord(k * s)});
  const std::vector<float> coarse = model.decode(code, pts, o.threads);
  auto cv = [&](int i, int j, int k) { return coarse[std::size_t(i) + std::size_t(nc) * (std::size_t(j) + std::size_t(nc) * k)]; };

  if (s == 1) {
    values = coarse;
  } else {
    const int cells = nc - 1;
    const float near = float(0.5 * std::sqrt(3.0) * pitch * s);
    std::vector<char> active(std::size_t(cells) * cells * cells, 0), dilated;
    auto cidx = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(cells) * (std::size_t(j) + std::size_t(cells) * k); };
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
          active[cidx(i, j, k)] = (lo < 0 && hi >= 0) || amin < near;
        }
    dilated = active;
    for (int k = 0; k < cells; ++k)
      for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i)
          if (active[cidx(i, j, k)])
            for (int dk = -1; dk <= 1; ++dk)
              for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                  const int a = i + di, b = j + dj, c = k + dk;
                  if (a >= 0 && b >= 0 && c >= 0 && a < cells && b < cells && c < cells) dilated[cidx(a, b, c)] = 1;
                }
    // Fine nodes: decoded when they touch an active cell, interpolated otherwise.
    std::vector<std::size_t> todo;
    pts.clear();
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i) {
          const int ci = std::min(i / s, cells - 1), cj = std::min(j / s, cells - 1), ck = std::min(k / s, cells - 1);
          bool near_surface = false;
          // A node on a cell face or corner belongs to every cell around it.
          for (int dk = (k % s == 0 && ck > 0 && k / s == ck) ? -1 : 0; dk <= 0 && !near_surface; ++dk)
            for (int dj = (j % s == 0 && cj > 0 && j / s == cj) ? -1 : 0; dj <= 0 && !near_surface; ++dj)
              for (int di = (i % s == 0 && ci > 0 && i / s == ci) ? -1 : 0; di <= 0 && !near_surface; ++di)
                near_surface = dilated[cidx(ci + di, cj + dj, ck + dk)];
          if (near_surface) {
            todo.push_back(fidx(i, j, k));
            pts.insert(pts.end(), {coord(i), coord(j), coord(k)});
          } else {
            const float u = float(i - ci * s) / s, v = float(j - cj * s) / s, w = float(k - ck * s) / s;
            float val = 0;
            for (int c = 0; c < 8; ++c) {
              const int a = c & 1, b = (c >> 1) & 1, d = (c >> 2) & 1;
              val += (a ? u : 1 - u) * (b ? v : 1 - v) * (d ? w : 1 - w) * cv(ci + a, cj + b, ck + d);
            }
            values[fidx(i, j, k)] = val;
          }
        }
    const std::vector<float> fine = model.decode(code, pts, o.threads);
    for (std::size_t t = 0; t < todo.size(); ++t) values[todo[t]] = fine[t];
  }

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
