#include <algorithm>
#include <cmath>

#include "oakink/pipeline/report_detail.hpp"
#include "oakink/render/render.hpp"

namespace oakink::pipeline::report_detail {

std::string short_id(const std::string& id, std::size_t max) {
  if (id.size() <= max) return id;
  return "..." + id.substr(id.size() - (max - 3));
}

render::Image scatter(const Eigen::MatrixXd& Y, const std::vector<int>& group, const std::vector<bool>& big, int size) {
  render::Image img = render::Image::filled(size, size, render::Color(1, 1, 1));
  const int margin = 16;
  // Framed around the median; the scale follows the bulk of the points (1.5 times the 90th
  // percentile of their distance to the median), farther outliers sit on the frame.
  const int n = int(Y.rows());
  Eigen::Vector2d mid;
  for (int a = 0; a < 2; ++a) {
    std::vector<double> v(Y.col(a).data(), Y.col(a).data() + n);
    std::nth_element(v.begin(), v.begin() + n / 2, v.end());
    mid[a] = v[std::size_t(n / 2)];
  }
  std::vector<double> dist;
  for (int i = 0; i < n; ++i) dist.push_back(std::max(std::abs(Y(i, 0) - mid.x()), std::abs(Y(i, 1) - mid.y())));
  std::vector<double> sorted = dist;
  std::sort(sorted.begin(), sorted.end());
  const double p90 = sorted[std::size_t(std::min(n - 1, int(0.9 * n)))];
  const double half = std::max(1e-9, std::min(sorted.back(), 1.5 * p90));
  const double span = 2 * half;
  auto disc = [&](double cx, double cy, double r, const render::Color& c) {
    for (int v = int(cy - r) - 1; v <= int(cy + r) + 1; ++v)
      for (int u = int(cx - r) - 1; u <= int(cx + r) + 1; ++u)
        if (u >= 0 && v >= 0 && u < size && v < size &&
            (u + 0.5 - cx) * (u + 0.5 - cx) + (v + 0.5 - cy) * (v + 0.5 - cy) <= r * r)
          img.set(u, v, c);
  };
  // Frame.
  render::fill_rect(img, margin / 2, margin / 2, size - margin, 1, render::Color(0.6f, 0.6f, 0.6f));
  render::fill_rect(img, margin / 2, size - margin / 2, size - margin, 1, render::Color(0.6f, 0.6f, 0.6f));
  render::fill_rect(img, margin / 2, margin / 2, 1, size - margin, render::Color(0.6f, 0.6f, 0.6f));
  render::fill_rect(img, size - margin / 2, margin / 2, 1, size - margin, render::Color(0.6f, 0.6f, 0.6f));
  const double scale = (size - 2.0 * margin) / span;
  auto at = [&](int i) {
    const double lim = size / 2.0 - margin / 2.0;
    return Eigen::Vector2d(size / 2.0 + std::clamp((Y(i, 0) - mid.x()) * scale, -lim, lim),
                           size / 2.0 - std::clamp((Y(i, 1) - mid.y()) * scale, -lim, lim));
  };
  for (int pass = 0; pass < 3; ++pass)  // grey first, then coloured small points, sources on top
    for (int i = 0; i < int(Y.rows()); ++i) {
      const bool grey = group[std::size_t(i)] < 0;
      if ((pass == 0) != grey || (!grey && big[std::size_t(i)] != (pass == 2))) continue;
      const Eigen::Vector2d p = at(i);
      const render::Color c = grey ? render::Color(0.8f, 0.8f, 0.8f) : render::palette_color(group[std::size_t(i)]);
      if (pass == 2) {
        disc(p.x(), p.y(), 6.5, render::Color(0, 0, 0));
        disc(p.x(), p.y(), 5.0, c);
      } else {
        disc(p.x(), p.y(), 3.0, c);
      }
    }
  return img;
}
}  // namespace oakink::pipeline::report_detail
