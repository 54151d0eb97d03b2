#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

namespace stiffmap::output {

// A scalar field sampled at the nodes of a rectilinear grid over the workspace.
struct FieldGrid {
  std::vector<double> x_mm, y_mm;  // node coordinates, strictly increasing
  std::vector<double> values;      // row-major: values[iy * nx + ix]; NaN = unreachable

  std::size_t nx() const { return x_mm.size(); }
  std::size_t ny() const { return y_mm.size(); }
  double at(std::size_t ix, std::size_t iy) const { return values[iy * x_mm.size() + ix]; }
  // Throws std::invalid_argument unless sizes agree, there are >= 2 nodes per axis and the
  // coordinates increase.
  void validate(const std::string& what = "field") const;
};

using Polyline = std::vector<Eigen::Vector2d>;

// Iso-lines of `field` at `level` by marching squares over cells whose four corners are finite,
// chained into polylines (closed loops repeat their first point). Saddles are resolved by the
// cell-centre average.
std::vector<Polyline> contour_lines(const FieldGrid& field, double level);

// NaN nodes with a finite node among their 8 neighbours get the mean of the linear extrapolations
// 2 v(n1) - v(n2) along the directions where neighbour n1 and the next node n2 are finite (the mean
// of the finite neighbours if no direction has both); the rest stay NaN. Gives boundary cells
// values to draw their reachable part with, so colours and contours continue to the boundary
// (exactly for a linear field).
FieldGrid extend_to_boundary(const FieldGrid& field);

// The reachable part of cell (ix, iy) (corners (ix, iy) to (ix+1, iy+1)), in mm, as 0, 1 or 2
// convex counter-clockwise polygons: marching squares on the finite/NaN indicator, cut at the edge
// midpoints; two opposite reachable corners give two triangles (as contour_lines' saddle rule).
std::vector<Polyline> reachable_part(const FieldGrid& field, std::size_t ix, std::size_t iy);

// Iso-lines that continue into boundary cells: contour_lines of extend_to_boundary(field), clipped
// to the reachable parts of the cells.
std::vector<Polyline> contour_lines_to_boundary(const FieldGrid& field, double level);

// Tick positions: multiples of 1, 2 or 5 × 10^k inside [lo, hi], about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);
double nice_step(double lo, double hi, int target = 5);

// A tick label with as many decimals as `step` needs; negative numbers use U+2212 (−).
std::string format_number(double value, double step);

}  // namespace stiffmap::output
