#include "output/colormap.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace stiffmap::output {
namespace {

std::uint8_t to_byte(double v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

ColorMap make_viridis() {
  static constexpr double kData[256][3] = {
#include "output/viridis_table.inc"
  };
  ColorMap map{"viridis", {}};
  for (int i = 0; i < 256; ++i) {
    map.table[i] = {to_byte(kData[i][0]), to_byte(kData[i][1]), to_byte(kData[i][2])};
  }
  return map;
}

// Moreland, "Diverging Color Maps for Scientific Visualization" (ISVC 2009): interpolation in the
// polar Msh form of CIELAB between blue (59, 76, 192) and red (180, 4, 38) through an unsaturated
// white-grey midpoint.
struct Msh {
  double m, s, h;
};

constexpr double kWhite[3] = {0.95047, 1.0, 1.08883};

double srgb_to_linear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double linear_to_srgb(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}
double lab_f(double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; }
double lab_f_inv(double t) { return t > 0.20689 ? t * t * t : (t - 16.0 / 116.0) / 7.787; }

Msh rgb_to_msh(double r8, double g8, double b8) {
  const double r = srgb_to_linear(r8 / 255.0), g = srgb_to_linear(g8 / 255.0),
               b = srgb_to_linear(b8 / 255.0);
  const double x = 0.4124 * r + 0.3576 * g + 0.1805 * b;
  const double y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
  const double z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
  const double fx = lab_f(x / kWhite[0]), fy = lab_f(y / kWhite[1]), fz = lab_f(z / kWhite[2]);
  const double l = 116.0 * fy - 16.0, a = 500.0 * (fx - fy), bb = 200.0 * (fy - fz);
  const double m = std::sqrt(l * l + a * a + bb * bb);
  return {m, std::acos(l / m), std::atan2(bb, a)};
}

Rgb msh_to_rgb(const Msh& c) {
  const double l = c.m * std::cos(c.s), a = c.m * std::sin(c.s) * std::cos(c.h),
               bb = c.m * std::sin(c.s) * std::sin(c.h);
  const double fy = (l + 16.0) / 116.0, fx = fy + a / 500.0, fz = fy - bb / 200.0;
  const double x = kWhite[0] * lab_f_inv(fx), y = kWhite[1] * lab_f_inv(fy),
               z = kWhite[2] * lab_f_inv(fz);
  const double r = 3.2406 * x - 1.5372 * y - 0.4986 * z;
  const double g = -0.9689 * x + 1.8758 * y + 0.0415 * z;
  const double b = 0.0557 * x - 0.2040 * y + 1.0570 * z;
  return {to_byte(linear_to_srgb(r)), to_byte(linear_to_srgb(g)), to_byte(linear_to_srgb(b))};
}

double adjust_hue(const Msh& saturated, double m_unsat) {
  if (saturated.m >= m_unsat) return saturated.h;
  const double spin = saturated.s * std::sqrt(m_unsat * m_unsat - saturated.m * saturated.m) /
                      (saturated.m * std::sin(saturated.s));
  return saturated.h > -std::numbers::pi / 3.0 ? saturated.h + spin : saturated.h - spin;
}

Msh interpolate(Msh c1, Msh c2, double t) {
  if (c1.s > 0.05 && c2.s > 0.05 && std::abs(c1.h - c2.h) > std::numbers::pi / 3.0) {
    const double mid = std::max({c1.m, c2.m, 88.0});
    if (t < 0.5) {
      c2 = {mid, 0.0, 0.0};
      t *= 2.0;
    } else {
      c1 = {mid, 0.0, 0.0};
      t = 2.0 * t - 1.0;
    }
  }
  if (c1.s < 0.05 && c2.s > 0.05) {
    c1.h = adjust_hue(c2, c1.m);
  } else if (c2.s < 0.05 && c1.s > 0.05) {
    c2.h = adjust_hue(c1, c2.m);
  }
  return {(1 - t) * c1.m + t * c2.m, (1 - t) * c1.s + t * c2.s, (1 - t) * c1.h + t * c2.h};
}

ColorMap make_cool_warm() {
  const Msh cool = rgb_to_msh(59, 76, 192), warm = rgb_to_msh(180, 4, 38);
  ColorMap map{"cool-warm", {}};
  for (int i = 0; i < 256; ++i) map.table[i] = msh_to_rgb(interpolate(cool, warm, i / 255.0));
  return map;
}

}  // namespace

Rgb ColorMap::at(double t) const {
  const double u = std::clamp(t, 0.0, 1.0) * 255.0;
  const int i = std::min(static_cast<int>(u), 254);
  const double f = u - i;
  auto mix = [f](std::uint8_t a, std::uint8_t b) {
    return static_cast<std::uint8_t>(std::lround((1 - f) * a + f * b));
  };
  return {mix(table[i].r, table[i + 1].r), mix(table[i].g, table[i + 1].g),
          mix(table[i].b, table[i + 1].b)};
}

const ColorMap& viridis() {
  static const ColorMap map = make_viridis();
  return map;
}

const ColorMap& cool_warm() {
  static const ColorMap map = make_cool_warm();
  return map;
}

const ColorMap& color_map(ColorMapKind kind) {
  return kind == ColorMapKind::viridis ? viridis() : cool_warm();
}

std::optional<ColorMapKind> color_map_from_name(std::string_view name) {
  if (name == "viridis") return ColorMapKind::viridis;
  if (name == "cool-warm" || name == "coolwarm") return ColorMapKind::cool_warm;
  return std::nullopt;
}

Rgb qualitative_color(int index) {
  static constexpr Rgb kPalette[8] = {{0, 114, 178},   {213, 94, 0},  {0, 158, 115},
                                      {204, 121, 167}, {230, 159, 0}, {86, 180, 233},
                                      {240, 228, 66},  {0, 0, 0}};
  return kPalette[((index % 8) + 8) % 8];
}

}  // namespace stiffmap::output
