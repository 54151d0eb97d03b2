#pragma once
// The figure set of a map folder, drawn from the map.csv and summary.json in it: `stiffmap map`
// calls this when it finishes, `stiffmap render DIR` calls it again with other sizes or ranges.
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace stiffmap::plots {

struct FigureOptions {
  int width = 1600, height = 1200;    // pixels
  bool cool_warm_magnitudes = false;  // colour map for magnitudes: viridis unless asked
  std::optional<std::pair<double, double>> deflection_range_um;  // colour range, µm
  std::optional<std::pair<double, double>> frequency_range_hz;   // colour range, Hz
  std::optional<double> error_range_percent;                     // ± this, %
  bool modes = true;  // modes.png needs one FE evaluation at the centre pose
};

// Writes every figure the folder's data allows and returns the files written. Throws
// std::runtime_error when map.csv or summary.json is missing or unreadable.
std::vector<std::string> write_map_figures(const std::string& dir, const FigureOptions& options);

}  // namespace stiffmap::plots
