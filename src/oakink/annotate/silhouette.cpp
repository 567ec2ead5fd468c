// Exact Euclidean distance transform (Felzenszwalb & Huttenlocher 2012) and its bilinear
// sampling for the silhouette term.
#include "oakink/annotate/silhouette.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "oakink/core/errors.hpp"

namespace oakink::annotate {
namespace {

// 1D squared distance transform of f (n samples) into d (lower envelope of parabolas).
void dt1d(const float* f, int n, float* d, std::vector<int>& v, std::vector<float>& z) {
  v.resize(n);
  z.resize(n + 1);
  const float inf = std::numeric_limits<float>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -inf;
  z[1] = inf;
  auto intersect = [&](int q, int p) { return ((f[q] + float(q) * q) - (f[p] + float(p) * p)) / (2.0f * float(q - p)); };
  for (int q = 1; q < n; ++q) {
    float s = intersect(q, v[k]);
    while (s <= z[k]) s = intersect(q, v[--k]);  // z[0] = -inf stops it
    v[++k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < float(q)) ++k;
    const float dq = float(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

DistanceField outside_distance(const render::Image& mask) {
  require(mask.channels == 1, "outside_distance: the mask must have 1 channel");
  const int W = mask.width, H = mask.height;
  DistanceField out;
  out.width = W;
  out.height = H;
  const float big = float(W + H) * float(W + H);
  std::vector<float> g(std::size_t(W) * H);
  bool any = false;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const bool fg = mask.data[i] != 0;
    any = any || fg;
    g[i] = fg ? 0.0f : big;
  }
  out.d.assign(g.size(), float(W + H));
  if (!any) return out;
  std::vector<int> v;
  std::vector<float> z, f(std::max(W, H)), d(std::max(W, H));
  for (int x = 0; x < W; ++x) {  // columns
    for (int y = 0; y < H; ++y) f[y] = g[std::size_t(y) * W + x];
    dt1d(f.data(), H, d.data(), v, z);
    for (int y = 0; y < H; ++y) g[std::size_t(y) * W + x] = d[y];
  }
  for (int y = 0; y < H; ++y) {  // rows
    dt1d(g.data() + std::size_t(y) * W, W, d.data(), v, z);
    for (int x = 0; x < W; ++x) out.d[std::size_t(y) * W + x] = std::sqrt(d[x]);
  }
  return out;
}

double DistanceField::sample(const Vec2& uv, Vec2* gradient, double cap_px) const {
  // Clamp into the box of pixel centres [0, W-1] x [0, H-1]; outside add the distance.
  const double u = std::clamp(uv.x(), 0.0, double(width - 1)), v = std::clamp(uv.y(), 0.0, double(height - 1));
  const Vec2 outside(uv.x() - u, uv.y() - v);
  const int x0 = std::min(int(std::floor(u)), width - 2 < 0 ? 0 : width - 2);
  const int y0 = std::min(int(std::floor(v)), height - 2 < 0 ? 0 : height - 2);
  const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
  const double a = u - x0, b = v - y0;
  auto at = [&](int x, int y) { return double(d[std::size_t(y) * width + x]); };
  const double c00 = at(x0, y0), c10 = at(x1, y0), c01 = at(x0, y1), c11 = at(x1, y1);
  const double dist = outside.norm();
  double value = (1 - b) * ((1 - a) * c00 + a * c10) + b * ((1 - a) * c01 + a * c11) + dist;
  Vec2 g((1 - b) * (c10 - c00) + b * (c11 - c01), (1 - a) * (c01 - c00) + a * (c11 - c10));
  if (outside.x() != 0) g.x() = outside.x() / dist;
  if (outside.y() != 0) g.y() = outside.y() / dist;
  if (value > cap_px) {
    value = cap_px;
    g.setZero();
  }
  if (gradient) *gradient = g;
  return value;
}

}  // namespace oakink::annotate
