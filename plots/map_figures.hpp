#pragma once
// The figure set of a map, drawn from its typed records: `stiffmap map` calls this when it
// finishes, `stiffmap render DIR` again on the records it reads back, with other sizes or ranges.
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "compare/map_result.hpp"
#include "plots/map_fields.hpp"

namespace stiffmap::plots {

struct FigureOptions {
  int width = 1600, height = 1200;    // pixels
  bool cool_warm_magnitudes = false;  // colour map for magnitudes: viridis unless asked
  std::optional<std::pair<double, double>> deflection_range_um;  // colour range, µm
  std::optional<std::pair<double, double>> frequency_range_hz;   // colour range, Hz
  std::optional<double> error_range_percent;                     // ± this, %
  bool modes = true;  // modes.png needs one FE evaluation at the centre pose
  // Asked before each figure: true stops drawing (the figures written so far are returned).
  std::function<bool()> stop;
  int threads = 1;  // figures drawn at once (each figure by one thread)
};

// Writes into dir every figure the map's data allows, removes the other files of the set (an
// earlier map's), and returns the files written.
std::vector<std::string> write_map_figures(const std::string& dir, const MapFields& fields,
                                           const FigureOptions& options);
std::vector<std::string> write_map_figures(const std::string& dir, const compare::MapResult& map,
                                           const FigureOptions& options);

// The file names write_map_figures may write (to remove stale ones).
std::vector<std::string> map_figure_files();

}  // namespace stiffmap::plots
