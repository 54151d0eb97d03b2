#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "output/colormap.hpp"
#include "output/font.hpp"
#include "output/image.hpp"

namespace stiffmap::output {

// A display list in pixel coordinates (origin top-left, y down), independent of any GL backend.
struct Color {
  float r = 0, g = 0, b = 0, a = 1;
  static Color from(Rgb c, float alpha = 1.0f) {
    return {c.r / 255.f, c.g / 255.f, c.b / 255.f, alpha};
  }
};

struct Vertex {
  float x, y;
  float r, g, b, a;
  float u, v;        // cell-local coordinates (field) or texture coordinates (text)
  float corners[4];  // field values at the cell's corners (u,v) = (0,0) (1,0) (0,1) (1,1)
};

struct ClipRect {
  int x0, y0, x1, y1;  // pixels, half-open
};

enum class BatchKind {
  solid,  // triangles with per-vertex colour
  field,  // triangles whose colour is colour_map((bilinear value - lo) / (hi - lo))
  text,   // textured quads: colour times a coverage bitmap
  // Quads over runs of whole cells of a value grid: (u, v) are the grid column (across the run)
  // and rows down from the cells' top edge, corners = {first column, end column, row, 0}; the
  // colour is colour_map(bilinear value of the cell's four nodes), as for `field`.
  field_grid,
};

// Node values of a grid, already normalised to the colour range, row-major (row 0 at the bottom).
struct ValueGrid {
  int nx = 0, ny = 0;
  std::vector<float> t;
};

struct Batch {
  BatchKind kind = BatchKind::solid;
  std::vector<Vertex> vertices;
  int resource = -1;  // field: index into Scene::color_maps; text: index into Scene::bitmaps
  float lo = 0, hi = 1;
  std::optional<ClipRect> clip;
  int grid = -1;  // field_grid: index into Scene::value_grids
};

struct Scene {
  int width = 0, height = 0;
  Rgb background{255, 255, 255};
  std::vector<Batch> batches;
  std::vector<const TextBitmap*> bitmaps;
  std::vector<const ColorMap*> color_maps;
  std::vector<ValueGrid> value_grids;
};

enum class HAlign { left, center, right };
enum class VAlign { top, middle, baseline, bottom };

struct TextExtent {
  double width, height;
};

struct LineStyle {
  double width = 1.0;
  Color color{0, 0, 0, 1};
  std::vector<double> dash;  // on/off lengths in pixels; empty = solid
};

// Builds a Scene; consecutive primitives of one kind share a batch.
class Canvas {
 public:
  Canvas(int width, int height, Rgb background = {255, 255, 255});

  void set_clip(std::optional<ClipRect> clip);
  void triangle(Eigen::Vector2d a, Eigen::Vector2d b, Eigen::Vector2d c, Color color);
  void rect(double x0, double y0, double x1, double y1, Color color);
  void convex_polygon(const std::vector<Eigen::Vector2d>& points, Color color);
  void circle(Eigen::Vector2d center, double radius, Color color);
  void polyline(const std::vector<Eigen::Vector2d>& points, const LineStyle& style,
                bool closed = false);
  void segment(Eigen::Vector2d a, Eigen::Vector2d b, const LineStyle& style);
  // An axis-aligned crisp line of integral width: coordinates are snapped to the pixel grid.
  void hline(double x0, double x1, double y, double width, Color color);
  void vline(double x, double y0, double y1, double width, Color color);

  // A grid cell [x0,x1]×[y0,y1] (pixels) with values v00 at (x0,y0), v10 at (x1,y0), v01 at
  // (x0,y1), v11 at (x1,y1), coloured through `map` over [lo, hi]. With `polygon` (pixels, convex,
  // inside the cell) only that part of the cell is filled.
  void field_cell(double x0, double y0, double x1, double y1, const double v[4],
                  const ColorMap& map, double lo, double hi,
                  const std::vector<Eigen::Vector2d>* polygon = nullptr);

  // Adds a grid of node values (normalised to [lo, hi] of the map it is drawn with) for
  // field_run; returns its index.
  int value_grid(ValueGrid grid);
  // Cells ix0 .. ix1-1 of row iy of value grid `grid` (nodes iy at the bottom edge y1, iy+1 at the
  // top edge y0), filling [x0,x1]×[y0,y1] (pixels; columns must be evenly spaced across it),
  // coloured through `map` like field_cell: the same pixels as one field_cell per cell, with two
  // triangles for the whole run.
  void field_run(double x0, double y0, double x1, double y1, int grid, int ix0, int ix1, int iy,
                 const ColorMap& map);

  // Draws text anchored at (x, y); rotated = reads bottom-to-top (for vertical axis labels).
  // Returns the drawn box.
  ClipRect text(std::string_view s, double x, double y, int size, Color color,
                HAlign h = HAlign::left, VAlign v = VAlign::baseline, bool rotated = false,
                FontStyle style = FontStyle::regular);
  static TextExtent measure(std::string_view s, int size, FontStyle style = FontStyle::regular);

  Scene& scene() { return scene_; }
  const Scene& scene() const { return scene_; }

 private:
  Batch& batch(BatchKind kind, int resource = -1, float lo = 0, float hi = 1, int grid = -1);
  int color_map_index(const ColorMap& map);
  void push_solid(Eigen::Vector2d p, Color c);

  Scene scene_;
  std::optional<ClipRect> clip_;
};

}  // namespace stiffmap::output
