#pragma once
#include <string>
#include <vector>

namespace stiffmap::compare {

// A rectangular grid of poses, in millimetres as the user gives it; both ends included.
struct Grid {
  std::vector<double> x_mm;
  std::vector<double> y_mm;
  std::size_t size() const { return x_mm.size() * y_mm.size(); }
  // Pose k runs x fastest: k = iy * nx + ix.
  double x(std::size_t k) const { return x_mm[k % x_mm.size()]; }
  double y(std::size_t k) const { return y_mm[k / x_mm.size()]; }
};

// region "XMIN:XMAX,YMIN:YMAX" (mm); grid "NXxNY" overrides step_mm when not empty.
// Throws std::invalid_argument with a message naming the option and the fix.
Grid make_grid(const std::string& region, double step_mm, const std::string& grid);
// The options that made the grid, as summary.json records them ("--region … --step 25 mm").
std::string grid_spec(const std::string& region, double step_mm, const std::string& grid);

}  // namespace stiffmap::compare
