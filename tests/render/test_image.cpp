// Images: PNG round trips, depth visualisation, downsampling, tiling, colours, font.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/render/color.hpp"
#include "oakink/render/image.hpp"
#include "oakink/render/text.hpp"
#include "testing/testing.hpp"

namespace oakink::render {
namespace {

Image pattern(int w, int h, int c) {
  Image img(w, h, c);
  for (std::size_t i = 0; i < img.data.size(); ++i) img.data[i] = std::uint8_t((i * 37 + i / 7) % 256);
  return img;
}

TEST(Png, RoundTripsGreyRgbAndRgba) {
  const std::string dir = oakink::testing::temp_dir();
  for (int c : {1, 3, 4}) {
    const Image img = pattern(37, 23, c);
    const std::string path = dir + "/img" + std::to_string(c) + ".png";
    write_png(path, img);
    const Image back = read_png(path);
    EXPECT_EQ(back.width, 37);
    EXPECT_EQ(back.height, 23);
    EXPECT_EQ(back.channels, c);
    EXPECT_EQ(back.data, img.data);
  }
  // Conversion on read: RGB -> RGBA gets opaque alpha.
  const Image rgba = read_png(dir + "/img3.png", 4);
  EXPECT_EQ(rgba.channels, 4);
  EXPECT_EQ(rgba.pixel(5, 6)[3], 255);
  EXPECT_EQ(rgba.pixel(5, 6)[1], pattern(37, 23, 3).pixel(5, 6)[1]);
}

TEST(Png, ErrorsNameTheFile) {
  const std::string dir = oakink::testing::temp_dir();
  try {
    read_png(dir + "/missing.png");
    FAIL();
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos);
  }
  {
    std::FILE* f = std::fopen((dir + "/junk.png").c_str(), "wb");
    std::fputs("not a png at all", f);
    std::fclose(f);
  }
  EXPECT_THROW(read_png(dir + "/junk.png"), IOError);
  EXPECT_THROW(write_png(dir + "/no/such/folder/x.png", pattern(4, 4, 3)), IOError);
  EXPECT_THROW(write_png(dir + "/empty.png", Image()), IOError);
  EXPECT_THROW(Image(4, 4, 2), InvalidInputError);
}

TEST(Image, SetGetAndFilled) {
  Image img = Image::filled(3, 2, Color(1, 0.5f, 0), 4);
  EXPECT_EQ(img.pixel(2, 1)[0], 255);
  EXPECT_EQ(img.pixel(2, 1)[1], 128);
  EXPECT_EQ(img.pixel(2, 1)[3], 255);
  img.set(1, 0, Color(0, 0, 1));
  EXPECT_TRUE(img.get(1, 0).isApprox(Color(0, 0, 1)));
}

TEST(DepthPng, NearIsWhiteFarIsDarkEmptyIsBlack) {
  DepthMap d(4, 1);
  d.z = {0.0f, 1.0f, 1.5f, 2.0f};
  const Image g = depth_to_grey(d);
  EXPECT_EQ(g.channels, 1);
  EXPECT_EQ(g.data[0], 0);
  EXPECT_EQ(g.data[1], 255);
  EXPECT_EQ(g.data[2], 155);
  EXPECT_EQ(g.data[3], 55);
  const Image fixed = depth_to_grey(d, 0.0, 4.0);  // explicit range (near 0: from camera)
  EXPECT_EQ(fixed.data[3], 155);
  const std::string path = oakink::testing::temp_dir() + "/depth.png";
  write_depth_png(path, d);
  EXPECT_EQ(read_png(path).data, g.data);
}

TEST(DepthPng, MillimetresRoundTripIn16Bits) {
  const std::string dir = oakink::testing::temp_dir();
  DepthMap d(5, 2);
  const float z[10] = {0.0f, 0.4567f, 1.0f, 65.535f, 70.0f, -1.0f, std::numeric_limits<float>::quiet_NaN(), 0.0004f, 0.0006f, 12.3454f};
  std::copy(z, z + 10, d.z.begin());
  write_depth_mm_png(dir + "/d.png", d);
  const DepthMap back = read_depth_mm_png(dir + "/d.png");
  ASSERT_EQ(back.width, 5);
  ASSERT_EQ(back.height, 2);
  // Rounded to the millimetre; empty, negative, not finite and beyond 65.535 m are 0.
  const float want[10] = {0.0f, 0.457f, 1.0f, 65.535f, 0.0f, 0.0f, 0.0f, 0.0f, 0.001f, 12.345f};
  for (int i = 0; i < 10; ++i) EXPECT_FLOAT_EQ(back.z[std::size_t(i)], want[i]) << i;
  // An 8-bit PNG is not a depth map in mm.
  write_png(dir + "/grey.png", Image(3, 3, 1, 7));
  EXPECT_THROW(read_depth_mm_png(dir + "/grey.png"), IOError);
  EXPECT_THROW(write_depth_mm_png(dir + "/no/such/dir/d.png", d), IOError);
}

TEST(Image, DownsampleIsABoxFilter) {
  Image img(4, 2, 1);
  img.data = {0, 10, 100, 101, 20, 30, 102, 103};
  const Image half = downsample(img, 2);
  ASSERT_EQ(half.width, 2);
  ASSERT_EQ(half.height, 1);
  EXPECT_EQ(half.data[0], 15);
  EXPECT_EQ(half.data[1], 102);  // 101.5 rounds up
  EXPECT_THROW(downsample(Image(3, 2, 1), 2), InvalidInputError);
}

TEST(Image, TileLaysOutCellsRowMajor) {
  std::vector<Image> views;
  for (int i = 0; i < 3; ++i) views.push_back(Image::filled(10, 8, Color(0.1f * i, 0, 0)));
  views[2] = Image::filled(6, 4, Color(0, 1, 0));
  const Image t = tile(views, 2, Color(1, 1, 1), 2);
  EXPECT_EQ(t.width, 2 * 10 + 2);
  EXPECT_EQ(t.height, 2 * 8 + 2);
  EXPECT_EQ(t.pixel(0, 0)[0], 0);
  EXPECT_EQ(t.pixel(12, 0)[0], to_byte(0.1f));
  EXPECT_EQ(t.pixel(10, 0)[0], 255);  // gap
  EXPECT_EQ(t.pixel(0, 10)[1], 255);  // third view, green, at row 2
  EXPECT_EQ(t.pixel(0, 10)[0], 0);
  EXPECT_EQ(t.pixel(7, 10)[0], 255);  // outside the smaller third view: background
  const Image auto_cols = tile(views);
  EXPECT_EQ(auto_cols.width, 20);  // ceil(sqrt(3)) = 2 columns
}

TEST(Palette, DeterministicDistinctAndWrapping) {
  std::set<std::tuple<int, int, int>> seen;
  for (int i = 0; i < kPaletteSize; ++i) {
    const Color c = palette_color(i);
    seen.insert({to_byte(c[0]), to_byte(c[1]), to_byte(c[2])});
    EXPECT_EQ(palette_color(i + kPaletteSize), c);
    for (int j = 0; j < i; ++j) EXPECT_GT((palette_color(j) - c).norm(), 0.17f) << i << " vs " << j;
    EXPECT_GT((palette_color(-1) - c).norm(), 0.1f);
  }
  EXPECT_EQ(int(seen.size()), kPaletteSize);
  EXPECT_GE(kPaletteSize, 20);
}

TEST(Colormap, EndpointsClampingAndMonotoneLightness) {
  EXPECT_TRUE(colormap(Colormap::Viridis, 0).isApprox(Color(0.267004f, 0.004874f, 0.329415f)));
  EXPECT_TRUE(colormap(Colormap::Viridis, 1).isApprox(Color(0.993248f, 0.906157f, 0.143936f)));
  EXPECT_EQ(colormap(Colormap::Viridis, -3), colormap(Colormap::Viridis, 0));
  EXPECT_EQ(colormap(Colormap::Viridis, 7), colormap(Colormap::Viridis, 1));
  EXPECT_EQ(colormap(Colormap::Hot, std::nan("")), colormap(Colormap::Hot, 0));
  EXPECT_TRUE(colormap(Colormap::Hot, 1).isApprox(Color(1, 1, 1)));
  auto luma = [](const Color& c) { return 0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]; };
  for (Colormap m : {Colormap::Viridis, Colormap::Hot}) {
    float prev = -1;
    for (int i = 0; i <= 100; ++i) {
      const float l = luma(colormap(m, i / 100.0));
      EXPECT_GE(l, prev - 1e-6f);
      prev = l;
    }
  }
  // Contact: from light grey to a dark red, ever less grey.
  EXPECT_GT(luma(colormap(Colormap::Contact, 0)), luma(colormap(Colormap::Contact, 1)));
}

TEST(Font, EveryPrintableGlyphIsDistinct) {
  std::set<std::vector<unsigned char>> seen;
  for (int c = 32; c <= 126; ++c) {
    const unsigned char* rows = glyph_rows(char(c));
    std::vector<unsigned char> g(rows, rows + kGlyphHeight);
    int lit = 0;
    for (auto r : g) {
      EXPECT_LT(r, 32) << "glyph " << char(c) << " wider than 5 columns";
      lit += __builtin_popcount(r);
    }
    EXPECT_EQ(lit == 0, c == ' ') << "glyph '" << char(c) << "'";
    EXPECT_TRUE(seen.insert(g).second) << "glyph '" << char(c) << "' duplicates another";
  }
  EXPECT_EQ(glyph_rows('\x01'), glyph_rows('?'));
}

TEST(Font, DrawTextStaysInsideItsBox) {
  Image img = Image::filled(80, 40, Color(1, 1, 1));
  const std::string text = "Az 90\nel -5";
  draw_text(img, 7, 3, text, Color(0, 0, 0), 2);
  EXPECT_EQ(text_width(text, 2), 5 * 6 * 2);
  EXPECT_EQ(text_height(text, 2), 2 * 9 * 2);
  int dark = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u)
      if (img.pixel(u, v)[0] == 0) {
        ++dark;
        EXPECT_GE(u, 7);
        EXPECT_LT(u, 7 + text_width(text, 2));
        EXPECT_GE(v, 3);
        EXPECT_LT(v, 3 + text_height(text, 2));
      }
  EXPECT_GT(dark, 40);
  // 'I' at scale 1: top bar of three pixels, then a centred stem.
  Image one = Image::filled(6, 9, Color(1, 1, 1));
  draw_text(one, 0, 0, "I", Color(0, 0, 0));
  EXPECT_EQ(one.pixel(0, 0)[0], 255);
  EXPECT_EQ(one.pixel(1, 0)[0], 0);
  EXPECT_EQ(one.pixel(2, 3)[0], 0);
  EXPECT_EQ(one.pixel(1, 3)[0], 255);
  // Clipped at the border without crashing.
  draw_text(one, -3, -4, "WWW", Color(0, 0, 0), 3);
}

}  // namespace
}  // namespace oakink::render
