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

struct DistanceField {
  int width = 0, height = 0;
  std::vector<float> d;  // height * width, px; 0 on the foreground
  bool empty() const { return width == 0; }
  // Bilinear value at continuous pixel coordinates (OpenCV convention: pixel centres at
  // integers) and its gradient (px / px); outside the image the border value plus the
  // distance to the image box. Values beyond cap_px are clamped (gradient 0 there).
  double sample(const Vec2& uv, Vec2* gradient, double cap_px) const;
};

// \pre mask is a 1-channel image; non-zero pixels are foreground. An all-background mask
// gives a field of +infinity-like distances (width + height).
DistanceField outside_distance(const render::Image& mask);

}  // namespace oakink::annotate
