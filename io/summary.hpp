#pragma once
// The JSON summaries: the parts every job's summary.json shares, and the map's statistics.
#include <nlohmann/json.hpp>

#include "compare/grid.hpp"
#include "compare/map_result.hpp"

namespace stiffmap::io {

// A number, or null for NaN and ±inf (JSON has no such numbers).
nlohmann::json json_number(double v);

// Software versions and the machine.
nlohmann::json environment(int threads);

nlohmann::json grid_json(const compare::Grid& grid, const std::string& spec);
nlohmann::json selection_json(const compare::Selection& selection);

// counts, errors (statistics of every error column of map.csv over the poses where it exists),
// timing_us (medians of every timings.csv column) and fe_size, from the poses of the lines done.
nlohmann::json map_statistics(const compare::MapResult& map);

}  // namespace stiffmap::io
