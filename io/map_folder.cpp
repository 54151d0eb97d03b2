#include "io/map_folder.hpp"

#include <algorithm>
#include <filesystem>

#include "io/columns.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"
#include "io/csv_reader.hpp"
#include "io/files.hpp"
#include "io/summary.hpp"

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
  s.fe_error = j.value("fe_error", false);
  s.fe_batch = j.value("fe_batch", false);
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

std::string line_text(const std::string& file, std::size_t line) {
  return file + " line " + std::to_string(line);
}

}  // namespace

compare::Settings stored_settings(const std::string& toml, const std::string& file) {
  try {
    Config config = Config::defaults();
    config.load_string(toml, file);
    return settings(config);
  } catch (const ConfigError& e) {
    throw ReadError(file + ": its configuration_toml is not a valid configuration (" + e.what() +
                    "): the file was damaged or edited");
  }
}

MapManifest read_map_manifest(const std::string& dir_name) {
  const fs::path dir(dir_name);
  const std::string sp = (dir / "summary.json").string();
  MapManifest f;
  try {
    f.summary = nlohmann::json::parse(read(sp));
    f.configuration_toml = f.summary.at("configuration_toml").get<std::string>();
    f.grid = grid_of_json(f.summary.at("grid"), sp);
    f.selection = selection_of(f.summary.at("selection"), sp);
    f.complete = f.summary.at("complete").get<bool>();
    if (f.summary.contains("checkpoint")) {
      const auto& c = f.summary["checkpoint"];
      f.checkpoint.lines = c.at("lines").get<std::size_t>();
      f.checkpoint.map_bytes = c.at("map_csv_bytes").get<std::uint64_t>();
      f.checkpoint.timings_bytes = c.at("timings_csv_bytes").get<std::uint64_t>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw ReadError(sp + " is not a summary written by `stiffmap map` (" + e.what() +
                    "): the file was damaged or is from another program");
  }
  if (f.grid.x_mm.empty() || f.grid.y_mm.empty())
    throw ReadError(sp + ": the grid is empty: the file was damaged");
  if (f.checkpoint.lines > f.grid.y_mm.size() ||
      (f.complete && f.checkpoint.lines != f.grid.y_mm.size()))
    throw ReadError(sp + ": its checkpoint of " + std::to_string(f.checkpoint.lines) +
                    " grid lines does not fit its grid of " + std::to_string(f.grid.y_mm.size()) +
                    ": the file was damaged");
  f.settings = stored_settings(f.configuration_toml, sp);
  return f;
}

RowsRead read_map_rows(const std::string& dir_name, const MapManifest& mf, bool tolerant,
                       const LineSink& sink) {
  const fs::path dir(dir_name);
  const std::size_t nx = mf.grid.x_mm.size(), ny = mf.grid.y_mm.size();
  const MapTable table(mf.selection, compare::fe_mode_columns(mf.settings),
                       mf.settings.mech.link[5].length);
  const TimingTable ttable(mf.selection);
  const std::string mp = (dir / "map.csv").string(), tp = (dir / "timings.csv").string();
  CsvReader m(mp), t(tp);
  std::vector<std::string> mc, tc;
  if (!m.next(mc) || !m.terminated() || csv_header(mc) != table.header())
    throw ReadError(mp +
                    ": the header does not match the columns its summary.json's selection "
                    "and configuration give: the file was edited");
  if (!t.next(tc) || !t.terminated() || csv_header(tc) != ttable.header())
    throw ReadError(tp + ": the header does not match its summary.json: the file was edited");

  RowsRead r;
  r.end = {0, m.end(), t.end()};
  std::vector<compare::PoseRecord> poses(nx);
  std::vector<compare::PoseTiming> timing(nx);
  for (std::size_t iy = 0; iy < ny; ++iy) {
    const bool durable = iy < mf.checkpoint.lines;
    try {
      for (std::size_t ix = 0; ix < nx; ++ix) {
        const bool got_m = m.next(mc), got_t = t.next(tc);
        if (!got_m && !got_t && ix == 0) {
          if (durable)
            throw ReadError(mp + " ends after " + std::to_string(iy) + " grid lines where " +
                            (dir / "summary.json").string() + " says " +
                            std::to_string(mf.checkpoint.lines) +
                            " were written: the file was cut");
          return r;
        }
        if (!got_m || !got_t)
          throw ReadError((got_m ? tp : mp) + " ends inside grid line " + std::to_string(iy + 1) +
                          " (pose " + std::to_string(ix + 1) + " of " + std::to_string(nx) +
                          "): the file was cut");
        if (!m.terminated() || !t.terminated())
          throw ReadError(
              line_text(m.terminated() ? tp : mp, m.terminated() ? t.line() : m.line()) +
              " is cut: the file was damaged");
        compare::PoseRecord p = table.read(mc, mp, m.line());
        const compare::PoseTiming pt = ttable.read(tc, tp, t.line());
        if (p.x_mm != mf.grid.x_mm[ix] || p.y_mm != mf.grid.y_mm[iy])
          throw ReadError(line_text(mp, m.line()) + ": the pose (" + mc[0] + ", " + mc[1] +
                          ") mm is not the grid's pose " + std::to_string(iy * nx + ix + 1) + " (" +
                          format_double(mf.grid.x_mm[ix]) + ", " + format_double(mf.grid.y_mm[iy]) +
                          ") mm: the file was damaged");
        if (parse_double(tc[0]) != p.x_mm || parse_double(tc[1]) != p.y_mm)
          throw ReadError(line_text(tp, t.line()) + ": the pose (" + tc[0] + ", " + tc[1] +
                          ") mm is not map.csv's (" + mc[0] + ", " + mc[1] +
                          ") mm: the files were damaged");
        poses[ix] = std::move(p);
        timing[ix] = pt;
      }
    } catch (const ReadError& e) {
      if (durable || !tolerant) throw;
      r.dropped = e.what();
      return r;
    }
    if (iy + 1 == mf.checkpoint.lines &&
        (m.end() != mf.checkpoint.map_bytes || t.end() != mf.checkpoint.timings_bytes))
      throw ReadError(mp + " and " + tp +
                      " are not the sizes their summary.json's checkpoint "
                      "gives after " +
                      std::to_string(iy + 1) + " grid lines: the files were edited");
    sink(iy, poses, timing);
    r.lines = iy + 1;
    r.end = {r.lines, m.end(), t.end()};
  }
  const bool more_m = m.next(mc), more_t = t.next(tc);
  if (more_m || more_t)
    throw ReadError((more_m ? mp : tp) + " holds rows past the grid's " + std::to_string(ny * nx) +
                    " poses: the file was damaged");
  return r;
}

MapFolder read_map_folder(const std::string& dir) {
  MapManifest mf = read_map_manifest(dir);
  MapFolder f;
  compare::MapResult& map = f.map;
  map.settings = mf.settings;
  map.selection = mf.selection;
  map.grid = mf.grid;
  const std::size_t nx = map.grid.x_mm.size();
  map.poses.assign(map.grid.size(), compare::PoseRecord{});
  map.timing.assign(map.grid.size(), compare::PoseTiming{});
  map.line_done.assign(map.grid.y_mm.size(), 0);
  read_map_rows(dir, mf, false,
                [&](std::size_t iy, const std::vector<compare::PoseRecord>& p,
                    const std::vector<compare::PoseTiming>& t) {
                  std::copy(p.begin(), p.end(), map.poses.begin() + static_cast<long>(iy * nx));
                  std::copy(t.begin(), t.end(), map.timing.begin() + static_cast<long>(iy * nx));
                  map.line_done[iy] = 1;
                });
  f.configuration_toml = std::move(mf.configuration_toml);
  f.summary = std::move(mf.summary);
  return f;
}

}  // namespace stiffmap::io
