#pragma once
// The columns of map.csv and timings.csv, and CSV text in and out.
#include <string>
#include <vector>

#include "compare/evaluate.hpp"

namespace stiffmap::io {

struct TableLayout {
  compare::Selection selection;
  int fe_modes = 6;
  double error_length = 0.16;  // m: rotations enter the deflection-error norm as L5 * dtheta
};

// map.csv: results only, so that the file is identical whatever the thread count or an
// interruption; per-pose costs go to timings.csv.
std::vector<std::string> result_columns(const TableLayout& layout);
std::vector<std::string> timing_columns(const TableLayout& layout);
std::string result_row(const TableLayout& layout, const compare::PoseResult& p);
std::string timing_row(const TableLayout& layout, const compare::PoseResult& p, double ik_seconds);

std::string csv_header(const std::vector<std::string>& columns);

// Shortest text that reads back to the same double; "" for NaN.
std::string format_double(double v);

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const;  // -1 when absent
  // The cell as a number; NaN when empty or not a number.
  double number(std::size_t row, int column) const;
};
CsvTable parse_csv(const std::string& text);

}  // namespace stiffmap::io
