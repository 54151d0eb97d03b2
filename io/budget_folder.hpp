#pragma once
// A budget folder read back (`budget --resume`, `render`): summary.json's manifest (grid,
// ladder, configuration, the last checkpoint) and budget.csv through io/budget_table.hpp, one
// grid line at a time, every row checked as map.csv's are (io/map_folder.hpp).
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/budget.hpp"
#include "compare/grid.hpp"

namespace stiffmap::io {

struct BudgetManifest {
  compare::Settings settings;
  compare::Grid grid;
  std::vector<compare::Rung> ladder;
  std::string configuration_toml;
  nlohmann::json summary;
  bool complete = false;
  std::size_t lines = 0;        // grid lines made durable at the last checkpoint
  std::uint64_t csv_bytes = 0;  // budget.csv's size then
};

// summary.json of `dir`. Throws ReadError naming the file and the cause.
BudgetManifest read_budget_manifest(const std::string& dir);

struct BudgetRowsRead {
  std::size_t lines = 0;        // whole grid lines read and checked, from the first
  std::uint64_t end_bytes = 0;  // budget.csv's size at the end of those lines
  std::string dropped;          // a torn tail past the checkpoint (tolerant reads)
};

// Reads budget.csv in grid order, handing each whole grid line to `line`. Damage inside the
// checkpoint throws ReadError naming the file and line; with `tolerant`, reading stops at the
// first torn or unreadable row past it and `dropped` says what was left out.
BudgetRowsRead read_budget_rows(
    const std::string& dir, const BudgetManifest& manifest, bool tolerant,
    const std::function<void(std::size_t iy, std::vector<compare::BudgetRecord>&)>& line);

}  // namespace stiffmap::io
