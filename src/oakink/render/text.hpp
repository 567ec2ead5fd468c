#pragma once
// Captions with a built-in 5 x 8 bitmap font (printable ASCII 32..126; other bytes draw
// '?'). Each glyph cell is 6 x 9 px at scale 1 (one column and one row of spacing).
#include <string_view>

#include "oakink/render/image.hpp"

namespace oakink::render {

inline constexpr int kGlyphWidth = 5, kGlyphHeight = 8;        // glyph bitmap (px)
inline constexpr int kGlyphAdvance = 6, kLineAdvance = 9;      // cell size (px)

// 8 rows (top first) of the glyph of `c`; bit 4 of each row is the leftmost column.
const unsigned char* glyph_rows(char c);
// Draws `text` with its top-left corner at (x, y) (px), `scale` x `scale` px per font
// pixel, clipped to the image; '\n' starts a new line.
void draw_text(Image& image, int x, int y, std::string_view text, const Color& color, int scale = 1);
// Size in pixels of the text's bounding box at `scale` (widest line x number of lines).
int text_width(std::string_view text, int scale = 1);
int text_height(std::string_view text, int scale = 1);
// Fills the rectangle [x, x+w) x [y, y+h) (clipped) with `color`.
void fill_rect(Image& image, int x, int y, int w, int h, const Color& color);

}  // namespace oakink::render
