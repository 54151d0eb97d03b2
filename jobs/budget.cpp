#include "jobs/budget.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>

#include "compare/stats.hpp"
#include "io/append_file.hpp"
#include "io/budget_folder.hpp"
#include "io/budget_table.hpp"
#include "io/files.hpp"
#include "io/summary.hpp"
#include "jobs/map.hpp"
#include "jobs/ordered_lines.hpp"
#include "jobs/progress.hpp"
#include "jobs/runner.hpp"
#include "plots/budget_figures.hpp"

namespace stiffmap::jobs {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using compare::BudgetRecord;
using mechanism::Variant;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Worker {
  compare::BudgetEvaluator evaluator;
};

struct Line {
  std::vector<BudgetRecord> poses;
  std::string csv;
};

nlohmann::json ladder_json(const std::vector<compare::Rung>& ladder) {
  nlohmann::json j = nlohmann::json::array();
  for (auto r : ladder) j.push_back(compare::rung_key(r));
  return j;
}

// Per delta column: max/mean/RMS and where; per variant and quantity: each step's share of the
// total change, from sums over poses of the log-ratios (which add up step by step).
void add_statistics(nlohmann::json& summary, const io::BudgetTable& table,
                    const std::vector<BudgetRecord>& records, std::size_t poses,
                    const std::vector<compare::Rung>& ladder) {
  nlohmann::json steps = nlohmann::json::object();
  for (const auto& c : table.columns()) {
    if (c.kind != io::ColumnKind::Error) continue;
    compare::Accumulator acc;
    std::array<double, 2> where{kNaN, kNaN};
    for (std::size_t k = 0; k < poses; ++k) {
      const BudgetRecord& b = records[k];
      if (b.reason != mechanism::Reason::Reachable) continue;
      acc.add(c.get(b), k);
      if (acc.count && acc.max_at == k) where = {b.x_mm, b.y_mm};
    }
    nlohmann::json j = {{"count", acc.count}};
    if (acc.count) {
      j["max_abs"] = acc.max_abs;
      j["max_signed"] = acc.max_signed;
      j["max_at_mm"] = {where[0], where[1]};
      j["mean"] = acc.mean();
      j["rms"] = acc.rms();
    }
    steps[c.name] = j;
  }
  nlohmann::json shares = nlohmann::json::object();
  for (Variant v : compare::kVariants) {
    const int vi = static_cast<int>(v);
    for (const auto& q : compare::budget_quantities(v)) {
      std::vector<double> sum(ladder.size(), 0.0);
      double total = 0;
      std::size_t n = 0;
      for (std::size_t k = 0; k < poses; ++k) {
        if (records[k].reason != mechanism::Reason::Reachable) continue;
        std::vector<double> x(ladder.size());
        bool all = true;
        for (std::size_t r = 0; r < ladder.size(); ++r) {
          x[r] = compare::budget_quantity(records[k].rungs[r][vi], q);
          all = all && std::isfinite(x[r]) && x[r] != 0;
        }
        if (!all) continue;
        ++n;
        for (std::size_t r = 1; r < ladder.size(); ++r)
          sum[r] += std::log(std::abs(x[r] / x[r - 1]));
        total += std::log(std::abs(x.back() / x.front()));
      }
      nlohmann::json s = {{"poses", n}, {"total_mean_log_ratio", n ? total / n : kNaN}};
      for (std::size_t r = 1; r < ladder.size(); ++r)
        s[compare::rung_key(ladder[r])] = io::json_number(total != 0 ? sum[r] / total : kNaN);
      shares[std::string(compare::name(v)) + "_" + q] = s;
    }
  }
  summary["steps"] = steps;
  summary["share_of_total"] = shares;
}

// The earlier run's manifest in `dir`, checked against this run. Throws std::invalid_argument
// (another run's folder) or io::ReadError.
io::BudgetManifest resume_manifest(const fs::path& dir, const std::string& config_toml,
                                   const BudgetOptions& o) {
  if (!fs::exists(dir / "summary.json"))
    throw std::invalid_argument("--resume: " + (dir / "summary.json").string() +
                                " does not exist; run without --resume first");
  io::BudgetManifest m = io::read_budget_manifest(dir.string());
  if (m.configuration_toml != config_toml)
    throw std::invalid_argument("--resume: " + o.out_dir +
                                " holds results of another configuration; use the same "
                                "--config/--set, or another --out");
  if (m.summary.value("grid", nlohmann::json{}) != io::grid_json(o.grid, o.grid_spec) ||
      m.ladder != o.ladder)
    throw std::invalid_argument("--resume: " + o.out_dir +
                                " holds results of another grid or ladder; use the same "
                                "--region/--step/--grid/--steps, or another --out");
  return m;
}

}  // namespace

BudgetOutcome run_budget(const io::Config& config, const compare::Settings& settings,
                         const BudgetOptions& o) {
  const auto t0 = Clock::now();
  if (o.ladder.size() < 2)
    throw std::invalid_argument("--steps: a ladder needs two rungs at least");
  std::set<compare::Rung> seen(o.ladder.begin(), o.ladder.end());
  if (seen.size() != o.ladder.size())
    throw std::invalid_argument("--steps: a rung appears twice; give each once");
  const std::size_t nx = o.grid.x_mm.size(), ny = o.grid.y_mm.size();
  if (o.figures && (nx < 2 || ny < 2))
    throw std::invalid_argument("a grid of " + std::to_string(nx) + " x " + std::to_string(ny) +
                                " poses has no area to draw maps on: give at least 2 points "
                                "along x and y, or add --no-figures");
  const int threads = threads_for(o.threads);
  {
    // Every record stays in memory (the summary and the figures read them all).
    const std::uint64_t need =
        static_cast<std::uint64_t>(o.grid.size()) * (sizeof(BudgetRecord) + 1024) +
        kMaxHeldLineBytes;
    if (need > kMaxMapBytes)
      throw std::invalid_argument("the grid (" + o.grid_spec + ", " + std::to_string(nx) + " x " +
                                  std::to_string(ny) + " poses) would need about " +
                                  std::to_string(need) +
                                  " bytes of memory for the budget's records, above the limit of " +
                                  std::to_string(kMaxMapBytes) + " bytes; choose fewer points");
  }
  const fs::path dir(o.out_dir);
  const fs::path csv_path = dir / "budget.csv", summary_path = dir / "summary.json";
  const std::string config_toml = config.to_toml();
  const io::BudgetTable table(o.ladder);
  InterruptGuard guard;

  BudgetOutcome out;
  std::vector<BudgetRecord> records(o.grid.size());
  std::vector<char> done(ny, 0);
  std::size_t next_line = 0;
  const auto absorb = [&](std::size_t iy, std::vector<BudgetRecord>& line) {
    for (std::size_t ix = 0; ix < nx; ++ix) records[iy * nx + ix] = std::move(line[ix]);
    done[iy] = 1;
    next_line = iy + 1;
  };
  require_reachable(o.grid, settings);
  std::uint64_t keep = 0;
  if (o.resume) {
    const io::BudgetManifest m = resume_manifest(dir, config_toml, o);
    const io::BudgetRowsRead r = io::read_budget_rows(dir.string(), m, true, absorb);
    keep = r.end_bytes;
    out.recovered = r.dropped;
  }
  io::check_regular_or_absent(csv_path.string());
  io::make_output_dir(o.out_dir);

  const auto manifest = [&](bool complete, std::uint64_t bytes) {
    nlohmann::json s;
    s["complete"] = complete;
    s["ladder"] = ladder_json(o.ladder);
    s["grid"] = io::grid_json(o.grid, o.grid_spec);
    s["configuration_toml"] = config_toml;
    s["checkpoint"] = {{"lines", next_line}, {"budget_csv_bytes", bytes}};
    return s;
  };
  for (const auto& f : plots::budget_figure_files()) fs::remove(dir / f);
  if (!o.resume) fs::remove(summary_path);
  io::AppendFile csv(csv_path.string(), !o.resume, keep);
  if (!o.resume) csv.append(table.header() + "\n");
  auto last_checkpoint = Clock::now();
  const auto checkpoint = [&] {
    csv.sync();
    io::write_file_atomically(summary_path.string(), manifest(false, csv.size()).dump(2) + "\n");
    last_checkpoint = Clock::now();
  };
  checkpoint();

  OrderedLines<Line> lines(
      next_line, 2 * static_cast<std::size_t>(threads) + 2, kMaxHeldLineBytes,
      [](const Line& l) {
        return sizeof(Line) + l.csv.capacity() + l.poses.capacity() * sizeof(BudgetRecord);
      },
      [&](std::size_t iy, Line& l) {
        csv.append(l.csv);
        absorb(iy, l.poses);
        if (std::chrono::duration<double>(Clock::now() - last_checkpoint).count() >=
            o.checkpoint_seconds)
          checkpoint();
      });
  RunOptions ro;
  ro.threads = threads;
  ro.progress = o.progress;
  ro.what = "stiffmap budget";
  ro.stop = o.stop;
  const RunStats run = run_units<Worker>(
      ny, nx, done, ro, [&] { return Worker{compare::BudgetEvaluator(settings, o.ladder)}; },
      [&](Worker& w, std::size_t iy, StepContext& step) {
        if (!lines.begin(iy, nx * (sizeof(BudgetRecord) + 2 * table.header().size()), step))
          return false;
        Line l;
        l.poses.resize(nx);
        bool previous_reachable = false;
        for (std::size_t ix = 0; ix < nx; ++ix) {
          if (!step.proceed()) {
            lines.abandon(iy);
            return false;
          }
          BudgetRecord& b = l.poses[ix];
          // Warm starts follow the grid line from its first pose, as a map's: the files do not
          // depend on the thread count or on where a run was interrupted.
          b = w.evaluator.record(o.grid.x_mm[ix], o.grid.y_mm[iy], previous_reachable);
          previous_reachable = b.reason == mechanism::Reason::Reachable;
          l.csv += table.row(b);
          l.csv += '\n';
          for (auto& rung : b.rungs)  // what the summary and figures need stays
            for (auto& r : rung) {
              r.platform_modes.resize(0, 0);
              r.all_frequencies_hz.clear();
            }
          step.stepped();
        }
        return lines.put(iy, std::move(l), step);
      });
  lines.drop_pending();
  std::fill(done.begin() + static_cast<long>(next_line), done.end(), 0);
  checkpoint();

  const std::size_t poses = next_line * nx;
  std::size_t uncertified = 0, failed = 0;
  for (std::size_t k = 0; k < poses; ++k)
    if (records[k].reason == mechanism::Reason::Reachable)
      for (const auto& rung : records[k].rungs)
        for (const auto& r : rung) {
          uncertified += r.computed && !r.certified;
          failed += !r.computed && !r.error.empty();
        }
  out.poses = o.grid.size();
  out.poses_written = poses;
  out.poses_computed = run.steps;
  out.complete = next_line == ny;
  out.interrupted = run.interrupted;
  nlohmann::json summary = manifest(out.complete, csv.size());
  add_statistics(summary, table, records, poses, o.ladder);
  summary["fe_certificate"] = {{"not_certified", uncertified}, {"failed", failed}};
  summary["environment"] = io::environment(threads);
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  summary["run"] = {
      {"seconds", out.seconds}, {"poses_computed", out.poses_computed}, {"poses_written", poses}};
  summary["units"] = {
      {"delta_*_rel", "(rung - rung before) / |rung before|, per pose"},
      {"share_of_total",
       "per variant and quantity: sum over poses of ln(rung / rung before) over the sum of "
       "ln(last rung / first rung), over the poses where every rung has the quantity; the "
       "shares of the steps add up to 1"}};
  io::write_file_atomically(summary_path.string(), summary.dump(2) + "\n");
  if (out.complete && o.figures) {
    plots::BudgetFigureOptions fo;
    fo.stop = [] { return InterruptGuard::requested(); };
    out.figures = plots::write_budget_figures(dir.string(), o.grid, o.ladder, records, fo);
  }
  out.summary = std::move(summary);
  return out;
}

}  // namespace stiffmap::jobs
