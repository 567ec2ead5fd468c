#pragma once
// 8-bit images and float depth maps, PNG input/output, tiling and box downsampling.
// Pixel (u, v) is column u, row v; row 0 is the top of the picture.
#include <cstdint>
#include <string>
#include <vector>

#include "oakink/render/color.hpp"

namespace oakink::render {

// width x height pixels with 1 (grey / mask), 3 (RGB) or 4 (RGBA, straight alpha) channels.
struct Image {
  int width = 0;
  int height = 0;
  int channels = 3;
  std::vector<std::uint8_t> data;  // height * width * channels, row-major, channels interleaved

  Image() = default;
  // \pre width, height >= 0; channels in {1, 3, 4}. Every byte set to `fill`.
  Image(int width, int height, int channels, std::uint8_t fill = 0);
  // width x height RGB (or RGBA, opaque) image filled with `color`.
  static Image filled(int width, int height, const Color& color, int channels = 3);

  bool empty() const { return width == 0 || height == 0; }
  std::uint8_t* pixel(int u, int v) { return data.data() + (std::size_t(v) * width + u) * channels; }
  const std::uint8_t* pixel(int u, int v) const { return data.data() + (std::size_t(v) * width + u) * channels; }
  // Writes `color` at (u, v) (grey images take the mean; alpha set to 255). No bounds check.
  void set(int u, int v, const Color& color);
  // Colour at (u, v) in [0, 1] (grey replicated; alpha ignored).
  Color get(int u, int v) const;
};

// Per-pixel camera-space depth z (m) along the optical axis; 0 where nothing was hit.
struct DepthMap {
  int width = 0;
  int height = 0;
  std::vector<float> z;  // height * width, row-major

  DepthMap() = default;
  DepthMap(int w, int h) : width(w), height(h), z(std::size_t(w) * h, 0.0f) {}
  float at(int u, int v) const { return z[std::size_t(v) * width + u]; }
  float& at(int u, int v) { return z[std::size_t(v) * width + u]; }
};

// Writes a PNG (1, 3 or 4 channels); throws IOError naming the file when it cannot be written.
void write_png(const std::string& path, const Image& image);
// The PNG file's bytes, in memory (InvalidInputError for an image write_png refuses).
std::string encode_png(const Image& image);
// Reads a PNG; channels = 0 keeps the file's (grey+alpha becomes RGBA), else converts to
// 1, 3 or 4. Throws IOError naming the file and stb's reason.
Image read_png(const std::string& path, int channels = 0);

// Grey visualisation of a depth map: near_m -> white, far_m -> dark grey, empty -> black.
// near_m = far_m = 0 uses the minimum and maximum of the non-empty pixels.
Image depth_to_grey(const DepthMap& depth, double near_m = 0, double far_m = 0);
// write_png(path, depth_to_grey(depth, near_m, far_m)).
void write_depth_png(const std::string& path, const DepthMap& depth, double near_m = 0, double far_m = 0);

// Depth in millimetres as a 16-bit grey PNG (the RealSense / OakInk convention): each pixel
// round(z * 1000), 0 where empty or beyond 65.535 m. Written with libpng (stb writes 8 bits
// only); read back with read_depth_mm_png as metres. Throws IOError naming the file.
void write_depth_mm_png(const std::string& path, const DepthMap& depth);
DepthMap read_depth_mm_png(const std::string& path);

// Mean of each factor x factor block (box filter). \pre width, height divisible by factor.
Image downsample(const Image& image, int factor);
// Lays images out in a grid of `columns` (0: ceil(sqrt(n))) with `gap_px` of background
// between cells; every cell is the size of the largest image. Output channels = max input.
Image tile(const std::vector<Image>& images, int columns = 0, const Color& background = Color(1, 1, 1),
           int gap_px = 0);
// Copies `src` into `dst` with its top-left corner at (x, y), clipped to dst; channels are
// converted (grey -> RGB, alpha blended over dst).
void paste(Image& dst, const Image& src, int x, int y);

}  // namespace oakink::render
