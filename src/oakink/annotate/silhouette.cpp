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

DistanceField outside_distance(const render::Image& mask, double margin_px) {
  require(mask.channels == 1, "outside_distance: the mask must have 1 channel");
  const int W = mask.width, H = mask.height;
  DistanceField out;
  out.width = W;
  out.height = H;
  out.margin = float(margin_px);
  int lo_x = W, lo_y = H, hi_x = -1, hi_y = -1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (mask.data[std::size_t(y) * W + x]) {
        lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x);
        lo_y = std::min(lo_y, y), hi_y = std::max(hi_y, y);
      }
  if (hi_x < 0) return out;  // no foreground: margin everywhere
  const int m = int(std::ceil(margin_px)) + 1;
  out.x0 = std::max(0, lo_x - m);
  out.y0 = std::max(0, lo_y - m);
  out.w = std::min(W, hi_x + m + 1) - out.x0;
  out.h = std::min(H, hi_y + m + 1) - out.y0;
  const int w = out.w, h = out.h;
  const float big = float(w + h) * float(w + h);
  std::vector<float> g(std::size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) g[std::size_t(y) * w + x] = mask.data[std::size_t(y + out.y0) * W + x + out.x0] ? 0.0f : big;
  out.d.resize(g.size());
  std::vector<int> v;
  std::vector<float> z, f(std::max(w, h)), d(std::max(w, h));
  for (int x = 0; x < w; ++x) {  // columns
    for (int y = 0; y < h; ++y) f[y] = g[std::size_t(y) * w + x];
    dt1d(f.data(), h, d.data(), v, z);
    for (int y = 0; y < h; ++y) g[std::size_t(y) * w + x] = d[y];
  }
  for (int y = 0; y < h; ++y) {  // rows
    dt1d(g.data() + std::size_t(y) * w, w, d.data(), v, z);
    for (int x = 0; x < w; ++x) out.d[std::size_t(y) * w + x] = std::min(std::sqrt(d[x]), out.margin);
  }
  return out;
}

double DistanceField::at(int u, int v) const {
  const int x = u - x0, y = v - y0;
  if (x < 0 || y < 0 || x >= w || y >= h) return margin;
  return d[std::size_t(y) * w + x];
}

double DistanceField::sample(const Vec2& uv, Vec2* gradient, double cap_px) const {
  const double cap = std::min(cap_px, double(margin));
  // Clamp into the box of pixel centres [0, W-1] x [0, H-1]; outside add the distance.
  const double u = std::clamp(uv.x(), 0.0, double(width - 1)), v = std::clamp(uv.y(), 0.0, double(height - 1));
  const Vec2 outside(uv.x() - u, uv.y() - v);
  const int xa = std::min(int(std::floor(u)), std::max(0, width - 2));
  const int ya = std::min(int(std::floor(v)), std::max(0, height - 2));
  const int xb = std::min(xa + 1, width - 1), yb = std::min(ya + 1, height - 1);
  const double a = u - xa, b = v - ya;
  const double c00 = at(xa, ya), c10 = at(xb, ya), c01 = at(xa, yb), c11 = at(xb, yb);
  const double dist = outside.norm();
  double value = (1 - b) * ((1 - a) * c00 + a * c10) + b * ((1 - a) * c01 + a * c11) + dist;
  Vec2 g((1 - b) * (c10 - c00) + b * (c11 - c01), (1 - a) * (c01 - c00) + a * (c11 - c10));
  if (outside.x() != 0) g.x() = outside.x() / dist;
  if (outside.y() != 0) g.y() = outside.y() / dist;
  if (value >= cap) {
    value = cap;
    g.setZero();
  }
  if (gradient) *gradient = g;
  return value;
}

}  // namespace oakink::annotate
