#include "compare/grid.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace stiffmap::compare {
namespace {

// Per axis: beyond this a grid is a typing mistake (a 10^6 x 10^6 map would run for weeks).
constexpr double kMaxPoints = 1e6;

std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

double parse_number(const std::string& s, const std::string& what) {
  double v = 0;
  auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size() || !std::isfinite(v))
    throw std::invalid_argument(what + ": \"" + s + "\" is not a finite number");
  return v;
}

std::vector<double> linspace(double a, double b, std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = n == 1 ? a : a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1);
  return v;
}

std::size_t points_for_step(double a, double b, double step, const std::string& axis) {
  const double span = (b - a) / step;
  if (!(span <= kMaxPoints))
    throw std::invalid_argument("--step " + shown(step) + " mm gives more than " +
                                std::to_string(static_cast<long>(kMaxPoints)) + " points along " +
                                axis + ": choose a larger step");
  const double n = std::round(span);
  if (std::abs(span - n) > 1e-9 * std::max(1.0, span))
    throw std::invalid_argument("--step " + shown(step) + " mm does not divide the " + axis +
                                " range of " + std::to_string(b - a) +
                                " mm: choose a step that does, or use --grid NXxNY");
  return static_cast<std::size_t>(n) + 1;
}

}  // namespace

Grid make_grid(const std::string& region, double step_mm, const std::string& grid) {
  const auto comma = region.find(',');
  const auto c1 = region.find(':');
  const auto c2 = region.find(':', comma == std::string::npos ? 0 : comma);
  if (comma == std::string::npos || c1 == std::string::npos || c1 > comma ||
      c2 == std::string::npos)
    throw std::invalid_argument("--region \"" + region +
                                "\": expected XMIN:XMAX,YMIN:YMAX in mm, e.g. -250:250,450:650");
  const double x0 = parse_number(region.substr(0, c1), "--region XMIN");
  const double x1 = parse_number(region.substr(c1 + 1, comma - c1 - 1), "--region XMAX");
  const double y0 = parse_number(region.substr(comma + 1, c2 - comma - 1), "--region YMIN");
  const double y1 = parse_number(region.substr(c2 + 1), "--region YMAX");
  if (!(x0 <= x1) || !(y0 <= y1))
    throw std::invalid_argument("--region \"" + region +
                                "\": each minimum must not exceed its maximum");

  Grid g;
  if (!grid.empty()) {
    const auto x = grid.find_first_of("xX");
    std::size_t nx = 0, ny = 0;
    auto ok = [&](const std::string& s, std::size_t& n) {
      auto res = std::from_chars(s.data(), s.data() + s.size(), n);
      return !s.empty() && res.ec == std::errc() && res.ptr == s.data() + s.size() && n >= 1;
    };
    if (x == std::string::npos || !ok(grid.substr(0, x), nx) || !ok(grid.substr(x + 1), ny))
      throw std::invalid_argument("--grid \"" + grid + "\": expected NXxNY, e.g. 101x41");
    if ((nx == 1) != (x0 == x1) || (ny == 1) != (y0 == y1))
      throw std::invalid_argument("--grid \"" + grid +
                                  "\": one point along an axis needs a zero-width region there");
    g.x_mm = linspace(x0, x1, nx);
    g.y_mm = linspace(y0, y1, ny);
    return g;
  }
  if (!(step_mm > 0) || !std::isfinite(step_mm))
    throw std::invalid_argument("--step " + std::to_string(step_mm) +
                                ": must be a positive number of mm");
  g.x_mm = linspace(x0, x1, points_for_step(x0, x1, step_mm, "x"));
  g.y_mm = linspace(y0, y1, points_for_step(y0, y1, step_mm, "y"));
  return g;
}

}  // namespace stiffmap::compare
