#include "oakink/render/image.hpp"

#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include "oakink/core/errors.hpp"

// stb is compiled into this translation unit only, with internal linkage, so that another
// module using stb (or linking Debian's libstb) cannot clash with it.
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#define STB_IMAGE_STATIC
#define STBI_ONLY_PNG
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

namespace oakink::render {

Image::Image(int w, int h, int c, std::uint8_t fill) : width(w), height(h), channels(c) {
  require(w >= 0 && h >= 0, "image size must be non-negative, got " + std::to_string(w) + "x" + std::to_string(h));
  require(c == 1 || c == 3 || c == 4, "image channels must be 1, 3 or 4, got " + std::to_string(c));
  data.assign(std::size_t(w) * h * c, fill);
}

Image Image::filled(int w, int h, const Color& color, int c) {
  Image img(w, h, c, 255);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) img.set(u, v, color);
  return img;
}

void Image::set(int u, int v, const Color& color) {
  std::uint8_t* p = pixel(u, v);
  if (channels == 1) {
    p[0] = to_byte((color[0] + color[1] + color[2]) / 3.0f);
    return;
  }
  p[0] = to_byte(color[0]);
  p[1] = to_byte(color[1]);
  p[2] = to_byte(color[2]);
  if (channels == 4) p[3] = 255;
}

Color Image::get(int u, int v) const {
  const std::uint8_t* p = pixel(u, v);
  if (channels == 1) return Color::Constant(p[0] / 255.0f);
  return Color(p[0] / 255.0f, p[1] / 255.0f, p[2] / 255.0f);
}

namespace {

// Why `image` cannot be a PNG ("" when it can).
std::string png_problem(const Image& image) {
  if (image.empty()) return "the image is empty.";
  if (image.channels != 1 && image.channels != 3 && image.channels != 4)
    return std::to_string(image.channels) + " channels (need 1, 3 or 4).";
  if (image.data.size() != std::size_t(image.width) * image.height * image.channels)
    return "the pixel buffer does not hold " + std::to_string(image.width) + "x" + std::to_string(image.height) +
           " pixels.";
  return {};
}

}  // namespace

std::string encode_png(const Image& image) {
  if (const std::string problem = png_problem(image); !problem.empty())
    throw InvalidInputError("cannot encode a PNG: " + problem);
  std::string out;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), std::size_t(size));
  };
  if (!stbi_write_png_to_func(append, &out, image.width, image.height, image.channels, image.data.data(),
                              image.width * image.channels))
    throw InvalidInputError("cannot encode a PNG of " + std::to_string(image.width) + "x" +
                            std::to_string(image.height) + " pixels");
  return out;
}

void write_png(const std::string& path, const Image& image) {
  if (const std::string problem = png_problem(image); !problem.empty())
    throw IOError("cannot write PNG '" + path + "': " + problem);
  int ok = stbi_write_png(path.c_str(), image.width, image.height, image.channels, image.data.data(),
                          image.width * image.channels);
  if (!ok) {
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
      throw IOError("cannot write PNG '" + path + "': folder '" + parent.string() + "' does not exist.");
    throw IOError("cannot write PNG '" + path + "': no permission or disk full.");
  }
}

namespace {
std::string reason() {
  const char* r = stbi_failure_reason();
  return r ? r : "not a PNG file";
}
}  // namespace

Image read_png(const std::string& path, int channels) {
  if (channels != 0 && channels != 1 && channels != 3 && channels != 4)
    throw InvalidInputError("read_png: channels must be 0, 1, 3 or 4, got " + std::to_string(channels));
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw IOError("cannot read PNG '" + path + "': no such file.");
  int w = 0, h = 0, file_channels = 0;
  if (!stbi_info(path.c_str(), &w, &h, &file_channels))
    throw IOError("cannot read PNG '" + path + "': " + reason() + ".");
  int want = channels != 0 ? channels : (file_channels == 2 ? 4 : file_channels);
  unsigned char* pixels = stbi_load(path.c_str(), &w, &h, &file_channels, want);
  if (!pixels)
    throw IOError("cannot read PNG '" + path + "': " + reason() + ".");
  Image img(w, h, want);
  std::memcpy(img.data.data(), pixels, img.data.size());
  stbi_image_free(pixels);
  return img;
}

Image depth_to_grey(const DepthMap& depth, double near_m, double far_m) {
  if (near_m == 0 && far_m == 0) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (float z : depth.z)
      if (z > 0) {
        lo = std::min(lo, double(z));
        hi = std::max(hi, double(z));
      }
    near_m = std::isfinite(lo) ? lo : 0;
    far_m = std::isfinite(hi) ? hi : 1;
  }
  require(far_m >= near_m, "depth_to_grey: far_m must not be below near_m");
  const double span = std::max(far_m - near_m, 1e-12);
  Image img(depth.width, depth.height, 1, 0);
  for (std::size_t i = 0; i < depth.z.size(); ++i) {
    float z = depth.z[i];
    if (!(z > 0)) continue;
    double s = std::clamp((z - near_m) / span, 0.0, 1.0);
    // 255 (near) .. 55 (far): the far end stays distinguishable from empty (0).
    img.data[i] = std::uint8_t(std::lround(255.0 - 200.0 * s));
  }
  return img;
}

void write_depth_png(const std::string& path, const DepthMap& depth, double near_m, double far_m) {
  write_png(path, depth_to_grey(depth, near_m, far_m));
}

void write_depth_mm_png(const std::string& path, const DepthMap& depth) {
  require(depth.width > 0 && depth.height > 0 && depth.z.size() == std::size_t(depth.width) * depth.height,
          "write_depth_mm_png: an empty or inconsistent depth map");
  // PNG stores 16-bit samples big-endian.
  std::vector<png_byte> rows(std::size_t(depth.width) * depth.height * 2);
  for (std::size_t i = 0; i < depth.z.size(); ++i) {
    const float z = depth.z[i];
    const double mm = std::isfinite(z) && z > 0 ? std::round(double(z) * 1000.0) : 0.0;
    const auto v = static_cast<std::uint16_t>(mm <= 65535.0 ? mm : 0.0);
    rows[2 * i] = png_byte(v >> 8);
    rows[2 * i + 1] = png_byte(v & 0xff);
  }
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw IOError("cannot write PNG '" + path + "': " + std::strerror(errno) + ".");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  volatile bool ok = png && info;  // volatile: read after a longjmp from libpng
  if (ok && setjmp(png_jmpbuf(png))) ok = false;
  else if (ok) {
    png_init_io(png, f);
    png_set_compression_level(png, 3);
    png_set_IHDR(png, info, png_uint_32(depth.width), png_uint_32(depth.height), 16, PNG_COLOR_TYPE_GRAY,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int v = 0; v < depth.height; ++v) png_write_row(png, rows.data() + std::size_t(v) * depth.width * 2);
    png_write_end(png, nullptr);
  }
  png_destroy_write_struct(png ? &png : nullptr, info ? &info : nullptr);
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw IOError("cannot write PNG '" + path + "': the write failed (disk full?).");
}

DepthMap read_depth_mm_png(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IOError("cannot read PNG '" + path + "': no such file.");
  int w = 0, h = 0, c = 0;
  if (!stbi_info(path.c_str(), &w, &h, &c)) throw IOError("cannot read PNG '" + path + "': " + reason() + ".");
  if (!stbi_is_16_bit(path.c_str()) || c != 1)
    throw IOError("cannot read depth PNG '" + path + "': expected a 16-bit grey PNG (millimetres), found " +
                  std::to_string(c) + " channel(s) of " + (stbi_is_16_bit(path.c_str()) ? "16" : "8") + " bits.");
  std::uint16_t* px = stbi_load_16(path.c_str(), &w, &h, &c, 1);
  if (!px) throw IOError("cannot read PNG '" + path + "': " + reason() + ".");
  DepthMap d(w, h);
  for (std::size_t i = 0; i < d.z.size(); ++i) d.z[i] = float(px[i] / 1000.0);
  stbi_image_free(px);
  return d;
}

Image downsample(const Image& image, int factor) {
  require(factor >= 1, "downsample: factor must be at least 1");
  if (factor == 1) return image;
  require(image.width % factor == 0 && image.height % factor == 0,
          "downsample: image size " + std::to_string(image.width) + "x" + std::to_string(image.height) +
              " is not divisible by " + std::to_string(factor));
  const int w = image.width / factor, h = image.height / factor, c = image.channels;
  Image out(w, h, c);
  const int n = factor * factor;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      for (int k = 0; k < c; ++k) {
        int sum = 0;
        for (int dv = 0; dv < factor; ++dv)
          for (int du = 0; du < factor; ++du) sum += image.pixel(u * factor + du, v * factor + dv)[k];
        out.pixel(u, v)[k] = std::uint8_t((sum + n / 2) / n);
      }
  return out;
}

void paste(Image& dst, const Image& src, int x, int y) {
  for (int v = std::max(0, -y); v < src.height && y + v < dst.height; ++v)
    for (int u = std::max(0, -x); u < src.width && x + u < dst.width; ++u) {
      const std::uint8_t* s = src.pixel(u, v);
      std::uint8_t* d = dst.pixel(x + u, y + v);
      std::uint8_t rgb[3] = {s[0], src.channels >= 3 ? s[1] : s[0], src.channels >= 3 ? s[2] : s[0]};
      const int alpha = src.channels == 4 ? s[3] : 255;
      if (dst.channels == 1) {
        int grey = (rgb[0] + rgb[1] + rgb[2] + 1) / 3;
        d[0] = std::uint8_t((grey * alpha + d[0] * (255 - alpha) + 127) / 255);
        continue;
      }
      for (int k = 0; k < 3; ++k) d[k] = std::uint8_t((rgb[k] * alpha + d[k] * (255 - alpha) + 127) / 255);
      if (dst.channels == 4) d[3] = std::uint8_t(alpha + (d[3] * (255 - alpha) + 127) / 255);
    }
}

Image tile(const std::vector<Image>& images, int columns, const Color& background, int gap_px) {
  require(!images.empty(), "tile: no images given");
  require(gap_px >= 0, "tile: gap_px must be non-negative");
  const int n = int(images.size());
  if (columns <= 0) columns = int(std::ceil(std::sqrt(double(n))));
  columns = std::min(columns, n);
  const int rows = (n + columns - 1) / columns;
  int cw = 0, ch = 0, channels = 1;
  for (const Image& img : images) {
    cw = std::max(cw, img.width);
    ch = std::max(ch, img.height);
    channels = std::max(channels, img.channels);
  }
  if (channels == 1 && (background[0] != background[1] || background[1] != background[2])) channels = 3;
  Image out = Image::filled(columns * cw + (columns - 1) * gap_px, rows * ch + (rows - 1) * gap_px, background,
                            channels == 1 ? 3 : channels);
  if (channels == 1) {
    Image grey(out.width, out.height, 1, to_byte(background.mean()));
    out = std::move(grey);
  }
  for (int i = 0; i < n; ++i) paste(out, images[i], (i % columns) * (cw + gap_px), (i / columns) * (ch + gap_px));
  return out;
}

}  // namespace oakink::render
