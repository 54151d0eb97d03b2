#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "output/colormap.hpp"
#include "output/field.hpp"
#include "output/image.hpp"
#include "output/scene.hpp"

namespace stiffmap::output {

class RenderTarget;

// Data-only description of figures: nothing here knows the robot. Coordinates are millimetres in
// the workspace frame (y up); sizes are pixels.

// A line drawn over a map or mechanism (mapped rectangle, boundary, path...).
struct Overlay {
  Polyline points_mm;
  bool closed = false;
  Rgb color{0, 0, 0};
  double width_px = 0;  // 0 = the figure's default line width
  bool dashed = false;
  std::string label;  // non-empty: listed in the panel's legend
};

struct ColorScale {
  ColorMapKind map = ColorMapKind::viridis;
  // Unset ends follow the data: [min, max] for viridis, ±max|value| for cool-warm (so zero sits
  // at the neutral centre).
  std::optional<double> min, max;
};

// Fig. 4/5 style: a scalar field as a heat map with a colour bar.
struct HeatMapPanel {
  std::string title;
  FieldGrid field;
  std::string quantity;  // colour-bar label, e.g. "deflection δx"
  std::string unit;      // e.g. "mm", "Hz", "%"
  ColorScale scale;
  std::vector<double> contour_levels;  // explicit levels; empty and auto_contours>0: nice levels
  int auto_contours = 0;
  bool draw_boundary = true;  // outline of the reachable cells
  std::vector<Overlay> overlays;
  std::string missing_label = "unreachable";  // legend of the grey (non-finite) cells
  // Axes other than the workspace's (a study's two keys): their labels, and no square mm.
  std::string x_label = "x (mm)", y_label = "y (mm)";
  bool equal_aspect = true;
};

struct Category {
  int code = 0;
  std::string label;
  Rgb color;
};

// Fig. 2 style: a categorical field (e.g. why a pose is unreachable) with a legend.
struct CategoryMapPanel {
  std::string title;
  std::vector<double> x_mm, y_mm;  // node coordinates, increasing
  std::vector<int> codes;          // row-major ny*nx; a code with no Category is drawn grey
  std::vector<Category> categories;
  std::vector<Overlay> overlays;  // e.g. the mapped rectangle, labelled
};

enum class Marker { none, circle, square, triangle, diamond };

struct LineSeries {
  std::string label;
  std::vector<double> x, y;  // points with a non-positive coordinate on a log axis are skipped
  std::optional<Rgb> color;  // unset: qualitative palette by series index
  Marker marker = Marker::circle;
  bool dashed = false;
  bool lines = true;  // false: markers only (a scatter plot)
};

struct Axis {
  std::string label;  // with its unit, e.g. "element size h (mm)"
  bool log = false;
  std::optional<double> min, max;  // unset: data range (log: whole decades)
};

// Convergence and cost charts.
struct LineChartPanel {
  std::string title;
  Axis x, y;
  std::vector<LineSeries> series;
};

// A waterfall chart: a start value, the steps that change it one after another, and the end
// value, as bars along x. The first and the last bars are the values themselves (drawn up from
// the bottom of the axis, which need not be zero: a small change on a large value stays
// visible); each step floats from the value before it to the value after, coloured by its sign
// and labelled with its relative change.
struct WaterfallPanel {
  std::string title;
  std::vector<std::string> labels;  // one per value: labels[0] the start, labels[i] step i
  std::vector<double> values;       // the value after each step; values[0] the start
  std::string end_label = "total";  // the last bar's label (the end value again)
  Axis y;                           // label with unit; unset limits follow the data
  Rgb total{90, 90, 90}, up{0, 114, 178}, down{213, 94, 0};
};

struct MechanismDrawing {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> links;  // mm
  std::vector<Eigen::Vector2d> joints;                             // mm
  std::vector<Eigen::Vector2d> ground;                             // fixed joints, mm
};

// The mechanism at a pose with a mode shape over it: `deformed` carries an FE mesh's deformed
// edges (already scaled by the caller), `deformed_pose` a lumped model's displaced links.
struct MechanismPanel {
  std::string title;
  MechanismDrawing pose;
  std::vector<Polyline> mesh_mm;      // undeformed mesh edges, drawn faint
  std::vector<Polyline> deformed_mm;  // deformed mesh edges
  std::optional<MechanismDrawing> deformed_pose;
  // The drawn region; unset: everything drawn plus a margin. Give paired panels the same box.
  std::optional<Eigen::Vector2d> view_min_mm, view_max_mm;
  std::string pose_label = "undeformed";
  std::string deformed_label = "mode shape (scaled)";
  Rgb deformed_color{213, 94, 0};
};

using Panel =
    std::variant<HeatMapPanel, CategoryMapPanel, LineChartPanel, WaterfallPanel, MechanismPanel>;

struct Figure {
  int width = 1600, height = 1200;  // pixels
  std::string title;                // empty: no figure title row
  int columns = 1;                  // panels fill rows of this many
  std::vector<Panel> panels;
  double font_scale = 1.0;  // multiplies the size-derived font sizes
};

// Where things were drawn, for callers and tests (pixels, origin top-left).
struct PanelLayout {
  ClipRect cell{}, plot{}, title{}, x_label{}, y_label{};
  ClipRect colorbar{}, colorbar_label{}, legend{};
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // data range of the plot box (log: log10)
  double color_lo = 0, color_hi = 1;                  // heat maps: value at the bar's ends
  bool log_x = false, log_y = false;
  Eigen::Vector2d to_pixel(Eigen::Vector2d data) const;  // data units (not log10) to pixels
};

struct FigureLayout {
  ClipRect title{};
  std::vector<PanelLayout> panels;
};

struct DrawnFigure {
  Scene scene;
  FigureLayout layout;
};

// Lays the figure out and records its draw calls; throws std::invalid_argument on bad data.
DrawnFigure draw_figure(const Figure& figure);
Image render_figure(const Figure& figure, RenderTarget& target);
Image render_figure(const Figure& figure);  // this thread's OSMesa target

// Who turns a figure's scene into pixels: the CPU rasteriser (raster.hpp) or GL on this thread's
// OSMesa target. The same pixels up to anti-aliasing rounding (docs/rendering.md).
enum class Renderer { cpu, gl };
// cpu, or gl when the environment sets STIFFMAP_RENDERER=gl.
Renderer default_renderer();
Image render_figure(const Figure& figure, Renderer renderer);
// Renders and writes a PNG atomically (temporary name, then rename).
void save_figure(const Figure& figure, const std::filesystem::path& path,
                 Renderer renderer = default_renderer());

// The colour scale's resolved ends for `field` (see ColorScale).
std::pair<double, double> resolve_range(const ColorScale& scale, const FieldGrid& field);

}  // namespace stiffmap::output
