#pragma once
// The JSON summaries: the parts every job's summary.json shares, and the map's statistics.
#include <array>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "compare/grid.hpp"
#include "compare/map_result.hpp"
#include "compare/stats.hpp"
#include "io/columns.hpp"

namespace stiffmap::io {

// A number, or null for NaN and ±inf (JSON has no such numbers).
nlohmann::json json_number(double v);

// Software versions and the machine.
nlohmann::json environment(int threads);

nlohmann::json grid_json(const compare::Grid& grid, const std::string& spec);
// The grid of a summary read back: nx and ny must count x_mm and y_mm, each axis at most 10^6
// finite increasing values and 10^8 poses in all; throws ReadError naming `file` and the cause
// (nlohmann's exceptions for missing keys or wrong types).
compare::Grid grid_of_json(const nlohmann::json& grid, const std::string& file);
nlohmann::json selection_json(const compare::Selection& selection);

// The statistics of summary.json, accumulated pose by pose in grid order, so that a map that
// streams its rows keeps only these accumulators: counts, errors (of every error column of
// map.csv, over the poses where it exists: exact count, mean, RMS, largest |value| and where),
// fe_discretisation (the same of the FE's estimated error columns), fe_size and fe_modes (the
// fewest and most FE modes a pose computed, and the poses where fe.modes_max cut the Sturm
// count of fe.modes = "auto").
class MapStatistics {
 public:
  MapStatistics(const compare::Selection& selection, int fe_modes, double error_length);
  void add(const compare::PoseRecord& p);
  std::size_t poses() const { return poses_; }
  std::size_t reachable() const { return reachable_; }
  nlohmann::json json() const;  // counts, errors, fe_size, fe_modes

 private:
  compare::Selection selection_;
  MapTable table_;
  std::vector<std::size_t> error_columns_;
  std::vector<int> error_variant_;  // the FE variant each error column depends on
  std::vector<compare::Accumulator> errors_;
  std::vector<std::array<double, 2>> max_at_mm_;
  std::size_t poses_ = 0, reachable_ = 0;
  std::map<std::string, std::size_t> reasons_;
  double lo_[2][2], hi_[2][2];          // [variant][dofs, elements]
  std::size_t certificate_[2][3] = {};  // [variant][certified, not certified, failed]
  int modes_lo_[2] = {0, 0}, modes_hi_[2] = {0, 0};
  std::size_t modes_capped_[2] = {};
};

// Exact medians of every column of a timings.csv (`<name>_median`, null where a column has no
// number), in a second pass over the file a few columns at a time, in bounded memory. Returns
// nullopt when stop() asks to stop between blocks of rows. Throws ReadError.
std::optional<nlohmann::json> timing_medians(const std::string& path, const TimingTable& table,
                                             std::size_t rows, const std::function<bool()>& stop,
                                             std::size_t memory_bytes = std::size_t{256} << 20);

// counts, errors, timing_us and fe_size of a map held in memory (the lines done).
nlohmann::json map_statistics(const compare::MapResult& map);

}  // namespace stiffmap::io
