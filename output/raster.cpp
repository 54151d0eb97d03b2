#include "output/raster.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace stiffmap::output {
namespace {

constexpr int kOne = 256;  // fixed-point subpixel units, as llvmpipe's rasteriser
// The standard 4x sample positions in 1/256 px from the pixel's top-left corner, mirrored
// vertically (GL counts window rows bottom-up).
constexpr std::array<int, 4> kSx{96, 224, 32, 160};
constexpr std::array<int, 4> kSy{224, 160, 96, 32};
constexpr unsigned kAll = 0xF;

std::uint8_t unorm8(float v) {
  return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
}

// round(a * b / 255), as llvmpipe's 8-bit blend arithmetic.
int mul255(int a, int b) {
  const int t = a * b + 128;
  return (t + (t >> 8)) >> 8;
}

struct Src {
  std::uint8_t r, g, b, a;
};

Src src(float r, float g, float b, float a) { return {unorm8(r), unorm8(g), unorm8(b), unorm8(a)}; }

void put(std::uint8_t* d, Src s) {
  if (s.a == 255) {
    d[0] = s.r, d[1] = s.g, d[2] = s.b;
    return;
  }
  const int ia = 255 - s.a;
  d[0] = static_cast<std::uint8_t>(std::min(255, mul255(s.r, s.a) + mul255(d[0], ia)));
  d[1] = static_cast<std::uint8_t>(std::min(255, mul255(s.g, s.a) + mul255(d[1], ia)));
  d[2] = static_cast<std::uint8_t>(std::min(255, mul255(s.b, s.a) + mul255(d[2], ia)));
}

// The frame: one RGBA pixel each, and four RGB samples for the pixels an edge has crossed. Such a
// "split" pixel is marked in a bitmap and its own four bytes hold the index of its samples until
// resolve() writes their average there.
class Frame {
 public:
  void begin(const Scene& scene, Image& image) {
    w_ = scene.width;
    h_ = scene.height;
    image.width = w_;
    image.height = h_;
    image.rgba.resize(static_cast<std::size_t>(w_) * h_ * 4);
    px_ = image.rgba.data();
    const std::uint8_t bg[4] = {scene.background.r, scene.background.g, scene.background.b, 255};
    std::uint32_t word;
    std::memcpy(&word, bg, 4);
    std::fill_n(reinterpret_cast<std::uint32_t*>(px_), static_cast<std::size_t>(w_) * h_, word);
    words_ = (w_ + 63) / 64;
    // resolve() clears every bit it finds set, so only a larger frame needs zeroing.
    if (bits_.size() < static_cast<std::size_t>(words_) * h_)
      bits_.assign(static_cast<std::size_t>(words_) * h_, 0);
    pool_.clear();
  }

  // Pixels x0 .. x1-1 of row y, all of whose samples are covered, coloured by colour(x, Src&)
  // (false: unchanged).
  template <typename Colour>
  void span(int y, int x0, int x1, const Colour& colour) {
    const std::uint64_t* bits = bits_.data() + static_cast<std::size_t>(y) * words_;
    std::uint8_t* row = px_ + static_cast<std::size_t>(y) * w_ * 4;
    Src s;
    for (int x = x0; x < x1; ++x) {
      if (!colour(x, s)) continue;
      if ((bits[x >> 6] >> (x & 63) & 1) == 0) {
        put(row + 4 * x, s);
      } else {
        shade(x, y, kAll, s);
      }
    }
  }

  void shade(int x, int y, unsigned mask, Src s) {
    const std::size_t i = static_cast<std::size_t>(y) * w_ + x;
    std::uint64_t& word = bits_[static_cast<std::size_t>(y) * words_ + (x >> 6)];
    const std::uint64_t bit = std::uint64_t{1} << (x & 63);
    std::uint8_t* pixel = px_ + 4 * i;
    std::uint32_t k;
    if ((word & bit) == 0) {
      if (mask == kAll) {
        put(pixel, s);
        return;
      }
      Samples fresh;
      fresh.pixel = static_cast<std::uint32_t>(i);
      for (int j = 0; j < 4; ++j) std::memcpy(fresh.rgb.data() + 3 * j, pixel, 3);
      k = static_cast<std::uint32_t>(pool_.size());
      pool_.push_back(fresh);
      std::memcpy(pixel, &k, 4);
      word |= bit;
    } else {
      if (mask == kAll && s.a == 255) {
        word &= ~bit;
        pixel[3] = 255;
        put(pixel, s);
        return;
      }
      std::memcpy(&k, pixel, 4);
    }
    std::uint8_t* samples = pool_[k].rgb.data();
    for (int j = 0; j < 4; ++j)
      if (mask & (1u << j)) put(samples + 3 * j, s);
  }

  void resolve() {
    for (std::size_t k = 0; k < pool_.size(); ++k) {
      const Samples& s = pool_[k];
      const std::uint32_t x = s.pixel % static_cast<std::uint32_t>(w_);
      const std::uint32_t y = s.pixel / static_cast<std::uint32_t>(w_);
      std::uint64_t& word = bits_[static_cast<std::size_t>(y) * words_ + (x >> 6)];
      const std::uint64_t bit = std::uint64_t{1} << (x & 63);
      std::uint8_t* d = px_ + 4 * static_cast<std::size_t>(s.pixel);
      std::uint32_t stored;
      std::memcpy(&stored, d, 4);
      // An entry left behind when its pixel was covered whole again (and perhaps split anew).
      if ((word & bit) == 0 || stored != k) continue;
      word &= ~bit;
      for (int c = 0; c < 3; ++c) {
        const int sum = s.rgb[c] + s.rgb[3 + c] + s.rgb[6 + c] + s.rgb[9 + c];
        d[c] = static_cast<std::uint8_t>((sum + 2) / 4);
      }
      d[3] = 255;
    }
  }

 private:
  struct Samples {
    std::uint32_t pixel;
    std::array<std::uint8_t, 12> rgb;
  };
  int w_ = 0, h_ = 0;
  std::uint8_t* px_ = nullptr;
  std::vector<std::uint64_t> bits_;  // a bit a pixel: split
  int words_ = 0;                    // of bits_ a row
  std::vector<Samples> pool_;
};

struct Bounds {
  int x0, y0, x1, y1;  // pixels, half-open
};

// An attribute affine in position: its value at the pixel centre, as GL interpolates it.
struct Plane {
  double f0 = 0, a = 0, b = 0, x0 = 0, y0 = 0;
  double at(int px, int py) const { return f0 + a * (px + 0.5 - x0) + b * (py + 0.5 - y0); }
};

Plane plane(const Vertex* v, float Vertex::*f) {
  const double dx1 = v[1].x - v[0].x, dy1 = v[1].y - v[0].y;
  const double dx2 = v[2].x - v[0].x, dy2 = v[2].y - v[0].y;
  const double det = dx1 * dy2 - dx2 * dy1;
  const double f0 = v[0].*f, d1 = v[1].*f - f0, d2 = v[2].*f - f0;
  Plane p;
  p.f0 = f0;
  p.x0 = v[0].x;
  p.y0 = v[0].y;
  if (det != 0) {
    p.a = (d1 * dy2 - d2 * dy1) / det;
    p.b = (d2 * dx1 - d1 * dx2) / det;
  }
  return p;
}

std::int64_t snap(float v) { return std::llround(static_cast<double>(v) * kOne); }

// The 256-texel colour texture's linear filter as llvmpipe applies it to 8-bit texels, with the
// weight rounded to 1/256: one entry for each of the 255 * 256 + 1 filter positions.
constexpr int kLutSteps = 255 * 256;

const std::vector<Rgb>& lookup_table(const ColorMap& map) {
  struct Entry {
    std::array<Rgb, 256> table;
    std::vector<Rgb> lut;
  };
  thread_local std::vector<Entry> cache;
  for (const Entry& e : cache)
    if (e.table == map.table) return e.lut;
  Entry e{map.table, std::vector<Rgb>(kLutSteps + 1)};
  for (int fixed = 0; fixed <= kLutSteps; ++fixed) {
    const int i = std::min(fixed >> 8, 254);
    const int w = fixed - i * 256;
    auto mix = [w](std::uint8_t a, std::uint8_t b) {
      return static_cast<std::uint8_t>((a * (256 - w) + b * w + 128) >> 8);
    };
    const Rgb& p = map.table[i];
    const Rgb& q = map.table[i + 1];
    e.lut[fixed] = {mix(p.r, q.r), mix(p.g, q.g), mix(p.b, q.b)};
  }
  cache.push_back(std::move(e));
  return cache.back().lut;
}

// The colour of one primitive at a pixel, set up once per triangle or rectangle.
class Shader {
 public:
  Shader(const Scene& scene, const Batch& batch) : batch_(batch) {
    if (batch.resource >= 0) {
      if (batch.kind == BatchKind::text) {
        bitmap_ = scene.bitmaps.at(batch.resource);
      } else {
        lut_ = lookup_table(*scene.color_maps.at(batch.resource)).data();
      }
    }
    scale_ = 1.0f / (batch.hi - batch.lo);
    if (batch.kind == BatchKind::field_grid) grid_ = &scene.value_grids.at(batch.grid);
  }

  void setup(const Vertex* v) {
    const Vertex& c = v[0];
    flat_ = v[1].r == c.r && v[1].g == c.g && v[1].b == c.b && v[1].a == c.a && v[2].r == c.r &&
            v[2].g == c.g && v[2].b == c.b && v[2].a == c.a;
    color_ = {c.r, c.g, c.b, c.a};
    solid_ = src(c.r, c.g, c.b, c.a);
    if (!flat_) {
      r_ = plane(v, &Vertex::r);
      g_ = plane(v, &Vertex::g);
      b_ = plane(v, &Vertex::b);
      a_ = plane(v, &Vertex::a);
    }
    if (batch_.kind != BatchKind::solid) {
      u_ = plane(v, &Vertex::u);
      v_ = plane(v, &Vertex::v);
    }
    std::copy_n(c.corners, 4, corners_.begin());
  }

  // Pixels x0 .. x1-1 of row py, all of whose samples are covered.
  void span(Frame& frame, int py, int x0, int x1) const {
    if (batch_.kind == BatchKind::solid && flat_) {
      frame.span(py, x0, x1, [this](int, Src& s) {
        s = solid_;
        return true;
      });
      return;
    }
    if (batch_.kind == BatchKind::field_grid) {
      const float gy = corners_[2] + 1.0f - std::clamp(static_cast<float>(v_.at(x0, py)), 0.f, 1.f);
      // The row's values at the nodes first; then one interpolation along x a pixel.
      const GridRow row = grid_row(gy);
      const int c0 = std::clamp(static_cast<int>(corners_[0]), 0, row.nx - 1);
      const int c1 = std::clamp(static_cast<int>(corners_[1]) + 1, c0, row.nx - 1);
      column_.resize(static_cast<std::size_t>(c1 - c0 + 2));
      for (int c = c0; c <= c1; ++c)
        column_[c - c0] = row.lower[c] + (row.upper[c] - row.lower[c]) * row.wy;
      column_[c1 - c0 + 1] = column_[c1 - c0];
      frame.span(py, x0, x1, [&](int px, Src& s) {
        const float gx = std::clamp(static_cast<float>(u_.at(px, py)), corners_[0], corners_[1]);
        const float fx = std::floor(gx);
        const int k = std::clamp(static_cast<int>(fx), c0, c1) - c0;
        s = map_color(column_[k] + (column_[k + 1] - column_[k]) * (gx - fx));
        return true;
      });
      return;
    }
    if (batch_.kind == BatchKind::text && v_.a == 0 && u_.b == 0) {
      // Upright text: one bitmap row a pixel row.
      const int w = bitmap_->width, h = bitmap_->height;
      const int ty = std::clamp(static_cast<int>(std::floor(v_.at(x0, py) * h)), 0, h - 1);
      const std::uint8_t* coverage = bitmap_->alpha.data() + static_cast<std::size_t>(ty) * w;
      int last = -1;  // coverage of the previous pixel, whose colour `memo` is
      Src memo{};
      frame.span(py, x0, x1, [&](int px, Src& s) {
        const int tx = std::clamp(static_cast<int>(std::floor(u_.at(px, py) * w)), 0, w - 1);
        if (coverage[tx] == 0) return false;
        if (coverage[tx] != last) {
          last = coverage[tx];
          memo = src(color_[0], color_[1], color_[2], color_[3] * (coverage[tx] / 255.0f));
        }
        s = memo;
        return true;
      });
      return;
    }
    frame.span(py, x0, x1, [&](int px, Src& s) { return at(px, py, s); });
  }

  // False where the pixel leaves the frame unchanged (no text coverage).
  bool at(int px, int py, Src& out) const {
    switch (batch_.kind) {
      case BatchKind::solid:
        if (flat_) {
          out = solid_;
        } else {
          out = src(static_cast<float>(r_.at(px, py)), static_cast<float>(g_.at(px, py)),
                    static_cast<float>(b_.at(px, py)), static_cast<float>(a_.at(px, py)));
        }
        return true;
      case BatchKind::field: {
        const float u = static_cast<float>(u_.at(px, py)), v = static_cast<float>(v_.at(px, py));
        const float bottom = corners_[0] + (corners_[1] - corners_[0]) * u;
        const float top = corners_[2] + (corners_[3] - corners_[2]) * u;
        out = map_color(bottom + (top - bottom) * v);
        return true;
      }
      case BatchKind::field_grid: {
        const float gx = std::clamp(static_cast<float>(u_.at(px, py)), corners_[0], corners_[1]);
        const float gy =
            corners_[2] + 1.0f - std::clamp(static_cast<float>(v_.at(px, py)), 0.f, 1.f);
        out = map_color(grid_value(gx, gy));
        return true;
      }
      case BatchKind::text: {
        const int w = bitmap_->width, h = bitmap_->height;
        const int tx = std::clamp(static_cast<int>(std::floor(u_.at(px, py) * w)), 0, w - 1);
        const int ty = std::clamp(static_cast<int>(std::floor(v_.at(px, py) * h)), 0, h - 1);
        const std::uint8_t cov = bitmap_->alpha[static_cast<std::size_t>(ty) * w + tx];
        if (cov == 0) return false;
        const float a = color_[3] * (cov / 255.0f);
        out = src(color_[0], color_[1], color_[2], a);
        return true;
      }
    }
    return false;
  }

 private:
  Src map_color(float value) const {
    // NaN (a range of zero width in float: 0 * inf) takes the low end; clamp would pass it.
    const float u = (value - batch_.lo) * scale_;
    const float t = u > 0.0f ? std::min(u, 1.0f) : 0.0f;
    const Rgb& c = lut_[static_cast<int>(t * kLutSteps + 0.5f)];
    return {c.r, c.g, c.b, 255};
  }

  // The grid texture's linear filter, texel centres at integral (gx, gy), clamped to the edge:
  // first the two rows around gy, then along x.
  struct GridRow {
    const float *lower, *upper;
    float wy;
    int nx;
    float at(float gx) const {
      const float fx = std::floor(gx), wx = gx - fx;
      const int x0 = std::clamp(static_cast<int>(fx), 0, nx - 1);
      const int x1 = std::clamp(static_cast<int>(fx) + 1, 0, nx - 1);
      const float b = lower[x0] + (lower[x1] - lower[x0]) * wx;
      const float u = upper[x0] + (upper[x1] - upper[x0]) * wx;
      return b + (u - b) * wy;
    }
  };
  GridRow grid_row(float gy) const {
    const int nx = grid_->nx, ny = grid_->ny;
    const float fy = std::floor(gy);
    const int y0 = std::clamp(static_cast<int>(fy), 0, ny - 1);
    const int y1 = std::clamp(static_cast<int>(fy) + 1, 0, ny - 1);
    const float* t = grid_->t.data();
    return {t + static_cast<std::size_t>(y0) * nx, t + static_cast<std::size_t>(y1) * nx, gy - fy,
            nx};
  }
  float grid_value(float gx, float gy) const { return grid_row(gy).at(gx); }

  const Batch& batch_;
  const TextBitmap* bitmap_ = nullptr;
  const Rgb* lut_ = nullptr;
  float scale_ = 1;
  const ValueGrid* grid_ = nullptr;
  bool flat_ = true;
  std::array<float, 4> color_{};
  Src solid_{};
  Plane r_, g_, b_, a_, u_, v_;
  std::array<float, 4> corners_{};
  mutable std::vector<float> column_;
};

bool same(const Vertex& a, const Vertex& b) { return std::memcmp(&a, &b, sizeof(Vertex)) == 0; }

// Two triangles (a, b, c), (a, c, d) covering an axis-aligned rectangle, with attributes affine
// over it (both triangles on one plane): drawn as one rectangle, whose coverage is separable.
bool is_rectangle(const Vertex* v) {
  if (!same(v[0], v[3]) || !same(v[2], v[4])) return false;
  const Vertex& a = v[0];
  const Vertex& b = v[1];
  const Vertex& c = v[2];
  const Vertex& d = v[5];
  const bool ab_horizontal = a.y == b.y && b.x == c.x && c.y == d.y && d.x == a.x;
  const bool ab_vertical = a.x == b.x && b.y == c.y && c.x == d.x && d.y == a.y;
  if (!(ab_horizontal || ab_vertical) || a.x == c.x || a.y == c.y) return false;
  // d's attributes must lie on the plane through a, b, c: d = a + c - b for affine ones.
  auto affine = [&](float Vertex::*f) {
    const float expect = a.*f + c.*f - b.*f;
    return std::abs(d.*f - expect) <= 1e-5f * (1.0f + std::abs(expect));
  };
  return affine(&Vertex::r) && affine(&Vertex::g) && affine(&Vertex::b) && affine(&Vertex::a) &&
         affine(&Vertex::u) && affine(&Vertex::v) &&
         std::equal(d.corners, d.corners + 4, a.corners);
}

// Samples of pixel p (along one axis) in [lo, hi), or in (lo, hi] with `low_open`.
template <typename Offsets>
unsigned axis_mask(std::int64_t p, std::int64_t lo, std::int64_t hi, const Offsets& offsets,
                   bool low_open) {
  unsigned m = 0;
  for (int j = 0; j < 4; ++j) {
    const std::int64_t s = p * kOne + offsets[j];
    if (low_open ? s > lo && s <= hi : s >= lo && s < hi) m |= 1u << j;
  }
  return m;
}

void draw_rectangle(Frame& frame, const Shader& shader, const Vertex* v, const Bounds& clip) {
  const std::int64_t X0 = std::min(snap(v[0].x), snap(v[2].x)),
                     X1 = std::max(snap(v[0].x), snap(v[2].x));
  const std::int64_t Y0 = std::min(snap(v[0].y), snap(v[2].y)),
                     Y1 = std::max(snap(v[0].y), snap(v[2].y));
  const int px0 = std::max<int>(clip.x0, static_cast<int>((X0 - kOne) / kOne) - 1);
  const int px1 = std::min<int>(clip.x1, static_cast<int>(X1 / kOne) + 1);
  const int py0 = std::max<int>(clip.y0, static_cast<int>((Y0 - kOne) / kOne) - 1);
  const int py1 = std::min<int>(clip.y1, static_cast<int>(Y1 / kOne) + 2);
  if (px0 >= px1 || py0 >= py1) return;
  std::vector<unsigned> xm(static_cast<std::size_t>(px1 - px0));
  int in0 = px1, in1 = px1;  // the columns all of whose samples are inside
  for (int px = px0; px < px1; ++px) {
    xm[px - px0] = axis_mask(px, X0, X1, kSx, false);
    if (xm[px - px0] == kAll) {
      if (in0 == px1) in0 = px;
      in1 = px + 1;
    }
  }
  Src s;
  auto edge = [&](int x0, int x1, int py, unsigned ym) {
    for (int px = x0; px < x1; ++px) {
      const unsigned m = xm[px - px0] & ym;
      if (m != 0 && shader.at(px, py, s)) frame.shade(px, py, m, s);
    }
  };
  for (int py = py0; py < py1; ++py) {
    const unsigned ym = axis_mask(py, Y0, Y1, kSy, true);
    if (ym == 0) continue;
    if (ym != kAll || in0 >= in1) {
      edge(px0, px1, py, ym);
      continue;
    }
    edge(px0, in0, py, ym);
    shader.span(frame, py, in0, in1);
    edge(in1, px1, py, ym);
  }
}

void draw_triangle(Frame& frame, const Shader& shader, const Vertex* v, const Bounds& clip) {
  std::int64_t X[3], Y[3];
  for (int i = 0; i < 3; ++i) X[i] = snap(v[i].x), Y[i] = snap(v[i].y);
  const std::int64_t area = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]);
  if (area == 0) return;
  if (area < 0) std::swap(X[1], X[2]), std::swap(Y[1], Y[2]);
  // Edge i from vertex i to i + 1: E = A x + B y + C >= bias inside (y down, clockwise).
  std::int64_t A[3], B[3], C[3], bias[3];
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const std::int64_t dx = X[j] - X[i], dy = Y[j] - Y[i];
    A[i] = -dy;
    B[i] = dx;
    C[i] = -A[i] * X[i] - B[i] * Y[i];
    // GL's top-left rule in its y-up window: bottom-left here.
    const bool bottom_left = (dy == 0 && dx < 0) || dy < 0;
    bias[i] = bottom_left ? 0 : 1;
  }
  const std::int64_t xmin = std::min({X[0], X[1], X[2]}), xmax = std::max({X[0], X[1], X[2]});
  const std::int64_t ymin = std::min({Y[0], Y[1], Y[2]}), ymax = std::max({Y[0], Y[1], Y[2]});
  const int px0 = std::max<int>(clip.x0, static_cast<int>(xmin / kOne) - 1);
  const int px1 = std::min<int>(clip.x1, static_cast<int>(xmax / kOne) + 2);
  const int py0 = std::max<int>(clip.y0, static_cast<int>(ymin / kOne) - 1);
  const int py1 = std::min<int>(clip.y1, static_cast<int>(ymax / kOne) + 2);
  if (px0 >= px1 || py0 >= py1) return;
  // Where edge i crosses y (pixels): x = x_at_0[i] + slope[i] * y.
  double x_at_0[3], slope[3];
  for (int i = 0; i < 3; ++i) {
    if (A[i] == 0) continue;
    const double inv = -1.0 / (static_cast<double>(A[i]) * kOne);
    x_at_0[i] = static_cast<double>(C[i]) * inv;
    slope[i] = static_cast<double>(B[i]) * kOne * inv;
  }
  Src s;
  for (int py = py0; py < py1; ++py) {
    // The pixels of this row any sample can fall in: each edge bounds x on the row's sample rows.
    double lo = px0, hi = px1;
    for (int i = 0; i < 3; ++i) {
      if (A[i] == 0) continue;
      const double top = x_at_0[i] + slope[i] * py, bottom = top + slope[i];
      const double bound = A[i] > 0 ? std::min(top, bottom) : std::max(top, bottom);
      if (A[i] > 0) {
        lo = std::max(lo, std::floor(bound) - 1);
      } else {
        hi = std::min(hi, std::ceil(bound) + 1);
      }
    }
    const int x0 = static_cast<int>(lo), x1 = static_cast<int>(hi);
    if (x0 >= x1) continue;
    // e[i][k] - bias: edge i at sample k of pixel px, stepped along the row; a sample is inside
    // when none of its three is negative.
    std::int64_t e[3][4];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 4; ++k)
        e[i][k] = A[i] * (static_cast<std::int64_t>(x0) * kOne + kSx[k]) +
                  B[i] * (static_cast<std::int64_t>(py) * kOne + kSy[k]) + C[i] - bias[i];
    const std::int64_t step[3] = {A[0] * kOne, A[1] * kOne, A[2] * kOne};
    for (int px = x0; px < x1; ++px) {
      unsigned m = 0;
      for (int k = 0; k < 4; ++k) {
        m |= static_cast<unsigned>((e[0][k] | e[1][k] | e[2][k]) >= 0) << k;
        e[0][k] += step[0];
        e[1][k] += step[1];
        e[2][k] += step[2];
      }
      if (m != 0 && shader.at(px, py, s)) frame.shade(px, py, m, s);
    }
  }
}

}  // namespace

void raster_scene(const Scene& scene, Image& image) {
  if (scene.width <= 0 || scene.height <= 0)
    throw std::invalid_argument("figure size must be positive");
  thread_local Frame frame;
  frame.begin(scene, image);
  const Bounds whole{0, 0, scene.width, scene.height};
  for (const Batch& batch : scene.batches) {
    Bounds clip = whole;
    if (batch.clip) {
      clip = {std::max(0, batch.clip->x0), std::max(0, batch.clip->y0),
              std::min(scene.width, batch.clip->x1), std::min(scene.height, batch.clip->y1)};
    }
    if (clip.x0 >= clip.x1 || clip.y0 >= clip.y1) continue;
    Shader shader(scene, batch);
    const std::vector<Vertex>& v = batch.vertices;
    std::size_t i = 0;
    while (i + 3 <= v.size()) {
      if (i + 6 <= v.size() && is_rectangle(&v[i])) {
        shader.setup(&v[i]);
        draw_rectangle(frame, shader, &v[i], clip);
        i += 6;
      } else {
        shader.setup(&v[i]);
        draw_triangle(frame, shader, &v[i], clip);
        i += 3;
      }
    }
  }
  frame.resolve();
}

Image raster_scene(const Scene& scene) {
  Image image;
  raster_scene(scene, image);
  return image;
}

}  // namespace stiffmap::output
