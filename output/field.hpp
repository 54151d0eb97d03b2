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

// Tick positions: multiples of 1, 2 or 5 × 10^k inside [lo, hi], about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);
double nice_step(double lo, double hi, int target = 5);

// A tick label with as many decimals as `step` needs; negative numbers use U+2212 (−).
std::string format_number(double value, double step);

}  // namespace stiffmap::output
