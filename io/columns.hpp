#pragma once
// The one description of map.csv and timings.csv: each column a name (its unit in the name, as
// the configuration keys), the unit, and how to get it from a pose record — and, for stored
// values, how to put it back. Writing a row and reading one back both walk this table, so a
// column exists in one place and no caller builds a column name.
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "compare/map_result.hpp"

namespace stiffmap::io {

// A file that does not hold what its header promises: the message names the file, the line and
// the column.
struct ReadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class ColumnKind {
  Value,     // stored in the record: written and read back
  Derived,   // computed from the values: written, recomputed and checked on read
  Error,     // a Derived lumped-vs-FE error, which summary.json summarizes
  Timing,    // a Value that summary.json reports the median of
  Size,      // a Value that summary.json reports the range of
  Estimate,  // a Value, the FE's own estimated error, that summary.json summarizes
  Text,      // reason, note
};

template <class Record>
struct Column {
  std::string name;
  std::string unit;  // SI unit, "1" for ratios, indices and counts, "" for text
  ColumnKind kind = ColumnKind::Value;
  std::function<double(const Record&)> get;
  std::function<void(Record&, double)> set;  // Value columns
  std::function<std::string(const Record&)> text;
  std::function<void(Record&, const std::string&)> set_text;
};

// A column read off a record (written, not read back: no setter).
template <class Record>
Column<Record> computed_column(std::string name, std::string unit, ColumnKind kind,
                               std::function<double(const Record&)> get) {
  Column<Record> c;
  c.name = std::move(name);
  c.unit = std::move(unit);
  c.kind = kind;
  c.get = std::move(get);
  return c;
}

// map.csv: results only, so that the file is identical whatever the thread count or an
// interruption; per-pose costs go to timings.csv.
class MapTable {
 public:
  MapTable(const compare::Selection& selection, int fe_modes, double error_length);

  const std::vector<Column<compare::PoseRecord>>& columns() const { return columns_; }
  std::vector<std::string> names() const;
  std::string header() const;
  std::string row(const compare::PoseRecord& p) const;
  // The record of a row of `file` at `line`: values set, derived columns checked against the
  // file's cells. Throws ReadError.
  compare::PoseRecord read(const std::vector<std::string>& cells, const std::string& file,
                           std::size_t line) const;

 private:
  compare::Selection selection_;
  std::vector<Column<compare::PoseRecord>> columns_;
};

class TimingTable {
 public:
  explicit TimingTable(const compare::Selection& selection);

  const std::vector<Column<compare::PoseTiming>>& columns() const { return columns_; }
  std::string header() const;
  std::string row(double x_mm, double y_mm, const compare::PoseTiming& t) const;
  compare::PoseTiming read(const std::vector<std::string>& cells, const std::string& file,
                           std::size_t line) const;

 private:
  std::vector<Column<compare::PoseTiming>> columns_;  // after x_mm, y_mm
};

}  // namespace stiffmap::io
