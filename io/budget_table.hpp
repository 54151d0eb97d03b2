#pragma once
// budget.csv's one description, as io/columns.hpp is map.csv's: per pose its place and reason,
// per variant and rung the deflection, the compliance entries, the frequencies in lumped-mode
// order and (FE rungs) the certificate, then per step the changes delta_{step}_{v}_{q}_rel, and a
// note of the rungs that failed. Writing a row and reading one back (--resume) walk this table.
#include <string>
#include <vector>

#include "compare/budget.hpp"
#include "io/columns.hpp"

namespace stiffmap::io {

class BudgetTable {
 public:
  explicit BudgetTable(std::vector<compare::Rung> ladder);

  const std::vector<Column<compare::BudgetRecord>>& columns() const { return columns_; }
  std::string header() const;
  std::string row(const compare::BudgetRecord& b) const;
  // The record of a row: values set, derived cells (reachable, the deltas) checked against the
  // file's. Throws ReadError naming the file, the line and the column.
  compare::BudgetRecord read(const std::vector<std::string>& cells, const std::string& file,
                             std::size_t line) const;

 private:
  std::vector<compare::Rung> ladder_;
  std::vector<Column<compare::BudgetRecord>> columns_;
};

}  // namespace stiffmap::io
