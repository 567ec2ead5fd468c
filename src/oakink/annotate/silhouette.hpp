#pragma once
// The silhouette term's image side (docs/annotate.md, "E_sh"): the exact Euclidean distance
// (px) from every pixel to the nearest foreground pixel of a mask (Felzenszwalb and
// Huttenlocher's two-pass lower envelope), sampled bilinearly with its gradient at the
// projected hand vertices. Masks hold hand + object, so the term is one-sided: a hand vertex
// projecting outside the foreground is pulled back by its distance, one inside costs nothing.
#include <vector>

#include "oakink/annotate/camera.hpp"
#include "oakink/render/image.hpp"

namespace oakink::annotate {

// The field is kept only in a window around the foreground (its bounding box grown by the
// margin): beyond it every distance exceeds the margin, so a sample there is the margin, with
// no gradient. Windows keep long sequences small in memory and cheap to transform.
struct DistanceField {
  int width = 0, height = 0;   // the image (px)
  int x0 = 0, y0 = 0, w = 0, h = 0;  // the window (px)
  float margin = 0;            // the value beyond the window (px)
  std::vector<float> d;        // h * w, px; 0 on the foreground
  bool empty() const { return width == 0; }
  // The distance at pixel (u, v) of the image.
  double at(int u, int v) const;
  // Bilinear value at continuous pixel coordinates (OpenCV convention: pixel centres at
  // integers) and its gradient (px / px); outside the image the border value plus the
  // distance to the image box. Values beyond min(cap_px, margin) are clamped (gradient 0).
  double sample(const Vec2& uv, Vec2* gradient, double cap_px) const;
};

// \pre mask is a 1-channel image; non-zero pixels are foreground. Exact within margin_px
// of the foreground; an all-background mask gives a field that is margin_px everywhere.
DistanceField outside_distance(const render::Image& mask, double margin_px = 64);

}  // namespace oakink::annotate
