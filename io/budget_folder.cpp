#include "io/budget_folder.hpp"

#include <filesystem>

#include "io/budget_table.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"
#include "io/csv_reader.hpp"
#include "io/files.hpp"
#include "io/map_folder.hpp"
#include "io/summary.hpp"

namespace stiffmap::io {
namespace {

namespace fs = std::filesystem;

std::string line_text(const std::string& file, std::size_t line) {
  return file + " line " + std::to_string(line);
}

}  // namespace

BudgetManifest read_budget_manifest(const std::string& dir) {
  const std::string sp = (fs::path(dir) / "summary.json").string();
  BudgetManifest f;
  std::string text;
  try {
    text = read_file(sp);
  } catch (const std::exception& e) {
    throw ReadError(e.what());
  }
  try {
    f.summary = nlohmann::json::parse(text);
    f.configuration_toml = f.summary.at("configuration_toml").get<std::string>();
    f.grid = grid_of_json(f.summary.at("grid"), sp);
    for (const auto& k : f.summary.at("ladder")) {
      compare::Rung r;
      if (!compare::rung_of(k.get<std::string>(), r))
        throw ReadError(sp + ": ladder holds " + k.dump() + ", which is not a rung");
      f.ladder.push_back(r);
    }
    f.complete = f.summary.at("complete").get<bool>();
    const auto& c = f.summary.at("checkpoint");
    f.lines = c.at("lines").get<std::size_t>();
    f.csv_bytes = c.at("budget_csv_bytes").get<std::uint64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw ReadError(sp + " is not a summary written by `stiffmap budget` (" + e.what() +
                    "): the file was damaged or is from another program");
  }
  if (f.grid.x_mm.empty() || f.grid.y_mm.empty() || f.ladder.size() < 2)
    throw ReadError(sp + ": the grid or the ladder is empty: the file was damaged");
  if (f.lines > f.grid.y_mm.size() || (f.complete && f.lines != f.grid.y_mm.size()))
    throw ReadError(sp + ": its checkpoint of " + std::to_string(f.lines) +
                    " grid lines does not fit its grid of " + std::to_string(f.grid.y_mm.size()) +
                    ": the file was damaged");
  f.settings = stored_settings(f.configuration_toml, sp);
  return f;
}

BudgetRowsRead read_budget_rows(
    const std::string& dir, const BudgetManifest& mf, bool tolerant,
    const std::function<void(std::size_t, std::vector<compare::BudgetRecord>&)>& sink) {
  const std::size_t nx = mf.grid.x_mm.size(), ny = mf.grid.y_mm.size();
  const BudgetTable table(mf.ladder);
  const std::string bp = (fs::path(dir) / "budget.csv").string();
  CsvReader in(bp);
  std::vector<std::string> cells;
  if (!in.next(cells) || !in.terminated() || csv_header(cells) != table.header())
    throw ReadError(bp +
                    ": the header does not match the columns its summary.json's ladder gives: "
                    "the file was edited");
  BudgetRowsRead r;
  r.end_bytes = in.end();
  std::vector<compare::BudgetRecord> line(nx);
  for (std::size_t iy = 0; iy < ny; ++iy) {
    const bool durable = iy < mf.lines;
    try {
      for (std::size_t ix = 0; ix < nx; ++ix) {
        if (!in.next(cells)) {
          if (ix == 0 && !durable) return r;
          throw ReadError(bp + " ends inside or before grid line " + std::to_string(iy + 1) +
                          " where its summary.json says more was written: the file was cut");
        }
        if (!in.terminated()) throw ReadError(line_text(bp, in.line()) + " is cut");
        compare::BudgetRecord b = table.read(cells, bp, in.line());
        if (b.x_mm != mf.grid.x_mm[ix] || b.y_mm != mf.grid.y_mm[iy])
          throw ReadError(line_text(bp, in.line()) + ": the pose (" + cells[0] + ", " + cells[1] +
                          ") mm is not the grid's pose " + std::to_string(iy * nx + ix + 1) +
                          ": the file was damaged");
        line[ix] = std::move(b);
      }
    } catch (const ReadError& e) {
      if (durable || !tolerant) throw;
      r.dropped = e.what();
      return r;
    }
    if (iy + 1 == mf.lines && in.end() != mf.csv_bytes)
      throw ReadError(bp + " is not the size its summary.json's checkpoint gives after " +
                      std::to_string(iy + 1) + " grid lines: the file was edited");
    sink(iy, line);
    r.lines = iy + 1;
    r.end_bytes = in.end();
  }
  if (in.next(cells))
    throw ReadError(bp + " holds rows past the grid's " + std::to_string(ny * nx) +
                    " poses: the file was damaged");
  return r;
}

}  // namespace stiffmap::io
