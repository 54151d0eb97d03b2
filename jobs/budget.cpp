#include "jobs/budget.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>

#include "compare/stats.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "io/summary.hpp"
#include "jobs/runner.hpp"

namespace stiffmap::jobs {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using compare::BudgetRecord;
using compare::RungResult;
using mechanism::Variant;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Quantity q of a rung's result, NaN where it does not exist.
double quantity(const RungResult& r, const std::string& q) {
  if (!r.computed) return kNaN;
  if (q == "dy") return r.deflection(1);
  if (q == "ctt") return r.compliance(2, 2);
  const std::size_t i = static_cast<std::size_t>(q[1] - '1');
  return i < r.frequencies_hz.size() ? r.frequencies_hz[i] : kNaN;
}

struct Column {
  std::string name;
  std::function<double(const BudgetRecord&)> get;
};

std::vector<Column> value_columns(const std::vector<compare::Rung>& ladder) {
  std::vector<Column> c;
  for (Variant v : compare::kVariants) {
    const int vi = static_cast<int>(v), n = compare::pose_dofs(v);
    for (std::size_t k = 0; k < ladder.size(); ++k) {
      const std::string p =
          std::string(compare::rung_key(ladder[k])) + "_" + compare::name(v) + "_";
      const auto R = [k, vi](const BudgetRecord& b) -> const RungResult& { return b.rungs[k][vi]; };
      const auto ok = [R](const BudgetRecord& b, double x) { return R(b).computed ? x : kNaN; };
      const char* d[3] = {"dx_m", "dy_m", "dtheta_rad"};
      for (int i = 0; i < n; ++i)
        c.push_back({p + d[i], [=](const BudgetRecord& b) { return ok(b, R(b).deflection(i)); }});
      const char* cn[3][3] = {{"cxx_m_per_N", "cxy_m_per_N", "cxt_per_N"},
                              {"", "cyy_m_per_N", "cyt_per_N"},
                              {"", "", "ctt_rad_per_Nm"}};
      for (int j = 0; j < n; ++j)
        for (int i = 0; i <= j; ++i)
          c.push_back(
              {p + cn[i][j], [=](const BudgetRecord& b) { return ok(b, R(b).compliance(i, j)); }});
      for (int i = 0; i < n; ++i)
        c.push_back({p + "f" + std::to_string(i + 1) + "_hz", [=](const BudgetRecord& b) {
                       const auto& f = R(b).frequencies_hz;
                       return R(b).computed && i < static_cast<int>(f.size()) ? f[i] : kNaN;
                     }});
      if (ladder[k] != compare::Rung::LumpedPaper && ladder[k] != compare::Rung::LumpedConsistent)
        c.push_back({p + "certified", [=](const BudgetRecord& b) {
                       return R(b).computed ? (R(b).certified ? 1.0 : 0.0) : kNaN;
                     }});
    }
  }
  return c;
}

// delta_{step}_{variant}_{quantity}_rel: rung k against rung k - 1.
std::vector<Column> delta_columns(const std::vector<compare::Rung>& ladder) {
  std::vector<Column> c;
  for (Variant v : compare::kVariants) {
    const int vi = static_cast<int>(v);
    for (std::size_t k = 1; k < ladder.size(); ++k)
      for (const auto& q : budget_quantities(v))
        c.push_back({std::string("delta_") + compare::rung_key(ladder[k]) + "_" + compare::name(v) +
                         "_" + q + "_rel",
                     [=](const BudgetRecord& b) {
                       const double a = quantity(b.rungs[k - 1][vi], q),
                                    z = quantity(b.rungs[k][vi], q);
                       return (z - a) / std::abs(a);
                     }});
  }
  return c;
}

struct Worker {
  compare::BudgetEvaluator evaluator;
};

}  // namespace

std::vector<std::string> budget_quantities(Variant v) {
  if (v == Variant::Passive) return {"f1", "f2", "f3", "dy", "ctt"};
  return {"f1", "f2", "dy"};
}

BudgetOutcome run_budget(const io::Config& config, const compare::Settings& settings,
                         const BudgetOptions& o) {
  const auto t0 = Clock::now();
  if (o.ladder.size() < 2)
    throw std::invalid_argument("--steps: a ladder needs two rungs at least");
  std::set<compare::Rung> seen(o.ladder.begin(), o.ladder.end());
  if (seen.size() != o.ladder.size())
    throw std::invalid_argument("--steps: a rung appears twice; give each once");
  const int threads = threads_for(o.threads);
  const std::size_t nx = o.grid.x_mm.size(), ny = o.grid.y_mm.size();
  io::make_output_dir(o.out_dir);

  std::vector<BudgetRecord> records(o.grid.size());
  std::vector<char> done(ny, 0);
  RunOptions ro;
  ro.threads = threads;
  ro.progress = o.progress;
  ro.what = "stiffmap budget";
  ro.stop = o.stop;
  const RunStats run = run_units<Worker>(
      ny, nx, done, ro, [&] { return Worker{compare::BudgetEvaluator(settings, o.ladder)}; },
      [&](Worker& w, std::size_t iy, StepContext& step) {
        for (std::size_t ix = 0; ix < nx; ++ix) {
          if (!step.proceed()) return false;
          records[iy * nx + ix] = w.evaluator.record(o.grid.x_mm[ix], o.grid.y_mm[iy]);
          step.stepped();
        }
        return true;
      });

  const auto values = value_columns(o.ladder), deltas = delta_columns(o.ladder);
  std::string csv = "x_mm,y_mm,reachable,reason";
  for (const auto* cols : {&values, &deltas})
    for (const auto& c : *cols) {
      csv += ',';
      csv += c.name;
    }
  csv += "\n";
  std::vector<compare::Accumulator> acc(deltas.size());
  std::vector<std::array<double, 2>> where(deltas.size());
  // Shares of the total change: sums over poses of the log-ratios, which add up step by step.
  nlohmann::json shares = nlohmann::json::object();
  std::vector<std::vector<double>> step_log(2), total_log(2);
  std::size_t written = 0, lines = 0, uncertified = 0, failed = 0;
  for (std::size_t iy = 0; iy < ny; ++iy) {
    if (!done[iy]) continue;  // an interrupt cut the grid: the lines finished are written
    ++lines;
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const std::size_t k = iy * nx + ix;
      const BudgetRecord& b = records[k];
      const bool reachable = b.reason == mechanism::Reason::Reachable;
      if (reachable)
        for (const auto& rung : b.rungs)
          for (const auto& r : rung) {
            uncertified += r.computed && !r.certified;
            failed += !r.computed && !r.error.empty();
          }
      csv += io::format_double(b.x_mm) + "," + io::format_double(b.y_mm) + "," +
             (reachable ? "1" : "0") + "," + std::string(mechanism::to_key(b.reason));
      for (const auto& c : values) {
        csv += ',';
        csv += io::format_double(reachable ? c.get(b) : kNaN);
      }
      for (std::size_t d = 0; d < deltas.size(); ++d) {
        const double x = reachable ? deltas[d].get(b) : kNaN;
        csv += ',';
        csv += io::format_double(x);
        acc[d].add(x, written);
        if (acc[d].count && acc[d].max_at == written) where[d] = {b.x_mm, b.y_mm};
      }
      csv += "\n";
      ++written;
    }
  }
  nlohmann::json steps = nlohmann::json::object();
  for (std::size_t d = 0; d < deltas.size(); ++d) {
    nlohmann::json j = {{"count", acc[d].count}};
    if (acc[d].count) {
      j["max_abs"] = acc[d].max_abs;
      j["max_signed"] = acc[d].max_signed;
      j["max_at_mm"] = {where[d][0], where[d][1]};
      j["mean"] = acc[d].mean();
      j["rms"] = acc[d].rms();
    }
    steps[deltas[d].name] = j;
  }
  for (Variant v : compare::kVariants) {
    const int vi = static_cast<int>(v);
    for (const auto& q : budget_quantities(v)) {
      std::vector<double> sum(o.ladder.size(), 0.0);
      double total = 0;
      std::size_t poses = 0;
      for (std::size_t k = 0; k < records.size(); ++k) {
        if (!done[k / nx] || records[k].reason != mechanism::Reason::Reachable) continue;
        std::vector<double> x(o.ladder.size());
        bool all = true;
        for (std::size_t r = 0; r < o.ladder.size(); ++r) {
          x[r] = quantity(records[k].rungs[r][vi], q);
          all = all && std::isfinite(x[r]) && x[r] != 0;
        }
        if (!all) continue;
        ++poses;
        for (std::size_t r = 1; r < o.ladder.size(); ++r)
          sum[r] += std::log(std::abs(x[r] / x[r - 1]));
        total += std::log(std::abs(x.back() / x.front()));
      }
      nlohmann::json s = {{"poses", poses}, {"total_mean_log_ratio", poses ? total / poses : kNaN}};
      for (std::size_t r = 1; r < o.ladder.size(); ++r)
        s[compare::rung_key(o.ladder[r])] = io::json_number(total != 0 ? sum[r] / total : kNaN);
      shares[std::string(compare::name(v)) + "_" + q] = s;
    }
  }

  BudgetOutcome out;
  out.poses = o.grid.size();
  out.poses_written = written;
  out.complete = lines == ny;
  out.interrupted = run.interrupted;
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  nlohmann::json summary;
  summary["complete"] = out.complete;
  nlohmann::json ladder = nlohmann::json::array();
  for (auto r : o.ladder) ladder.push_back(compare::rung_key(r));
  summary["ladder"] = ladder;
  summary["grid"] = io::grid_json(o.grid, o.grid_spec);
  summary["configuration_toml"] = config.to_toml();
  summary["steps"] = steps;
  summary["fe_certificate"] = {{"not_certified", uncertified}, {"failed", failed}};
  summary["share_of_total"] = shares;
  summary["environment"] = io::environment(threads);
  summary["run"] = {{"seconds", out.seconds}, {"poses_written", written}};
  summary["units"] = {
      {"delta_*_rel", "(rung - rung before) / |rung before|, per pose"},
      {"share_of_total",
       "per variant and quantity: sum over poses of ln(rung / rung before) over the sum of "
       "ln(last rung / first rung), over the poses where every rung has the quantity; the "
       "shares of the steps add up to 1"}};
  const fs::path dir(o.out_dir);
  io::write_file_atomically((dir / "budget.csv").string(), csv);
  io::write_file_atomically((dir / "summary.json").string(), summary.dump(2) + "\n");
  out.summary = std::move(summary);
  return out;
}

}  // namespace stiffmap::jobs
