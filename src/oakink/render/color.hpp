#pragma once
// Colours for rendering: a categorical palette for integer labels (part ids, hand regions)
// and continuous colormaps for per-vertex scalars (contact heat maps).
#include <Eigen/Core>

namespace oakink::render {

// Linear RGB in [0, 1].
using Color = Eigen::Vector3f;

// Number of distinct colours in the categorical palette (labels wrap around modulo this).
inline constexpr int kPaletteSize = 24;
// Deterministic categorical colour of label `label` (>= 0; wraps modulo kPaletteSize);
// negative labels (unlabelled) give mid grey.
Color palette_color(int label);

enum class Colormap {
  Viridis,  // perceptually uniform dark blue -> green -> yellow
  Hot,      // black -> red -> yellow -> white
  Contact,  // light grey (no contact) -> orange -> dark red (full contact)
};
// Colour of `t` in [0, 1] (clamped; NaN gives the t = 0 colour).
Color colormap(Colormap map, double t);

// 8-bit channel of a [0, 1] value (clamped, rounded half up).
inline unsigned char to_byte(float v) {
  if (!(v > 0)) return 0;
  if (v >= 1) return 255;
  return static_cast<unsigned char>(v * 255.0f + 0.5f);
}

}  // namespace oakink::render
