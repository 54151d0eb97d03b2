#pragma once
// A map folder read back: summary.json for the grid, the selection and the configuration, and
// map.csv and timings.csv through the column tables into typed records. `render` and
// `map --resume` read folders here, and nowhere else.
#include <nlohmann/json.hpp>
#include <string>

#include "compare/map_result.hpp"

namespace stiffmap::io {

struct MapFolder {
  compare::MapResult map;  // the lines found in map.csv marked done
  std::string configuration_toml;
  nlohmann::json summary;
};

// Throws ReadError naming the file (and line and column) when a file is missing, unreadable,
// damaged or edited: a row cut, out of grid order, a grid line twice, a derived column that
// its values do not give.
MapFolder read_map_folder(const std::string& dir);

}  // namespace stiffmap::io
