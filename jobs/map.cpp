#include "jobs/map.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <stdexcept>

#include "compare/parts.hpp"
#include "io/append_file.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "io/map_folder.hpp"
#include "io/record_bytes.hpp"
#include "io/summary.hpp"
#include "jobs/ordered_lines.hpp"
#include "jobs/progress.hpp"
#include "jobs/runner.hpp"
#include "plots/map_figures.hpp"

namespace stiffmap::jobs {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using compare::PoseRecord;
using compare::PoseTiming;

struct Worker {
  compare::Evaluator evaluator;
};

// A grid line computed, waiting for the lines before it to be written.
struct Line {
  std::vector<PoseRecord> poses;
  std::vector<PoseTiming> timing;
  std::string csv, timing_csv;
  std::optional<compare::Evaluator::FeShape> centre_shape;
};

template <class T>
std::size_t heap_bytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

std::size_t record_bytes(const PoseRecord& p) {
  std::size_t b = sizeof(PoseRecord);
  for (const auto& model : p.r)
    for (const compare::VariantResult& v : model)
      b += v.error.capacity() + heap_bytes(v.frequencies_hz) +
           static_cast<std::size_t>(v.platform_modes.size() + v.member_energy.size()) *
               sizeof(double) +
           heap_bytes(v.matched_to_lumped) + heap_bytes(v.mac) + heap_bytes(v.platform_share) +
           heap_bytes(v.mode_part) + heap_bytes(v.mode_part_share) +
           heap_bytes(v.frequency_disc_rel);
  return b;
}

// The memory a finished line holds, about.
std::size_t line_bytes(const Line& l) {
  std::size_t b = sizeof(Line) + l.csv.capacity() + l.timing_csv.capacity() + heap_bytes(l.timing);
  for (const PoseRecord& p : l.poses) b += record_bytes(p);
  if (l.centre_shape)
    b += heap_bytes(l.centre_shape->nodes) + heap_bytes(l.centre_shape->elements) +
         static_cast<std::size_t>(l.centre_shape->modes.size()) * sizeof(double);
  return b;
}

// The earlier run's manifest in `dir`, checked against this run's options. Throws
// std::invalid_argument (another run's folder) or io::ReadError.
io::MapManifest resume_manifest(const fs::path& dir, const std::string& config_toml,
                                const MapOptions& o) {
  if (!fs::exists(dir / "summary.json"))
    throw std::invalid_argument("--resume: " + (dir / "summary.json").string() +
                                " does not exist; run without --resume first");
  io::MapManifest m = io::read_map_manifest(dir.string());
  if (m.configuration_toml != config_toml)
    throw std::invalid_argument("--resume: " + o.out_dir +
                                " holds results of another configuration; use the same "
                                "--config/--set, or another --out");
  if (m.summary.value("grid", nlohmann::json{}) != io::grid_json(o.grid, o.grid_spec) ||
      m.summary.value("selection", nlohmann::json{}) != io::selection_json(o.selection))
    throw std::invalid_argument("--resume: " + o.out_dir +
                                " holds results of another grid or model selection; use the "
                                "same --region/--step/--grid/--model/--variant/--no-fe-error/"
                                "--no-fe-batch, or another --out");
  return m;
}

// A computed line's map.csv and timings.csv rows.
void format_rows(Line& l, const io::MapTable& table, const io::TimingTable& ttable) {
  for (std::size_t ix = 0; ix < l.poses.size(); ++ix) {
    l.csv += table.row(l.poses[ix]);
    l.csv += '\n';
    l.timing_csv += ttable.row(l.poses[ix].x_mm, l.poses[ix].y_mm, l.timing[ix]);
    l.timing_csv += '\n';
  }
}

// A line as another rank sends it: its map.csv and timings.csv rows, to be appended as they are,
// and its records, whole and exact, for rank 0's statistics and figures. (The centre pose's FE
// shape stays there: modes.png solves that pose again, as `render` does.)
std::string encode_line(const Line& l) {
  io::ByteWriter w;
  w.text(l.csv);
  w.text(l.timing_csv);
  w.u64(l.poses.size());
  for (const auto& p : l.poses) io::write_record(w, p);
  return std::move(w.bytes());
}

Line decode_line(const std::string& bytes, std::size_t iy, std::size_t nx) {
  io::ByteReader r(bytes);
  Line l;
  l.csv = r.text();
  l.timing_csv = r.text();
  const std::uint64_t n = r.u64();
  if (n != nx)
    throw std::runtime_error("grid line " + std::to_string(iy) + " came with " + std::to_string(n) +
                             " poses, not " + std::to_string(nx));
  for (std::size_t ix = 0; ix < nx; ++ix) {
    l.poses.push_back(io::read_record(r));
    l.timing.push_back(compare::timing_of(l.poses.back()));
  }
  return l;
}

// Another rank's part of a map: the lines rank 0 hands it, computed and sent back; no file.
MapOutcome run_map_elsewhere(const compare::Settings& settings, const MapOptions& o, int threads,
                             const io::MapTable& table, const io::TimingTable& ttable) {
  std::string failures;
  if (!o.ranks->start("", failures))
    throw std::invalid_argument("another rank refused the input; rank 0 says why");
  const std::size_t nx = o.grid.x_mm.size(), ny = o.grid.y_mm.size();
  std::vector<char> done(ny, 0);
  RunOptions ro;
  ro.threads = threads;
  ro.progress = false;
  ro.what = "stiffmap map";
  ro.take = [&] { return o.ranks->take(); };
  MapOutcome out;
  out.poses = o.grid.size();
  try {
    const RunStats run = run_units<Worker>(
        ny, nx, done, ro, [&] { return Worker{compare::Evaluator(settings, o.selection)}; },
        [&](Worker& w, std::size_t iy, StepContext& step) {
          Line l;
          if (!compute_line(
                  w.evaluator, o.grid, iy, l.poses, [&] { return step.proceed(); },
                  [&](std::size_t) { step.stepped(); }))
            return false;
          for (const auto& p : l.poses) l.timing.push_back(compare::timing_of(p));
          format_rows(l, table, ttable);
          o.ranks->send(iy, encode_line(l));
          return true;
        });
    out.poses_computed = run.steps;
    out.interrupted = run.interrupted;
  } catch (const std::exception& e) {
    o.ranks->finish(e.what());
    throw;
  }
  o.ranks->finish("");
  return out;
}

}  // namespace

bool compute_line(compare::Evaluator& evaluator, const compare::Grid& grid, std::size_t iy,
                  std::vector<PoseRecord>& poses, const std::function<bool()>& proceed,
                  const std::function<void(std::size_t ix)>& after) {
  const std::size_t nx = grid.x_mm.size();
  poses.resize(nx);
  if (evaluator.batched()) {
    // Blocks of kBatch poses from the line's first: every pose is solved cold, so its numbers
    // depend neither on the thread nor on the other poses of its block.
    constexpr std::size_t B = compare::Evaluator::kBatch;
    for (std::size_t i0 = 0; i0 < nx; i0 += B) {
      if (proceed && !proceed()) return false;
      const std::size_t count = std::min(B, nx - i0);
      evaluator.record_batch(&grid.x_mm[i0], grid.y_mm[iy], static_cast<int>(count), &poses[i0]);
      for (std::size_t ix = i0; ix < i0 + count; ++ix) {
        if (ix > 0) {
          compare::track_lowest_mode(poses[ix - 1], poses[ix]);
          compare::drop_mode_shapes(poses[ix - 1]);
        }
        if (after) after(ix);
      }
    }
    if (nx > 0) compare::drop_mode_shapes(poses[nx - 1]);
    return true;
  }
  bool previous_reachable = false;
  for (std::size_t ix = 0; ix < nx; ++ix) {
    if (proceed && !proceed()) return false;
    // Warm starts follow the grid line from its first pose, whatever the thread: the results do
    // not depend on the thread count or on where a run was interrupted.
    poses[ix] = evaluator.record(grid.x_mm[ix], grid.y_mm[iy], previous_reachable);
    if (ix > 0) {
      compare::track_lowest_mode(poses[ix - 1], poses[ix]);
      compare::drop_mode_shapes(poses[ix - 1]);
    }
    previous_reachable = poses[ix].reason == mechanism::Reason::Reachable;
    if (after) after(ix);
  }
  if (nx > 0) compare::drop_mode_shapes(poses[nx - 1]);
  return true;
}

compare::MapResult compute_map(const compare::Settings& settings,
                               const compare::Selection& selection, const compare::Grid& grid,
                               int threads, std::function<bool(std::size_t poses_done)> stop) {
  const std::size_t nx = grid.x_mm.size(), ny = grid.y_mm.size();
  compare::MapResult map;
  map.settings = settings;
  map.selection = selection;
  map.grid = grid;
  map.poses.assign(grid.size(), PoseRecord{});
  map.timing.assign(grid.size(), PoseTiming{});
  map.line_done.assign(ny, 0);
  RunOptions ro;
  ro.threads = threads_for(threads);
  ro.progress = false;
  ro.what = "stiffmap map";
  ro.stop = std::move(stop);
  run_units<Worker>(
      ny, nx, map.line_done, ro, [&] { return Worker{compare::Evaluator(settings, selection)}; },
      [&](Worker& w, std::size_t iy, StepContext& step) {
        std::vector<PoseRecord> poses;
        if (!compute_line(
                w.evaluator, grid, iy, poses, [&] { return step.proceed(); },
                [&](std::size_t) { step.stepped(); }))
          return false;
        // Each line's poses are its own: no other thread writes them.
        for (std::size_t ix = 0; ix < nx; ++ix) {
          map.timing[iy * nx + ix] = compare::timing_of(poses[ix]);
          map.poses[iy * nx + ix] = std::move(poses[ix]);
        }
        return true;
      });
  return map;
}

// A pose record's heap beyond its size (frequencies, pairings, shares), about.
constexpr std::uint64_t kRecordHeapBytes = 1024;

MapMemory map_memory(const MapOptions& o) {
  const std::uint64_t nx = o.grid.x_mm.size(), poses = o.grid.size();
  const std::uint64_t pose = sizeof(PoseRecord) + sizeof(PoseTiming) + kRecordHeapBytes;
  MapMemory m;
  if (o.figures) m.fields = plots::MapFields::bytes_for(o.selection, poses);
  if (o.keep_records) m.records = poses * pose;
  m.lines = kMaxHeldLineBytes + 2 * nx * pose;
  m.medians = std::min<std::uint64_t>(std::uint64_t{256} << 20, poses * 8 * 16);
  return m;
}

void check_map_memory(const MapOptions& o) {
  const MapMemory m = map_memory(o);
  if (m.total() <= kMaxMapBytes) return;
  const auto mb = [](std::uint64_t b) { return std::to_string((b + (1 << 20) - 1) >> 20) + " MB"; };
  throw std::invalid_argument(
      "the grid (" + o.grid_spec + ", " + std::to_string(o.grid.x_mm.size()) + " x " +
      std::to_string(o.grid.y_mm.size()) + " poses) would need about " + std::to_string(m.total()) +
      " bytes of memory (" + mb(m.total()) + ": figure fields " + mb(m.fields) + ", kept records " +
      mb(m.records) + ", grid lines being written " + mb(m.lines) + ", timing medians " +
      mb(m.medians) + "), above the limit of " + mb(kMaxMapBytes) +
      "; choose fewer points, fewer models or variants, or --no-figures");
}

MapOutcome run_map(const io::Config& config, const compare::Settings& settings,
                   const MapOptions& o) {
  const auto t_start = Clock::now();
  const std::size_t nx = o.grid.x_mm.size(), ny = o.grid.y_mm.size();
  if (o.figures && (nx < 2 || ny < 2))
    throw std::invalid_argument("a grid of " + std::to_string(nx) + " x " + std::to_string(ny) +
                                " poses has no area to draw maps on: give at least 2 points "
                                "along x and y, or add --no-figures to map a line or a point");
  const int threads = threads_for(o.threads);
  check_map_memory(o);
  const fs::path dir(o.out_dir);
  const fs::path map_path = dir / "map.csv", timing_path = dir / "timings.csv",
                 summary_path = dir / "summary.json";
  const std::string config_toml = config.to_toml();
  InterruptGuard guard;  // SIGINT/SIGTERM stop the final phase too, between its steps

  MapOutcome out;
  compare::MapResult& map = out.map;
  map.settings = settings;
  map.selection = o.selection;
  map.grid = o.grid;
  if (o.keep_records) {
    map.poses.assign(o.grid.size(), PoseRecord{});
    map.timing.assign(o.grid.size(), PoseTiming{});
  }
  map.line_done.assign(ny, 0);
  const io::MapTable table(o.selection, compare::fe_mode_columns(settings), map.error_length());
  const io::TimingTable ttable(o.selection);
  Ranks* const ranks = o.ranks && o.ranks->size() > 1 ? o.ranks : nullptr;
  if (ranks && !ranks->root()) return run_map_elsewhere(settings, o, threads, table, ttable);
  io::MapStatistics stats(o.selection, compare::fe_mode_columns(settings), map.error_length());
  std::optional<plots::MapFields> fields;
  if (o.figures) fields.emplace(settings, o.selection, o.grid);

  std::size_t next_line = 0;  // lines before it are in the files (and in the statistics)
  const auto absorb = [&](std::size_t iy, std::vector<PoseRecord>& poses,
                          const std::vector<PoseTiming>& timing) {
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const std::size_t k = iy * nx + ix;
      stats.add(poses[ix]);
      if (fields) fields->add(k, poses[ix]);
      if (o.keep_records) {
        map.poses[k] = std::move(poses[ix]);
        map.timing[k] = timing[ix];
      }
    }
    map.line_done[iy] = 1;
    next_line = iy + 1;
  };

  // Every check that can fail runs before the folder is touched: a resumed folder is read and
  // verified whole first.
  io::Checkpoint keep;
  if (o.resume) {
    const io::MapManifest m = resume_manifest(dir, config_toml, o);
    const io::RowsRead r = io::read_map_rows(
        dir.string(), m, true,
        [&](std::size_t iy, const std::vector<PoseRecord>& p, const std::vector<PoseTiming>& t) {
          std::vector<PoseRecord> poses = p;
          absorb(iy, poses, t);
        });
    keep = r.end;
    out.recovered = r.dropped;
  }
  io::check_regular_or_absent(map_path.string());
  io::check_regular_or_absent(timing_path.string());
  if (ranks) {
    std::string failures;
    if (!ranks->start("", failures)) throw std::invalid_argument(failures);
  }
  io::make_output_dir(o.out_dir);

  const auto manifest = [&](bool complete, std::uint64_t map_bytes, std::uint64_t timing_bytes) {
    nlohmann::json s;
    s["complete"] = complete;
    s["grid"] = io::grid_json(o.grid, o.grid_spec);
    s["selection"] = io::selection_json(o.selection);
    s["configuration_toml"] = config_toml;
    s["checkpoint"] = {
        {"lines", next_line}, {"map_csv_bytes", map_bytes}, {"timings_csv_bytes", timing_bytes}};
    return s;
  };
  // An earlier run's figures and summary would not match the files from here on.
  for (const auto& f : plots::map_figure_files()) fs::remove(dir / f);
  if (!o.resume) fs::remove(summary_path);
  io::AppendFile map_file(map_path.string(), !o.resume, keep.map_bytes);
  io::AppendFile timing_file(timing_path.string(), !o.resume, keep.timings_bytes);
  if (!o.resume) {
    map_file.append(table.header() + "\n");
    timing_file.append(ttable.header() + "\n");
  }
  auto last_checkpoint = Clock::now();
  const auto checkpoint = [&] {
    map_file.sync();
    timing_file.sync();
    io::write_file_atomically(summary_path.string(),
                              manifest(false, map_file.size(), timing_file.size()).dump(2) + "\n");
    last_checkpoint = Clock::now();
  };
  checkpoint();

  const std::size_t all_threads =
      static_cast<std::size_t>(threads) * static_cast<std::size_t>(ranks ? ranks->size() : 1);
  // A line's bytes before it is computed: the largest a pose has taken so far, at first the
  // record and two rows of the width of the headers.
  std::atomic<std::size_t> pose_bytes{sizeof(PoseRecord) + sizeof(PoseTiming) +
                                      2 * (table.header().size() + ttable.header().size())};
  OrderedLines<Line> lines(
      next_line, 2 * all_threads + 2, kMaxHeldLineBytes,
      [&](const Line& l) {
        const std::size_t b = line_bytes(l);
        std::size_t per = b / std::max<std::size_t>(1, nx), seen = pose_bytes.load();
        while (per > seen && !pose_bytes.compare_exchange_weak(seen, per)) {
        }
        return b;
      },
      [&](std::size_t iy, Line& l) {
        map_file.append(l.csv);
        timing_file.append(l.timing_csv);
        if (l.centre_shape) {
          if (fields) fields->centre_shape = l.centre_shape;
          map.centre_shape = std::move(l.centre_shape);
        }
        absorb(iy, l.poses, l.timing);
        if (std::chrono::duration<double>(Clock::now() - last_checkpoint).count() >=
            o.checkpoint_seconds)
          checkpoint();
      });

  RunOptions ro;
  ro.threads = threads;
  ro.progress = o.progress;
  ro.what = "stiffmap map";
  ro.stop = o.stop;
  std::function<void(std::size_t)> progress_elsewhere;
  std::string failures_elsewhere;
  std::size_t poses_elsewhere = 0, bytes_elsewhere = 0;
  double receive_seconds = 0;  // rank 0's service thread: decoding, statistics, appending
  if (ranks) {
    std::vector<std::size_t> todo;
    for (std::size_t iy = 0; iy < ny; ++iy)
      if (!map.line_done[iy]) todo.push_back(iy);
    ranks->serve(
        todo,
        [&](std::size_t iy, std::string&& bytes) {
          if (iy >= ny)
            throw std::runtime_error("another rank sent grid line " + std::to_string(iy) + " of " +
                                     std::to_string(ny));
          const auto t0 = Clock::now();
          bytes_elsewhere += bytes.size();
          lines.put_now(iy, decode_line(bytes, iy, nx));
          receive_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
          poses_elsewhere += nx;
          if (progress_elsewhere) progress_elsewhere(nx);
        },
        [&] { return InterruptGuard::requested() || (o.stop && o.stop(0)); });
    ro.take = [&] { return ranks->take(); };
    ro.progress_elsewhere = [&](std::function<void(std::size_t)> add) {
      progress_elsewhere = std::move(add);
    };
    ro.drain = [&] {
      failures_elsewhere = ranks->finish("");
      progress_elsewhere = nullptr;
    };
    const auto stop = ro.stop;
    ro.stop = [ranks, stop](std::size_t n) { return ranks->failed() || (stop && stop(n)); };
  }
  const RunStats run = run_units<Worker>(
      ny, nx, map.line_done, ro, [&] { return Worker{compare::Evaluator(settings, o.selection)}; },
      [&](Worker& w, std::size_t iy, StepContext& step) {
        if (!lines.begin(iy, nx * pose_bytes.load(), step)) return false;
        Line l;
        l.timing.resize(nx);
        const bool whole = compute_line(
            w.evaluator, o.grid, iy, l.poses, [&] { return step.proceed(); },
            [&](std::size_t ix) {
              l.timing[ix] = compare::timing_of(l.poses[ix]);
              if (iy * nx + ix == map.centre() && o.selection.fe && o.selection.passive)
                l.centre_shape = w.evaluator.fe_shape(
                    compare::Variant::Passive, static_cast<int>(ix % compare::Evaluator::kBatch));
              step.stepped();
            });
        if (!whole) {
          lines.abandon(iy);
          return false;
        }
        format_rows(l, table, ttable);
        return lines.put(iy, std::move(l), step);
      });
  // Lines finished past one an interrupt cut are not written: the files hold whole lines from
  // the first, which is what --resume continues from.
  lines.drop_pending();
  if (!failures_elsewhere.empty()) {
    checkpoint();
    throw std::runtime_error(failures_elsewhere);
  }
  std::fill(map.line_done.begin() + static_cast<long>(next_line), map.line_done.end(), 0);
  checkpoint();

  out.poses = o.grid.size();
  out.poses_written = next_line * nx;
  out.poses_computed = run.steps + poses_elsewhere;
  out.complete = next_line == ny;
  out.interrupted = run.interrupted;
  nlohmann::json summary = manifest(out.complete, map_file.size(), timing_file.size());
  summary.update(stats.json());
  summary["environment"] = io::environment(threads);
  summary["units"] = {
      {"errors",
       "relative: (lumped - fe) / |fe|; deflection components over the FE deflection "
       "size |(dx, dy, L5 dtheta)|"},
      {"timing_us", "microseconds per pose and variant, steady clock around the work alone"}};
  if (out.complete) {
    // Exact medians from a second pass over timings.csv; a stop here leaves the manifest, and a
    // --resume finishes the summary without computing a pose.
    const auto medians = io::timing_medians(timing_path.string(), ttable, o.grid.size(),
                                            [] { return InterruptGuard::requested(); });
    if (!medians) {
      out.complete = false;
      out.interrupted = true;
    } else {
      summary["timing_us"] = *medians;
    }
  }
  summary["complete"] = out.complete;
  out.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  summary["run"] = {{"seconds", out.seconds},
                    {"poses_computed", out.poses_computed},
                    {"poses_written", out.poses_written}};
  if (ranks)
    summary["run"]["ranks"] = {{"size", ranks->size()},
                               {"poses_from_other_ranks", poses_elsewhere},
                               {"bytes_from_other_ranks", bytes_elsewhere},
                               {"rank0_receive_seconds", receive_seconds}};
  io::write_file_atomically(summary_path.string(), summary.dump(2) + "\n");
  if (out.complete && fields) {
    plots::FigureOptions fo;
    fo.stop = [] { return InterruptGuard::requested(); };
    fo.threads = threads_for(o.threads);
    out.figures = plots::write_map_figures(dir.string(), *fields, fo);
    out.figures_interrupted = InterruptGuard::requested();
  }
  out.summary = std::move(summary);
  return out;
}

}  // namespace stiffmap::jobs
