#include "io/map_folder.hpp"

#include <algorithm>
#include <filesystem>

#include "io/columns.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"

namespace stiffmap::io {
namespace {

namespace fs = std::filesystem;

compare::Selection selection_of(const nlohmann::json& j, const std::string& file) {
  compare::Selection s;
  s.lumped = s.fe = s.passive = s.no_passive = false;
  for (const auto& m : j.at("models")) {
    if (m == "lumped")
      s.lumped = true;
    else if (m == "fe")
      s.fe = true;
    else
      throw ReadError(file + ": selection.models holds " + m.dump());
  }
  for (const auto& v : j.at("variants")) {
    if (v == "passive")
      s.passive = true;
    else if (v == "no_passive")
      s.no_passive = true;
    else
      throw ReadError(file + ": selection.variants holds " + v.dump());
  }
  return s;
}

std::string read(const fs::path& p) {
  try {
    return read_file(p.string());
  } catch (const std::exception& e) {
    throw ReadError(e.what());
  }
}

}  // namespace

MapFolder read_map_folder(const std::string& dir_name) {
  const fs::path dir(dir_name);
  const std::string sp = (dir / "summary.json").string();
  MapFolder f;
  compare::MapResult& map = f.map;
  try {
    f.summary = nlohmann::json::parse(read(sp));
    f.configuration_toml = f.summary.at("configuration_toml").get<std::string>();
    map.grid.x_mm = f.summary.at("grid").at("x_mm").get<std::vector<double>>();
    map.grid.y_mm = f.summary.at("grid").at("y_mm").get<std::vector<double>>();
    map.selection = selection_of(f.summary.at("selection"), sp);
  } catch (const nlohmann::json::exception& e) {
    throw ReadError(sp + " is not a summary written by `stiffmap map` (" + e.what() +
                    "): the file was damaged or is from another program");
  }
  if (map.grid.x_mm.empty() || map.grid.y_mm.empty())
    throw ReadError(sp + ": the grid is empty: the file was damaged");
  Config config = Config::defaults();
  config.load_string(f.configuration_toml, sp);
  map.settings = settings(config);

  const std::size_t nx = map.grid.x_mm.size(), ny = map.grid.y_mm.size();
  map.poses.assign(map.grid.size(), compare::PoseRecord{});
  map.timing.assign(map.grid.size(), compare::PoseTiming{});
  map.line_done.assign(ny, 0);
  const MapTable table(map.selection, map.settings.fe.modes, map.error_length());
  const TimingTable ttable(map.selection);
  const std::string mp = (dir / "map.csv").string(), tp = (dir / "timings.csv").string();
  const CsvTable m = parse_csv(read(mp));
  const CsvTable t = parse_csv(read(tp));
  if (csv_header(m.columns) != table.header())
    throw ReadError(mp +
                    ": the header does not match the columns its summary.json's selection "
                    "and configuration give: the file was edited");
  if (csv_header(t.columns) != ttable.header())
    throw ReadError(tp + ": the header does not match its summary.json: the file was edited");
  if (!m.ends_with_newline || !t.ends_with_newline)
    throw ReadError("the last line of " + (m.ends_with_newline ? tp : mp) +
                    " is cut: the file was damaged");
  if (m.rows.size() != t.rows.size() || m.rows.size() % nx)
    throw ReadError(mp + " and " + tp + " hold " + std::to_string(m.rows.size()) + " and " +
                    std::to_string(t.rows.size()) +
                    " rows, not the same whole number of grid lines of " + std::to_string(nx) +
                    " poses: the files were damaged");
  for (std::size_t r = 0; r < m.rows.size(); r += nx) {
    const double y = m.number(r, 1);
    const auto it = std::find(map.grid.y_mm.begin(), map.grid.y_mm.end(), y);
    if (it == map.grid.y_mm.end())
      throw ReadError(mp + " line " + std::to_string(m.lines[r]) + ": y_mm = \"" + m.rows[r].at(1) +
                      "\" is not a line of the grid: the file was damaged");
    const std::size_t iy = static_cast<std::size_t>(it - map.grid.y_mm.begin());
    if (map.line_done[iy])
      throw ReadError(mp + " line " + std::to_string(m.lines[r]) + ": the grid line y_mm = " +
                      m.rows[r][1] + " appears twice: the file was damaged");
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const std::size_t row = r + ix, k = iy * nx + ix;
      compare::PoseRecord p = table.read(m.rows[row], mp, m.lines[row]);
      compare::PoseTiming pt = ttable.read(t.rows[row], tp, t.lines[row]);
      if (p.x_mm != map.grid.x_mm[ix] || p.y_mm != y || t.number(row, 0) != p.x_mm ||
          t.number(row, 1) != p.y_mm)
        throw ReadError(mp + " line " + std::to_string(m.lines[row]) + ": the pose (" +
                        m.rows[row][0] + ", " + m.rows[row][1] +
                        ") mm is not the grid's next one, or " + tp +
                        " disagrees: the files were damaged");
      map.poses[k] = std::move(p);
      map.timing[k] = pt;
    }
    map.line_done[iy] = 1;
  }
  return f;
}

}  // namespace stiffmap::io
