// Skeletons, labels and vertices drawn over capture views.
#include "oakink/annotate/overlay.hpp"

#include <algorithm>
#include <cmath>

#include "oakink/annotate/fit.hpp"

namespace oakink::annotate {

void draw_disc(render::Image& image, Vec2 c, double r, const render::Color& color) {
  const int x0 = int(std::floor(c.x() - r)), x1 = int(std::ceil(c.x() + r));
  const int y0 = int(std::floor(c.y() - r)), y1 = int(std::ceil(c.y() + r));
  for (int y = std::max(0, y0); y <= std::min(image.height - 1, y1); ++y)
    for (int x = std::max(0, x0); x <= std::min(image.width - 1, x1); ++x)
      if ((Vec2(x, y) - c).squaredNorm() <= r * r) image.set(x, y, color);
}

void draw_line(render::Image& image, Vec2 a, Vec2 b, const render::Color& color, int thickness) {
  const double len = (b - a).norm();
  if (!std::isfinite(len) || len > 4 * (image.width + image.height)) return;
  const int steps = std::max(1, int(std::ceil(len)));
  for (int i = 0; i <= steps; ++i) draw_disc(image, a + (b - a) * (double(i) / steps), 0.5 * thickness, color);
}

render::Image overlay_view(const CaptureCamera& cam, const render::Image& base, const OverlayLayers& L) {
  render::Image img(cam.width, cam.height, 3, 255);
  if (!base.empty()) {
    for (int v = 0; v < std::min(cam.height, base.height); ++v)
      for (int u = 0; u < std::min(cam.width, base.width); ++u) {
        render::Color c = base.get(u, v);
        if (base.channels == 1) c = c.x() > 0.5f ? render::Color(0.78f, 0.78f, 0.78f) : render::Color(1, 1, 1);
        img.set(u, v, c);
      }
  }
  auto project = [&](const Eigen::RowVector3d& X, Vec2& uv) {
    const Vec3 Xc = cam.to_camera(X.transpose());
    if (Xc.z() < 1e-3) return false;
    uv = cam.project_camera(Xc);
    return true;
  };
  if (L.fit_verts)
    for (int v = 0; v < L.fit_verts->rows(); v += 2) {
      Vec2 uv;
      if (project(L.fit_verts->row(v), uv)) draw_disc(img, uv, 0.8, render::Color(0.95f, 0.6f, 0.55f));
    }
  auto skeleton = [&](const hand::Mat21x3& J, const render::Color& color) {
    for (const auto& [a, b] : keypoint_bones()) {
      Vec2 pa, pb;
      if (project(J.row(a), pa) && project(J.row(b), pb)) draw_line(img, pa, pb, color, 2);
    }
  };
  if (L.truth) skeleton(*L.truth, render::Color(0.1f, 0.7f, 0.2f));
  if (L.fit) skeleton(*L.fit, render::Color(0.85f, 0.1f, 0.1f));
  if (L.labels)
    for (int j = 0; j < 21; ++j) {
      const double c = L.labels->uvc(j, 2);
      if (c <= 0) continue;
      const float s = float(std::clamp(c, 0.0, 1.0));
      draw_disc(img, L.labels->uvc.row(j).head<2>().transpose(), 2.5, render::Color(0.1f, 0.2f + 0.3f * (1 - s), 1.0f));
    }
  return img;
}

}  // namespace oakink::annotate

namespace oakink::annotate {

render::Image crop_zoom(const render::Image& image, Vec2 centre, double half, int out_w, int out_h) {
  render::Image out(out_w, out_h, image.channels, 255);
  const double scale = 2 * half / out_h;  // source px per output px
  for (int y = 0; y < out_h; ++y)
    for (int x = 0; x < out_w; ++x) {
      const int u = int(std::floor(centre.x() + (x + 0.5 - 0.5 * out_w) * scale));
      const int v = int(std::floor(centre.y() + (y + 0.5 - 0.5 * out_h) * scale));
      if (u < 0 || v < 0 || u >= image.width || v >= image.height) continue;
      std::copy_n(image.pixel(u, v), image.channels, out.pixel(x, y));
    }
  return out;
}

}  // namespace oakink::annotate
