#pragma once
// CSV text in and out: numbers in the shortest form that reads back to the same double.
#include <string>
#include <vector>

namespace stiffmap::io {

// Shortest text that reads back to the same double; "" for NaN, "inf"/"-inf".
std::string format_double(double v);
// The inverse of format_double: NaN for "", and for text that is not a whole number.
double parse_double(const std::string& text);

std::string csv_header(const std::vector<std::string>& columns);

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> lines;             // 1-based line number of each row, for messages
  bool ends_with_newline = true;              // false: the last line was cut
  int column(const std::string& name) const;  // -1 when absent
  double number(std::size_t row, int column) const;  // parse_double of the cell; NaN if absent
};
CsvTable parse_csv(const std::string& text);

}  // namespace stiffmap::io
