#pragma once
// `stiffmap budget`: the error budget's ladder (compare/budget.hpp) at every pose of a grid, on
// the grid runner: budget.csv (per pose, variant and rung the deflection, the compliance and the
// frequencies in lumped-mode order; per step its change against the rung before) and
// summary.json (per step and quantity: max, mean, RMS and where, and the step's share of the
// total change from the first rung to the last), streamed in grid order with checkpoints as a
// map is (jobs/map.hpp), so that --resume continues an interrupted run; then budget.png and
// budget_maps.png (plots/budget_figures.hpp).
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
  bool figures = true;
  bool resume = false;  // continue the run whose checkpoint is in out_dir
  double checkpoint_seconds = 2;
  std::function<bool(std::size_t poses_done)> stop;
};

struct BudgetOutcome {
  bool complete = false;
  bool interrupted = false;
  std::size_t poses = 0, poses_written = 0, poses_computed = 0;
  std::string recovered;  // --resume: a torn tail past the checkpoint that was dropped
  std::vector<std::string> figures;
  double seconds = 0;
  nlohmann::json summary;
};

// Throws std::invalid_argument for a ladder of fewer than two rungs or with a rung twice, and
// for a --resume of a folder from another configuration, grid or ladder; io::ReadError for a
// damaged folder. Nothing is written before these checks pass.
BudgetOutcome run_budget(const io::Config& config, const compare::Settings& settings,
                         const BudgetOptions& options);

}  // namespace stiffmap::jobs
