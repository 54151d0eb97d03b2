#pragma once
// The error budget's figures, from its typed records (jobs/budget.hpp):
//   budget.png       a waterfall per quantity (f1, f2, f3, δy, C_θθ, with the passive chain)
//                    from the first rung to the last, at the centre pose (top row) and at the
//                    pose where that quantity changes most from first rung to last (bottom row);
//   budget_maps.png  per step a map of its change of f1, one colour scale for every panel, and
//                    the total change.
#include <functional>
#include <string>
#include <vector>

#include "compare/budget.hpp"
#include "compare/grid.hpp"

namespace stiffmap::plots {

struct BudgetFigureOptions {
  int width = 2000, height = 1200;  // pixels
  std::function<bool()> stop;       // asked before each figure: true stops drawing
};

// Writes the figures into dir and returns the files written. `records` in grid order, whole.
std::vector<std::string> write_budget_figures(const std::string& dir, const compare::Grid& grid,
                                              const std::vector<compare::Rung>& ladder,
                                              const std::vector<compare::BudgetRecord>& records,
                                              const BudgetFigureOptions& options);

std::vector<std::string> budget_figure_files();

}  // namespace stiffmap::plots
