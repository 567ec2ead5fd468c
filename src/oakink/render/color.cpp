#include "oakink/render/color.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace oakink::render {

namespace {

// Saturated hues first, then their light variants, then darker extras: neighbouring labels
// (which tend to be adjacent parts) get clearly different colours. No greys, so that the
// unlabelled grey stays distinct.
constexpr unsigned char kPalette[kPaletteSize][3] = {
    {31, 119, 180},  {255, 127, 14},  {44, 160, 44},   {214, 39, 40},   {148, 103, 189},
    {140, 86, 75},   {227, 119, 194}, {255, 221, 51},  {188, 189, 34},  {23, 190, 207},
    {174, 199, 232}, {255, 187, 120}, {152, 223, 138}, {255, 152, 150}, {180, 130, 255},
    {196, 156, 148}, {247, 182, 210}, {102, 51, 153},  {219, 219, 141}, {0, 90, 60},
    {0, 0, 128},     {128, 0, 0},     {0, 128, 128},   {85, 107, 47},
};

struct Stop {
  float t, r, g, b;
};

// Samples of matplotlib's viridis at t = 0, 0.1, ..., 1 (linear interpolation in between).
constexpr std::array<Stop, 11> kViridis = {{
    {0.0f, 0.267004f, 0.004874f, 0.329415f},
    {0.1f, 0.282623f, 0.140926f, 0.457517f},
    {0.2f, 0.253935f, 0.265254f, 0.529983f},
    {0.3f, 0.206756f, 0.371758f, 0.553117f},
    {0.4f, 0.163625f, 0.471133f, 0.558148f},
    {0.5f, 0.127568f, 0.566949f, 0.550556f},
    {0.6f, 0.134692f, 0.658636f, 0.517649f},
    {0.7f, 0.266941f, 0.748751f, 0.440573f},
    {0.8f, 0.477504f, 0.821444f, 0.318195f},
    {0.9f, 0.741388f, 0.873449f, 0.149561f},
    {1.0f, 0.993248f, 0.906157f, 0.143936f},
}};
constexpr std::array<Stop, 4> kHot = {{
    {0.0f, 0.0f, 0.0f, 0.0f},
    {0.375f, 1.0f, 0.0f, 0.0f},
    {0.75f, 1.0f, 1.0f, 0.0f},
    {1.0f, 1.0f, 1.0f, 1.0f},
}};
constexpr std::array<Stop, 4> kContact = {{
    {0.0f, 0.80f, 0.80f, 0.80f},
    {0.35f, 0.99f, 0.68f, 0.38f},
    {0.7f, 0.89f, 0.29f, 0.20f},
    {1.0f, 0.60f, 0.0f, 0.05f},
}};

template <std::size_t N>
Color sample(const std::array<Stop, N>& stops, double t) {
  if (!(t > 0)) t = 0;  // also catches NaN
  if (t > 1) t = 1;
  std::size_t i = 1;
  while (i + 1 < N && stops[i].t < t) ++i;
  const Stop& a = stops[i - 1];
  const Stop& b = stops[i];
  float w = float((t - a.t) / (b.t - a.t));
  w = std::clamp(w, 0.0f, 1.0f);
  return Color(a.r + w * (b.r - a.r), a.g + w * (b.g - a.g), a.b + w * (b.b - a.b));
}

}  // namespace

Color palette_color(int label) {
  if (label < 0) return Color(0.6f, 0.6f, 0.6f);
  const auto& c = kPalette[label % kPaletteSize];
  return Color(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f);
}

Color colormap(Colormap map, double t) {
  switch (map) {
    case Colormap::Viridis: return sample(kViridis, t);
    case Colormap::Hot: return sample(kHot, t);
    case Colormap::Contact: return sample(kContact, t);
  }
  return sample(kViridis, t);
}

}  // namespace oakink::render
