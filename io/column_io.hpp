#pragma once
// Rows of a column table written and read back: the cells of a record, and a record from the
// cells, the same for every table (map.csv, timings.csv, budget.csv).
#include <cmath>
#include <string>
#include <vector>

#include "io/columns.hpp"
#include "io/csv.hpp"
#include "mechanism/reason.hpp"

namespace stiffmap::io {

// x_mm, y_mm (values), reachable (derived) and reason (text): the first columns of every table
// of poses, for any Record with x_mm, y_mm and reason.
template <class Record>
void append_pose_columns(std::vector<Column<Record>>& c) {
  for (double Record::*m : {&Record::x_mm, &Record::y_mm}) {
    Column<Record> v;
    v.name = m == &Record::x_mm ? "x_mm" : "y_mm";
    v.unit = "mm";
    v.get = [m](const Record& r) { return r.*m; };
    v.set = [m](Record& r, double x) { r.*m = x; };
    c.push_back(std::move(v));
  }
  c.push_back(computed_column<Record>("reachable", "1", ColumnKind::Derived, [](const Record& r) {
    return r.reason == mechanism::Reason::Reachable ? 1.0 : 0.0;
  }));
  Column<Record> reason;
  reason.name = "reason";
  reason.kind = ColumnKind::Text;
  reason.text = [](const Record& r) { return std::string(mechanism::to_key(r.reason)); };
  reason.set_text = [](Record& r, const std::string& t) {
    for (int k = 0; k < mechanism::kReasonCount; ++k)
      if (mechanism::to_key(static_cast<mechanism::Reason>(k)) == t) {
        r.reason = static_cast<mechanism::Reason>(k);
        return;
      }
    throw ReadError("\"" + t + "\" is not a reason key");
  };
  c.push_back(std::move(reason));
}

template <class Record>
std::string cell_text(const Column<Record>& c, const Record& r) {
  return c.text ? c.text(r) : format_double(c.get(r));
}

template <class Record>
void read_cells(const std::vector<Column<Record>>& cols, const std::vector<std::string>& cells,
                std::size_t first, Record& r, const std::string& file, std::size_t line) {
  for (std::size_t k = 0; k < cols.size(); ++k) {
    const Column<Record>& c = cols[k];
    const std::string& cell = cells[first + k];
    if (c.kind == ColumnKind::Text) {
      c.set_text(r, cell);
    } else if (c.set) {
      const double v = parse_double(cell);
      if (std::isnan(v) && !cell.empty())
        throw ReadError(file + " line " + std::to_string(line) + ", column " + c.name + ": \"" +
                        cell + "\" is not a number");
      c.set(r, v);
    }
  }
}

inline void check_cells(const std::string& file, std::size_t line, std::size_t got,
                        std::size_t want) {
  if (got != want)
    throw ReadError(file + " line " + std::to_string(line) + " has " + std::to_string(got) +
                    " cells where the header has " + std::to_string(want) +
                    ": the file was cut or edited");
}

template <class Record>
std::string row_text(const std::vector<Column<Record>>& cols, const Record& r) {
  std::string row;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    if (k) row += ',';
    row += cell_text(cols[k], r);
  }
  return row;
}

// Throws ReadError naming the file, the line and the column of the first derived cell that its
// row's values do not give.
template <class Record>
void check_derived(const std::vector<Column<Record>>& cols, const std::vector<std::string>& cells,
                   const Record& r, const std::string& file, std::size_t line) {
  for (std::size_t k = 0; k < cols.size(); ++k) {
    const auto& c = cols[k];
    if (c.kind != ColumnKind::Derived && c.kind != ColumnKind::Error) continue;
    const std::string want = cell_text(c, r);
    if (want != cells[k])
      throw ReadError(file + " line " + std::to_string(line) + ", column " + c.name +
                      ": the file says \"" + cells[k] + "\" where its other columns give \"" +
                      want + "\": the file was edited or damaged");
  }
}

}  // namespace stiffmap::io
