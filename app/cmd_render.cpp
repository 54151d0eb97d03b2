#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "app/commands.hpp"
#include "io/map_folder.hpp"
#include "jobs/map.hpp"
#include "plots/map_figures.hpp"

namespace stiffmap::app {
namespace {

constexpr int kMinFigureWidth = 500, kMinFigureHeight = 400, kMaxFigurePixels = 10000;

std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

double number(const std::string& s, const std::string& option) {
  double v = 0;
  auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size())
    throw std::invalid_argument(option + ": \"" + s + "\" is not a number");
  return v;
}

// Figures colour in single precision: a range of zero width or no finite scale there (0:1e-50,
// 1e-40:1e-39) would give every pixel NaN.
constexpr double kMaxRangeMagnitude = 1e30, kMinRangeWidth = 1e-30, kMinRelativeWidth = 1e-6;

void check_resolvable(double a, double b, const std::string& what) {
  const double magnitude = std::max(std::abs(a), std::abs(b));
  if (magnitude > kMaxRangeMagnitude)
    throw std::invalid_argument(what + ": beyond " + shown(kMaxRangeMagnitude) +
                                " in magnitude, which figures (colouring in float) cannot draw");
  if (b - a < kMinRangeWidth || b - a < kMinRelativeWidth * magnitude)
    throw std::invalid_argument(
        what +
        ": the range is too narrow for its magnitude; figures colour in float (7 digits), "
        "so MAX - MIN must be at least " +
        shown(kMinRangeWidth) + " and at least " + shown(kMinRelativeWidth) +
        " of the larger of |MIN| and |MAX|");
}

std::pair<double, double> range(const std::string& s, const std::string& option) {
  const auto c = s.find(':');
  if (c == std::string::npos) throw std::invalid_argument(option + " " + s + ": expected MIN:MAX");
  const double a = number(s.substr(0, c), option), b = number(s.substr(c + 1), option);
  if (!std::isfinite(a) || !std::isfinite(b))
    throw std::invalid_argument(option + " " + s + ": MIN and MAX must be finite numbers");
  if (!(a < b)) throw std::invalid_argument(option + " " + s + ": MIN must be below MAX");
  if (!std::isfinite(b - a))
    throw std::invalid_argument(option + " " + s + ": MAX - MIN must be a finite number");
  check_resolvable(a, b, option + " " + s);
  return {a, b};
}

}  // namespace

int run_render(const RenderArgs& a) {
  plots::FigureOptions o;
  try {
    // Below the minimum the figures' panels, axes and legends do not fit; above the maximum
    // a figure's buffers would take gigabytes.
    // A figure's buffers take about this many bytes a pixel: llvmpipe's 4x multisampled colour
    // and depth (32), the image read back, its copy and the PNG rows (12).
    constexpr double kBytesPerPixel = 44;
    auto size = [&](const char* option, int v, int least) {
      if (v < least || v > kMaxFigurePixels)
        throw std::invalid_argument(
            std::string(option) + " " + std::to_string(v) + ": the figures need at least " +
            std::to_string(least) + " pixels (at most " + std::to_string(kMaxFigurePixels) +
            ", where a figure takes about " +
            shown(kBytesPerPixel * kMaxFigurePixels * kMaxFigurePixels) + " bytes; a " +
            std::to_string(a.width) + " x " + std::to_string(a.height) +
            " figure would need about " +
            shown(kBytesPerPixel * static_cast<double>(a.width) * static_cast<double>(a.height)) +
            " bytes)");
    };
    size("--width", a.width, kMinFigureWidth);
    size("--height", a.height, kMinFigureHeight);
    o.width = a.width;
    o.height = a.height;
    if (a.colormap == "cool-warm")
      o.cool_warm_magnitudes = true;
    else if (a.colormap != "viridis")
      throw std::invalid_argument("--colormap " + a.colormap + ": one of viridis, cool-warm");
    if (!a.deflection_range.empty())
      o.deflection_range_um = range(a.deflection_range, "--deflection-range");
    if (!a.frequency_range.empty())
      o.frequency_range_hz = range(a.frequency_range, "--frequency-range");
    if (!std::isfinite(a.error_range) || a.error_range < 0 || a.error_range > 1e6)
      throw std::invalid_argument("--error-range " + shown(a.error_range) +
                                  ": a half-width in percent between 0 (from the data) and 1e6");
    if (a.error_range > 0) {
      check_resolvable(-a.error_range, a.error_range, "--error-range " + shown(a.error_range));
      o.error_range_percent = a.error_range;
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap render: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  std::optional<plots::MapFields> fields;
  try {
    const io::MapManifest m = io::read_map_manifest(a.dir);
    const std::size_t nx = m.grid.x_mm.size();
    jobs::MapOptions drawn;
    drawn.grid = m.grid;
    drawn.grid_spec = m.summary.at("grid").value("spec", "");
    drawn.selection = m.selection;
    jobs::check_map_memory(drawn);
    fields.emplace(m.settings, m.selection, m.grid);
    const io::RowsRead r =
        io::read_map_rows(a.dir, m, false,
                          [&](std::size_t iy, const std::vector<compare::PoseRecord>& p,
                              const std::vector<compare::PoseTiming>&) {
                            for (std::size_t ix = 0; ix < nx; ++ix)
                              fields->add(iy * nx + ix, p[ix]);
                          });
    if (!m.complete || r.lines != m.grid.y_mm.size()) {
      std::cerr << "stiffmap render: error: " << a.dir << "/map.csv holds " << r.lines << " of "
                << m.grid.y_mm.size()
                << " grid lines: finish it with `stiffmap map --resume` first\n";
      return kExitBadInput;
    }
  } catch (const std::exception& e) {
    std::cerr << "stiffmap render: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  const auto written = plots::write_map_figures(a.dir, *fields, o);
  for (const auto& f : written) std::cout << f << "\n";
  return kExitOk;
}

}  // namespace stiffmap::app
