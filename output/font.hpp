#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace stiffmap::output {

enum class FontStyle { regular, bold };

// One string rasterised by FreeType into an 8-bit coverage bitmap.
struct TextBitmap {
  int width = 0;
  int height = 0;
  int baseline = 0;  // rows from the top of the bitmap to the baseline
  std::vector<std::uint8_t> alpha;
};

// Rasterises UTF-8 text with DejaVu Sans at `pixel_size` (em height in pixels). "^{...}" and
// "_{...}" mark superscript and subscript runs (e.g. "10^{-3}", "N mm^{-1}").
// The bitmap's height always spans the font's ascender to descender, so strings of one size share
// a baseline when aligned by their boxes. Thread-safe; results are cached.
const TextBitmap& rasterize_text(std::string_view text, int pixel_size,
                                 FontStyle style = FontStyle::regular);

// The folder holding DejaVuSans.ttf (STIFFMAP_FONT_DIR, overridable by $STIFFMAP_FONT_DIR).
std::string font_dir();

}  // namespace stiffmap::output
