#include "jobs/map.hpp"

#include <Spectra/Util/Version.h>
#include <omp.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "io/files.hpp"
#include "io/table.hpp"
#include "jobs/progress.hpp"
#include "plots/map_figures.hpp"

namespace stiffmap::jobs {
using namespace stiffmap::compare;
using namespace stiffmap::io;
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

TableLayout layout_of(const Settings& s, const Selection& sel) {
  TableLayout t;
  t.selection = sel;
  t.fe_modes = s.fe.modes;
  t.error_length = s.mech.link[5].length;
  return t;
}

nlohmann::json selection_json(const Selection& s) {
  nlohmann::json j;
  j["models"] = nlohmann::json::array();
  j["variants"] = nlohmann::json::array();
  if (s.model[0]) j["models"].push_back("lumped");
  if (s.model[1]) j["models"].push_back("fe");
  if (s.variant[0]) j["variants"].push_back("passive");
  if (s.variant[1]) j["variants"].push_back("no_passive");
  return j;
}

nlohmann::json grid_json(const MapOptions& o) {
  return {{"spec", o.grid_spec},
          {"nx", o.grid.x_mm.size()},
          {"ny", o.grid.y_mm.size()},
          {"x_mm", o.grid.x_mm},
          {"y_mm", o.grid.y_mm}};
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      return c == std::string::npos ? line : line.substr(c + 2);
    }
  return "unknown";
}

struct Stats {
  std::size_t n = 0;
  double sum = 0, sum2 = 0, max_abs = -1, at_x = 0, at_y = 0, max_signed = 0;
};

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  if (v.size() % 2) return v[h];
  const double hi = v[h];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + h));
}

nlohmann::json json_number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json environment(int threads) {
  nlohmann::json e;
  e["stiffmap"] = "0.1.0";
  e["compiler"] = std::string("g++ ") + __VERSION__;
  e["eigen"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
               "." + std::to_string(EIGEN_MINOR_VERSION);
  e["spectra"] = std::to_string(SPECTRA_MAJOR_VERSION) + "." +
                 std::to_string(SPECTRA_MINOR_VERSION) + "." +
                 std::to_string(SPECTRA_PATCH_VERSION);
  e["openmp"] = _OPENMP;
  utsname u{};
  if (::uname(&u) == 0) {
    e["machine"] = {{"system", std::string(u.sysname) + " " + u.release},
                    {"arch", u.machine},
                    {"host", u.nodename}};
  }
  e["cpu"] = cpu_model();
  e["cores"] = omp_get_num_procs();
  e["threads"] = threads;
  return e;
}

nlohmann::json summarize(const std::string& map_csv, const std::string& timings_csv) {
  const CsvTable m = parse_csv(map_csv);
  const CsvTable t = parse_csv(timings_csv);
  nlohmann::json s;
  const int cx = m.column("x_mm"), cy = m.column("y_mm"), cr = m.column("reachable"),
            creason = m.column("reason");
  std::size_t reachable = 0;
  std::map<std::string, std::size_t> reasons;
  for (std::size_t r = 0; r < m.rows.size(); ++r) {
    if (m.number(r, cr) == 1) ++reachable;
    ++reasons[m.rows[r][creason]];
  }
  s["counts"] = {{"poses", m.rows.size()},
                 {"reachable", reachable},
                 {"unreachable", m.rows.size() - reachable},
                 {"by_reason", reasons}};

  nlohmann::json errors = nlohmann::json::object();
  for (std::size_t c = 0; c < m.columns.size(); ++c) {
    const std::string& name = m.columns[c];
    if (name.rfind("err_", 0) != 0) continue;
    Stats st;
    for (std::size_t r = 0; r < m.rows.size(); ++r) {
      const double v = m.number(r, static_cast<int>(c));
      if (std::isnan(v)) continue;
      ++st.n;
      st.sum += v;
      st.sum2 += v * v;
      if (std::abs(v) > st.max_abs) {
        st.max_abs = std::abs(v);
        st.max_signed = v;
        st.at_x = m.number(r, cx);
        st.at_y = m.number(r, cy);
      }
    }
    nlohmann::json e = {{"count", st.n}};
    if (st.n) {
      e["max_abs"] = st.max_abs;
      e["max_signed"] = st.max_signed;
      e["max_at_mm"] = {st.at_x, st.at_y};
      e["mean"] = st.sum / static_cast<double>(st.n);
      e["rms"] = std::sqrt(st.sum2 / static_cast<double>(st.n));
    }
    errors[name] = e;
  }
  s["errors"] = errors;

  nlohmann::json timing = nlohmann::json::object();
  for (std::size_t c = 2; c < t.columns.size(); ++c) {
    std::vector<double> v;
    for (std::size_t r = 0; r < t.rows.size(); ++r) v.push_back(t.number(r, static_cast<int>(c)));
    timing[t.columns[c] + "_median"] = json_number(median(v));
  }
  s["timing_us"] = timing;

  nlohmann::json dofs = nlohmann::json::object();
  for (const char* col :
       {"fe_passive_dofs", "fe_no_passive_dofs", "fe_passive_elements", "fe_no_passive_elements"}) {
    const int c = m.column(col);
    if (c < 0) continue;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t r = 0; r < m.rows.size(); ++r) {
      const double v = m.number(r, c);
      if (std::isnan(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (hi >= lo) dofs[col] = {{"min", lo}, {"max", hi}};
  }
  s["fe_size"] = dofs;
  return s;
}

MapOutcome run_map(const Config& config, const Settings& settings, const MapOptions& o) {
  const auto t_start = Clock::now();
  const TableLayout layout = layout_of(settings, o.selection);
  const std::string header = csv_header(result_columns(layout));
  const std::string theader = csv_header(timing_columns(layout));
  const std::size_t nx = o.grid.x_mm.size(), ny = o.grid.y_mm.size();
  const fs::path dir(o.out_dir);
  const std::string config_toml = config.to_toml();

  // Finished grid lines (one y each), kept as text so that a resumed file equals an
  // uninterrupted one byte for byte.
  std::vector<std::string> lines(ny), tlines(ny);
  std::vector<char> done(ny, 0);

  if (o.resume) {
    const fs::path sp = dir / "summary.json";
    if (!fs::exists(sp))
      throw std::invalid_argument("--resume: " + sp.string() +
                                  " does not exist; run without --resume first");
    const auto old = nlohmann::json::parse(read_file(sp.string()));
    if (old.value("configuration_toml", "") != config_toml)
      throw std::invalid_argument("--resume: " + o.out_dir +
                                  " holds results of another configuration; use the same "
                                  "--config/--set, or another --out");
    if (old.value("grid", nlohmann::json{}) != grid_json(o) ||
        old.value("selection", nlohmann::json{}) != selection_json(o.selection))
      throw std::invalid_argument(
          "--resume: " + o.out_dir +
          " holds results of another grid or model selection; use the "
          "same --region/--step/--grid/--model/--variant, or another --out");
    const CsvTable m = parse_csv(read_file((dir / "map.csv").string()));
    const CsvTable t = parse_csv(read_file((dir / "timings.csv").string()));
    if (csv_header(m.columns) != header || csv_header(t.columns) != theader ||
        m.rows.size() != t.rows.size() || m.rows.size() % nx)
      throw std::invalid_argument("--resume: map.csv or timings.csv in " + o.out_dir +
                                  " does not match this run's columns");
    auto join = [](const std::vector<std::string>& cells) { return csv_header(cells); };
    for (std::size_t r = 0; r < m.rows.size(); r += nx) {
      const double y = m.number(r, 1);
      const auto it = std::find(o.grid.y_mm.begin(), o.grid.y_mm.end(), y);
      if (it == o.grid.y_mm.end()) continue;
      const std::size_t iy = static_cast<std::size_t>(it - o.grid.y_mm.begin());
      for (std::size_t k = 0; k < nx; ++k) {
        lines[iy] += join(m.rows[r + k]) + "\n";
        tlines[iy] += join(t.rows[r + k]) + "\n";
      }
      done[iy] = 1;
    }
  }

  std::vector<std::size_t> todo;
  for (std::size_t iy = 0; iy < ny; ++iy)
    if (!done[iy]) todo.push_back(iy);

  const int threads = o.threads > 0 ? o.threads : omp_get_num_procs();
  MapOutcome out;
  out.poses = o.grid.size();
  fs::create_directories(dir);

  Progress progress(todo.size() * nx, "stiffmap map", o.progress ? stderr : nullptr);
  InterruptGuard guard;
  std::string failure;
  std::size_t computed = 0;
  std::atomic<std::size_t> poses_done{0};
  std::atomic<bool> stopped{false};
  auto stop_now = [&] {
    if (o.stop && !stopped && o.stop(poses_done.load())) stopped = true;
    return stopped || InterruptGuard::requested();
  };

#pragma omp parallel num_threads(threads) reduction(+ : computed)
  {
    std::unique_ptr<Evaluator> ev;
    try {
      ev = std::make_unique<Evaluator>(settings, o.selection);
    } catch (const std::exception& e) {
#pragma omp critical(map_failure)
      failure = e.what();
    }
#pragma omp for schedule(dynamic, 1)
    for (std::size_t k = 0; k < todo.size(); ++k) {
      if (!ev || stop_now()) continue;
      const std::size_t iy = todo[k];
      std::string text, ttext;
      bool previous_reachable = false;
      bool whole = true;
      for (std::size_t ix = 0; ix < nx; ++ix) {
        if (stop_now()) {
          whole = false;
          break;
        }
        const double x = o.grid.x_mm[ix], y = o.grid.y_mm[iy];
        // Warm starts follow the grid line from its first pose, whatever the thread: the
        // results do not depend on the thread count or on where a run was interrupted.
        PoseResult p = ev->evaluate(x, y, previous_reachable);
        previous_reachable = p.reason == mechanism::Reason::Reachable;
        text += result_row(layout, p) + "\n";
        ttext += timing_row(layout, p, p.ik_seconds) + "\n";
        progress.add();
        ++poses_done;
        ++computed;
      }
      if (whole) {
        lines[iy] = std::move(text);
        tlines[iy] = std::move(ttext);
        done[iy] = 1;
      }
    }
  }
  progress.finish();
  if (!failure.empty()) throw std::runtime_error(failure);

  std::string csv = header + "\n", tcsv = theader + "\n";
  std::size_t written_lines = 0;
  for (std::size_t iy = 0; iy < ny; ++iy) {
    if (!done[iy]) continue;
    csv += lines[iy];
    tcsv += tlines[iy];
    ++written_lines;
  }
  out.poses_written = written_lines * nx;
  out.poses_computed = computed;
  out.complete = written_lines == ny;
  out.interrupted = stopped || InterruptGuard::requested();
  out.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();

  nlohmann::json summary = summarize(csv, tcsv);
  summary["complete"] = out.complete;
  summary["grid"] = grid_json(o);
  summary["selection"] = selection_json(o.selection);
  summary["configuration_toml"] = config_toml;
  summary["environment"] = environment(threads);
  summary["run"] = {{"seconds", out.seconds},
                    {"poses_computed", out.poses_computed},
                    {"poses_written", out.poses_written}};
  summary["units"] = {
      {"errors",
       "relative: (lumped - fe) / |fe|; deflection components over the FE deflection "
       "size |(dx, dy, L5 dtheta)|"},
      {"timing_us", "microseconds per pose and variant, steady clock around the work alone"}};

  write_file_atomically((dir / "map.csv").string(), csv);
  write_file_atomically((dir / "timings.csv").string(), tcsv);
  write_file_atomically((dir / "summary.json").string(), summary.dump(2) + "\n");
  if (out.complete && o.figures) {
    plots::FigureOptions fo;
    out.figures = plots::write_map_figures(dir.string(), fo);
  }
  out.summary = std::move(summary);
  return out;
}

}  // namespace stiffmap::jobs
