#include "compare/grid.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace stiffmap::compare {
namespace {

// Beyond these a grid is a typing mistake (10^8 FE poses run for days), and its coordinates
// alone would exhaust memory.
constexpr double kMaxPoints = 1e6;  // per axis
constexpr double kMaxPoses = 1e8;   // in all

void check_size(std::size_t nx, std::size_t ny, const std::string& option) {
  const double poses = static_cast<double>(nx) * static_cast<double>(ny);
  if (static_cast<double>(nx) > kMaxPoints || static_cast<double>(ny) > kMaxPoints ||
      poses > kMaxPoses)
    throw std::invalid_argument(option + " gives " + std::to_string(nx) + " x " +
                                std::to_string(ny) + " poses: at most 1000000 along an axis and " +
                                "100000000 in all; choose fewer points");
}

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

// Grid values must be distinct and increasing once rounded to doubles: a region too narrow for
// its magnitude (100:100.00000000000003) repeats values, and one wider than a double holds
// (-1e308:1e308) gives inf and NaN.
void check_axis(const std::vector<double>& v, const std::string& region, const char* axis) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]) || (i > 0 && !(v[i] > v[i - 1])))
      throw std::invalid_argument(
          "--region \"" + region + "\": its " + axis + " range is too narrow for " +
          std::to_string(v.size()) + " distinct grid points at this magnitude (points " +
          std::to_string(i) + " and " + std::to_string(i + 1) +
          " round to the same number); widen the range or use fewer points");
}

void check_width(double a, double b, const std::string& region, const char* axis) {
  if (!std::isfinite(b - a))
    throw std::invalid_argument("--region \"" + region + "\": the " + axis +
                                " range is wider than a double holds (" + axis + "MAX - " + axis +
                                "MIN overflows); choose a smaller region, e.g. -250:250,450:650");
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
  check_width(x0, x1, region, "X");
  check_width(y0, y1, region, "Y");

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
    check_size(nx, ny, "--grid " + grid);
    g.x_mm = linspace(x0, x1, nx);
    g.y_mm = linspace(y0, y1, ny);
    check_axis(g.x_mm, region, "x");
    check_axis(g.y_mm, region, "y");
    return g;
  }
  if (!(step_mm > 0) || !std::isfinite(step_mm))
    throw std::invalid_argument("--step " + shown(step_mm) + ": must be a positive number of mm");
  const std::size_t nx = points_for_step(x0, x1, step_mm, "x");
  const std::size_t ny = points_for_step(y0, y1, step_mm, "y");
  check_size(nx, ny, "--step " + shown(step_mm) + " mm");
  g.x_mm = linspace(x0, x1, nx);
  g.y_mm = linspace(y0, y1, ny);
  check_axis(g.x_mm, region, "x");
  check_axis(g.y_mm, region, "y");
  return g;
}

}  // namespace stiffmap::compare

namespace stiffmap::compare {

std::string grid_spec(const std::string& region, double step_mm, const std::string& grid) {
  if (!grid.empty()) return "--region " + region + " --grid " + grid;
  char step[32];
  // The shortest of the digits that read back to the same step.
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(step, sizeof step, "%.*g", digits, step_mm);
    if (std::strtod(step, nullptr) == step_mm) break;
  }
  return "--region " + region + " --step " + step + " mm";
}

}  // namespace stiffmap::compare
