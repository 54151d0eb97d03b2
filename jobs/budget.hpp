#pragma once
// `stiffmap budget`: the error budget's ladder (compare/budget.hpp) at every pose of a grid, on
// the grid runner: budget.csv (per pose, variant and rung the deflection, the compliance and the
// frequencies in lumped-mode order; per step its change against the rung before) and
// summary.json (per step and quantity: max, mean, RMS and where, and the step's share of the
// total change from the first rung to the last).
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/budget.hpp"
#include "compare/grid.hpp"
#include "io/config.hpp"

namespace stiffmap::jobs {

struct BudgetOptions {
  compare::Grid grid;
  std::string grid_spec;
  std::vector<compare::Rung> ladder = compare::default_ladder();
  int threads = 0;
  std::string out_dir = "results/budget";
  bool progress = true;
  std::function<bool(std::size_t poses_done)> stop;
};

struct BudgetOutcome {
  bool complete = false;
  bool interrupted = false;
  std::size_t poses = 0, poses_written = 0;
  double seconds = 0;
  nlohmann::json summary;
};

// Throws std::invalid_argument for a ladder of fewer than two rungs or with a rung twice.
BudgetOutcome run_budget(const io::Config& config, const compare::Settings& settings,
                         const BudgetOptions& options);

// The quantities each step's change is reported for: f1, f2[, f3], dy[, ctt].
std::vector<std::string> budget_quantities(mechanism::Variant v);

}  // namespace stiffmap::jobs
