#include "jobs/map.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <stdexcept>

#include "io/columns.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "io/map_folder.hpp"
#include "io/summary.hpp"
#include "jobs/runner.hpp"
#include "plots/map_figures.hpp"

namespace stiffmap::jobs {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using compare::MapResult;
using compare::PoseRecord;

// The poses of an earlier run in `dir`, read back through the column tables, with their lines
// marked done. Throws std::invalid_argument (another run's folder) or io::ReadError.
void resume_from(const fs::path& dir, const std::string& config_toml, const MapOptions& o,
                 MapResult& map) {
  if (!fs::exists(dir / "summary.json"))
    throw std::invalid_argument("--resume: " + (dir / "summary.json").string() +
                                " does not exist; run without --resume first");
  io::MapFolder f = io::read_map_folder(dir.string());
  if (f.configuration_toml != config_toml)
    throw std::invalid_argument("--resume: " + o.out_dir +
                                " holds results of another configuration; use the same "
                                "--config/--set, or another --out");
  if (f.summary.value("grid", nlohmann::json{}) != io::grid_json(o.grid, o.grid_spec) ||
      f.summary.value("selection", nlohmann::json{}) != io::selection_json(o.selection))
    throw std::invalid_argument("--resume: " + o.out_dir +
                                " holds results of another grid or model selection; use the "
                                "same --region/--step/--grid/--model/--variant, or another --out");
  map.poses = std::move(f.map.poses);
  map.timing = std::move(f.map.timing);
  map.line_done = std::move(f.map.line_done);
}

struct Worker {
  compare::Evaluator evaluator;
};

}  // namespace

MapOutcome run_map(const io::Config& config, const compare::Settings& settings,
                   const MapOptions& o) {
  const auto t_start = Clock::now();
  const std::size_t nx = o.grid.x_mm.size(), ny = o.grid.y_mm.size();
  if (o.figures && (nx < 2 || ny < 2))
    throw std::invalid_argument("a grid of " + std::to_string(nx) + " x " + std::to_string(ny) +
                                " poses has no area to draw maps on: give at least 2 points "
                                "along x and y, or add --no-figures to map a line or a point");
  const fs::path dir(o.out_dir);
  const std::string config_toml = config.to_toml();

  MapOutcome out;
  MapResult& map = out.map;
  map.settings = settings;
  map.selection = o.selection;
  map.grid = o.grid;
  map.poses.assign(o.grid.size(), PoseRecord{});
  map.timing.assign(o.grid.size(), compare::PoseTiming{});
  map.line_done.assign(ny, 0);
  const io::MapTable table(o.selection, settings.fe.modes, map.error_length());
  const io::TimingTable ttable(o.selection);
  if (o.resume) resume_from(dir, config_toml, o, map);
  const int threads = threads_for(o.threads);
  io::make_output_dir(o.out_dir);

  RunOptions ro;
  ro.threads = threads;
  ro.progress = o.progress;
  ro.what = "stiffmap map";
  ro.stop = o.stop;
  const RunStats stats = run_units<Worker>(
      ny, nx, map.line_done, ro, [&] { return Worker{compare::Evaluator(settings, o.selection)}; },
      [&](Worker& w, std::size_t iy, StepContext& step) {
        bool previous_reachable = false;
        for (std::size_t ix = 0; ix < nx; ++ix) {
          if (!step.proceed()) return false;
          const std::size_t k = iy * nx + ix;
          // Warm starts follow the grid line from its first pose, whatever the thread: the
          // results do not depend on the thread count or on where a run was interrupted.
          map.poses[k] = w.evaluator.record(o.grid.x_mm[ix], o.grid.y_mm[iy], previous_reachable);
          map.timing[k] = compare::timing_of(map.poses[k]);
          previous_reachable = map.poses[k].reason == mechanism::Reason::Reachable;
          if (k == map.centre() && o.selection.fe && o.selection.passive)
            map.centre_shape = w.evaluator.fe_shape(compare::Variant::Passive);
          step.stepped();
        }
        return true;
      });

  std::string csv = table.header() + "\n", tcsv = ttable.header() + "\n";
  std::size_t lines_written = 0;
  for (std::size_t iy = 0; iy < ny; ++iy) {
    if (!map.line_done[iy]) continue;
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const std::size_t k = iy * nx + ix;
      csv += table.row(map.poses[k]) + "\n";
      tcsv += ttable.row(map.poses[k].x_mm, map.poses[k].y_mm, map.timing[k]) + "\n";
    }
    ++lines_written;
  }
  out.poses = o.grid.size();
  out.poses_written = lines_written * nx;
  out.poses_computed = stats.steps;
  out.complete = lines_written == ny;
  out.interrupted = stats.interrupted;
  out.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();

  nlohmann::json summary = io::map_statistics(map);
  summary["complete"] = out.complete;
  summary["grid"] = io::grid_json(o.grid, o.grid_spec);
  summary["selection"] = io::selection_json(o.selection);
  summary["configuration_toml"] = config_toml;
  summary["environment"] = io::environment(threads);
  summary["run"] = {{"seconds", out.seconds},
                    {"poses_computed", out.poses_computed},
                    {"poses_written", out.poses_written}};
  summary["units"] = {
      {"errors",
       "relative: (lumped - fe) / |fe|; deflection components over the FE deflection "
       "size |(dx, dy, L5 dtheta)|"},
      {"timing_us", "microseconds per pose and variant, steady clock around the work alone"}};

  io::write_file_atomically((dir / "map.csv").string(), csv);
  io::write_file_atomically((dir / "timings.csv").string(), tcsv);
  io::write_file_atomically((dir / "summary.json").string(), summary.dump(2) + "\n");
  if (out.complete && o.figures) {
    out.figures = plots::write_map_figures(dir.string(), map, plots::FigureOptions{});
  } else {
    // Figures of an earlier run would not match these files.
    for (const auto& f : plots::map_figure_files()) fs::remove(dir / f);
  }
  out.summary = std::move(summary);
  return out;
}

}  // namespace stiffmap::jobs
