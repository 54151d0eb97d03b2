#include "output/font.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <tuple>

#ifndef STIFFMAP_FONT_DIR
#define STIFFMAP_FONT_DIR "/usr/share/fonts/truetype/dejavu"
#endif

namespace stiffmap::output {
namespace {

struct Run {
  std::u32string text;
  int shift = 0;  // +1 superscript, -1 subscript
};

std::u32string decode_utf8(std::string_view s) {
  std::u32string out;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    int n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    if (n == 0 || i + n > s.size()) {
      out.push_back(U'?');
      ++i;
      continue;
    }
    char32_t cp = n == 1 ? c : n == 2 ? (c & 0x1f) : n == 3 ? (c & 0x0f) : (c & 0x07);
    for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3f);
    out.push_back(cp);
    i += n;
  }
  return out;
}

std::vector<Run> split_runs(std::string_view text) {
  std::vector<Run> runs;
  const std::u32string all = decode_utf8(text);
  Run current;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if ((all[i] == U'^' || all[i] == U'_') && i + 1 < all.size() && all[i + 1] == U'{') {
      const std::size_t close = all.find(U'}', i + 2);
      if (close != std::u32string::npos) {
        if (!current.text.empty()) runs.push_back(current);
        runs.push_back({all.substr(i + 2, close - i - 2), all[i] == U'^' ? 1 : -1});
        current = {};
        i = close;
        continue;
      }
    }
    current.text.push_back(all[i]);
  }
  if (!current.text.empty() || runs.empty()) runs.push_back(current);
  return runs;
}

class FontLibrary {
 public:
  FontLibrary() {
    if (FT_Init_FreeType(&library_) != 0) throw std::runtime_error("FreeType: cannot initialise");
  }
  ~FontLibrary() {
    for (auto& [style, face] : faces_) FT_Done_Face(face);
    FT_Done_FreeType(library_);
  }
  FontLibrary(const FontLibrary&) = delete;
  FontLibrary& operator=(const FontLibrary&) = delete;

  FT_Face face(FontStyle style) {
    auto it = faces_.find(style);
    if (it != faces_.end()) return it->second;
    const std::string file =
        font_dir() + (style == FontStyle::bold ? "/DejaVuSans-Bold.ttf" : "/DejaVuSans.ttf");
    FT_Face f = nullptr;
    if (FT_New_Face(library_, file.c_str(), 0, &f) != 0) {
      throw std::runtime_error("FreeType: cannot load font " + file +
                               " (install fonts-dejavu-core)");
    }
    faces_[style] = f;
    return f;
  }

 private:
  FT_Library library_ = nullptr;
  std::map<FontStyle, FT_Face> faces_;
};

struct Placed {
  int x, y;  // top-left of the glyph bitmap relative to pen origin (y down, baseline at 0)
  int w, h;
  std::vector<std::uint8_t> pixels;
};

TextBitmap layout(FontLibrary& fonts, std::string_view text, int pixel_size, FontStyle style) {
  FT_Face face = fonts.face(style);
  const int small_size = std::max(1, static_cast<int>(std::lround(pixel_size * 0.7)));

  FT_Set_Pixel_Sizes(face, 0, pixel_size);
  const int ascender = static_cast<int>(std::ceil(face->size->metrics.ascender / 64.0));
  const int descender = static_cast<int>(std::ceil(-face->size->metrics.descender / 64.0));
  const int sup_rise = static_cast<int>(std::lround(pixel_size * 0.38));
  const int sub_drop = static_cast<int>(std::lround(pixel_size * 0.18));

  std::vector<Placed> glyphs;
  long pen = 0;  // 26.6 fixed point
  int top = -ascender, bottom = descender;
  for (const Run& run : split_runs(text)) {
    FT_Set_Pixel_Sizes(face, 0, run.shift == 0 ? pixel_size : small_size);
    const int rise = run.shift > 0 ? sup_rise : run.shift < 0 ? -sub_drop : 0;
    FT_UInt previous = 0;
    for (char32_t cp : run.text) {
      const FT_UInt index = FT_Get_Char_Index(face, cp);
      if (previous != 0 && index != 0 && FT_HAS_KERNING(face)) {
        FT_Vector kern;
        FT_Get_Kerning(face, previous, index, FT_KERNING_DEFAULT, &kern);
        pen += kern.x;
      }
      if (FT_Load_Glyph(face, index, FT_LOAD_RENDER) != 0) continue;
      const FT_GlyphSlot slot = face->glyph;
      Placed g;
      g.x = static_cast<int>((pen + 32) >> 6) + slot->bitmap_left;
      g.y = -rise - slot->bitmap_top;
      g.w = static_cast<int>(slot->bitmap.width);
      g.h = static_cast<int>(slot->bitmap.rows);
      g.pixels.resize(static_cast<std::size_t>(g.w) * g.h);
      for (int r = 0; r < g.h; ++r) {
        std::copy_n(slot->bitmap.buffer + r * slot->bitmap.pitch, g.w, g.pixels.data() + r * g.w);
      }
      top = std::min(top, g.y);
      bottom = std::max(bottom, g.y + g.h);
      glyphs.push_back(std::move(g));
      pen += slot->advance.x;
      previous = index;
    }
  }

  TextBitmap bitmap;
  int left = 0, right = static_cast<int>((pen + 63) >> 6);
  for (const Placed& g : glyphs) {
    left = std::min(left, g.x);
    right = std::max(right, g.x + g.w);
  }
  bitmap.width = std::max(1, right - left);
  bitmap.height = bottom - top;
  bitmap.baseline = -top;
  bitmap.alpha.assign(static_cast<std::size_t>(bitmap.width) * bitmap.height, 0);
  for (const Placed& g : glyphs) {
    for (int r = 0; r < g.h; ++r) {
      for (int c = 0; c < g.w; ++c) {
        std::uint8_t& dst =
            bitmap.alpha[static_cast<std::size_t>(g.y - top + r) * bitmap.width + (g.x - left + c)];
        dst = std::max(dst, g.pixels[static_cast<std::size_t>(r) * g.w + c]);
      }
    }
  }
  return bitmap;
}

}  // namespace

std::string font_dir() {
  if (const char* env = std::getenv("STIFFMAP_FONT_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return STIFFMAP_FONT_DIR;
}

const TextBitmap& rasterize_text(std::string_view text, int pixel_size, FontStyle style) {
  static std::mutex mutex;
  static std::map<std::tuple<std::string, int, FontStyle>, std::unique_ptr<TextBitmap>> cache;
  // FreeType objects serve one thread at a time: each figure thread lays out with its own, and
  // only the shared cache is locked (the first bitmap stored for a key is the one kept).
  thread_local FontLibrary fonts;
  auto key = std::make_tuple(std::string(text), pixel_size, style);
  {
    std::lock_guard lock(mutex);
    if (auto it = cache.find(key); it != cache.end()) return *it->second;
  }
  auto bitmap = std::make_unique<TextBitmap>(layout(fonts, text, pixel_size, style));
  std::lock_guard lock(mutex);
  return *cache.try_emplace(std::move(key), std::move(bitmap)).first->second;
}

}  // namespace stiffmap::output
