#include "jobs/converge.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include "compare/errors.hpp"
#include "compare/evaluate.hpp"
#include "compare/stats.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "io/summary.hpp"
#include "jobs/runner.hpp"
#include "mechanism/kinematics.hpp"
#include "plots/convergence_figures.hpp"

namespace stiffmap::jobs {
using namespace stiffmap::compare;
using namespace stiffmap::io;
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kStages[] = {"mesh", "assemble", "factor", "static", "eigen"};

// Errors below this are round-off of the solves, not discretisation: orders are not read there.
constexpr double kRoundOffFloor = 1e-10;

struct Measured {
  PoseRecord pose;
  // Medians over the repeats, s: [variant] total and stages.
  double fe_seconds[2] = {kNaN, kNaN};
  double stage_seconds[2][5] = {{kNaN, kNaN, kNaN, kNaN, kNaN}, {kNaN, kNaN, kNaN, kNaN, kNaN}};
  int repeats = 0;
};

// Cold solves (no warm start from a previous pose), so that every repeat does the same work.
Measured measure(Evaluator& ev, double x, double y, const ConvergeOptions& o, StepContext& step) {
  Measured m;
  std::vector<double> total[2], stage[2][5];
  const auto t0 = Clock::now();
  do {
    PoseRecord p = ev.record(x, y, false);
    if (p.reason != mechanism::Reason::Reachable) {
      m.pose = std::move(p);
      return m;
    }
    for (int v = 0; v < 2; ++v) {
      const auto& r = p.at(ModelKind::Fe, kVariants[v]);
      if (!r.computed) continue;
      total[v].push_back(r.seconds);
      const double s[5] = {r.stages.mesh, r.stages.assemble, r.stages.factor, r.stages.statics,
                           r.stages.eigen};
      for (int k = 0; k < 5; ++k) stage[v][k].push_back(s[k]);
    }
    if (m.repeats == 0) m.pose = std::move(p);
    ++m.repeats;
  } while ((m.repeats < o.min_repeats ||
            std::chrono::duration<double>(Clock::now() - t0).count() < o.min_seconds) &&
           step.proceed());
  for (int v = 0; v < 2; ++v) {
    m.fe_seconds[v] = median(total[v]);
    for (int k = 0; k < 5; ++k) m.stage_seconds[v][k] = median(stage[v][k]);
  }
  return m;
}

// One line of convergence.csv, computed once: the CSV row and the summary are both read off it.
struct ConvergeVariant {
  // certified: 1, or 0 when the FE is not certified or failed at a reachable pose (failed says
  // which); NaN at an unreachable pose.
  double dofs, certified, f_hz[3], lowest_hz, f_rel[3], compliance_rel;
  bool failed;
  double lumped_hz[3], lumped_rel[3], lumped_compliance_rel;
  double fe_us, stage_us[5], repeats, lumped_us;
};
struct ConvergeRow {
  double x_mm, y_mm, reachable, elements;
  ConvergeVariant v[2];
};
using Col = io::Column<ConvergeRow>;

ConvergeRow make_row(const Measured& m, const Measured& ref, int elements, double L) {
  const PoseRecord& p = m.pose;
  const bool reachable = p.reason == mechanism::Reason::Reachable;
  ConvergeRow r{p.x_mm, p.y_mm, reachable ? 1.0 : 0.0, static_cast<double>(elements), {}};
  for (int vi = 0; vi < 2; ++vi) {
    const Variant v = kVariants[vi];
    const auto& fe = p.at(ModelKind::Fe, v);
    const auto& fe_ref = ref.pose.at(ModelKind::Fe, v);
    const auto& lu = p.at(ModelKind::Lumped, v);
    ConvergeVariant& c = r.v[vi];
    for (int i = 0; i < 3; ++i) c.f_hz[i] = c.f_rel[i] = c.lumped_hz[i] = c.lumped_rel[i] = kNaN;
    const int nl = pose_dofs(v);
    c.dofs = fe.computed ? fe.dofs : kNaN;
    c.failed = reachable && !fe.computed;
    c.certified = !reachable ? kNaN : fe.computed && fe.certified ? 1.0 : 0.0;
    for (int i = 0; i < nl; ++i) c.f_hz[i] = paired_frequency(fe, i);
    c.lowest_hz = fe.computed && !fe.frequencies_hz.empty() ? fe.frequencies_hz[0] : kNaN;
    for (int i = 0; i < nl; ++i)
      c.f_rel[i] = relative(paired_frequency(fe, i), paired_frequency(fe_ref, i));
    c.compliance_rel = compliance_difference(fe, fe_ref, v, L);
    for (int i = 0; i < nl; ++i) c.lumped_hz[i] = lu.computed ? lu.frequencies_hz[i] : kNaN;
    for (int i = 0; i < nl; ++i)
      c.lumped_rel[i] =
          lu.computed ? relative(lu.frequencies_hz[i], paired_frequency(fe, i)) : kNaN;
    c.lumped_compliance_rel = compliance_difference(lu, fe, v, L);
    c.fe_us = m.fe_seconds[vi] * 1e6;
    for (int k = 0; k < 5; ++k) c.stage_us[k] = m.stage_seconds[vi][k] * 1e6;
    c.repeats = reachable ? m.repeats : kNaN;
    c.lumped_us = lu.computed ? lu.seconds * 1e6 : kNaN;
  }
  return r;
}

// The columns of convergence.csv, in file order.
std::vector<Col> convergence_columns() {
  std::vector<Col> c;
  const auto add = [&](std::string name, std::string unit, io::ColumnKind kind,
                       std::function<double(const ConvergeRow&)> get) {
    c.push_back(
        io::computed_column<ConvergeRow>(std::move(name), std::move(unit), kind, std::move(get)));
  };
  using K = io::ColumnKind;
  add("x_mm", "mm", K::Value, [](const ConvergeRow& r) { return r.x_mm; });
  add("y_mm", "mm", K::Value, [](const ConvergeRow& r) { return r.y_mm; });
  add("reachable", "1", K::Value, [](const ConvergeRow& r) { return r.reachable; });
  add("elements_per_link", "1", K::Value, [](const ConvergeRow& r) { return r.elements; });
  for (int vi = 0; vi < 2; ++vi) {
    const Variant v = kVariants[vi];
    const std::string fe = std::string("fe_") + name(v) + "_";
    const std::string lu = std::string("lumped_") + name(v) + "_";
    const int nl = pose_dofs(v);
    const auto V = [vi](const ConvergeRow& r) -> const ConvergeVariant& { return r.v[vi]; };
    const auto f = [](int i) {
      std::string t = "f";
      t += std::to_string(i + 1);
      return t;
    };
    add(fe + "dofs", "1", K::Size, [=](const ConvergeRow& r) { return V(r).dofs; });
    add(fe + "certified", "1", K::Value, [=](const ConvergeRow& r) { return V(r).certified; });
    for (int i = 0; i < nl; ++i)
      add(fe + f(i) + "_hz", "Hz", K::Value, [=](const ConvergeRow& r) { return V(r).f_hz[i]; });
    add(fe + "lowest_hz", "Hz", K::Value, [=](const ConvergeRow& r) { return V(r).lowest_hz; });
    for (int i = 0; i < nl; ++i)
      add(fe + f(i) + "_rel", "1", K::Error, [=](const ConvergeRow& r) { return V(r).f_rel[i]; });
    add(fe + "compliance_rel", "1", K::Error,
        [=](const ConvergeRow& r) { return V(r).compliance_rel; });
    for (int i = 0; i < nl; ++i)
      add(lu + f(i) + "_hz", "Hz", K::Value,
          [=](const ConvergeRow& r) { return V(r).lumped_hz[i]; });
    for (int i = 0; i < nl; ++i)
      add(lu + f(i) + "_rel", "1", K::Error,
          [=](const ConvergeRow& r) { return V(r).lumped_rel[i]; });
    add(lu + "compliance_rel", "1", K::Error,
        [=](const ConvergeRow& r) { return V(r).lumped_compliance_rel; });
    add(fe + "us", "µs", K::Timing, [=](const ConvergeRow& r) { return V(r).fe_us; });
    for (int k = 0; k < 5; ++k)
      add(fe + kStages[k] + "_us", "µs", K::Timing,
          [=](const ConvergeRow& r) { return V(r).stage_us[k]; });
    add(fe + "repeats", "1", K::Value, [=](const ConvergeRow& r) { return V(r).repeats; });
    add(lu + "us", "µs", K::Timing, [=](const ConvergeRow& r) { return V(r).lumped_us; });
  }
  return c;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// Smallest step steady_clock shows between two readings, ns.
double clock_resolution_ns() {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 1000; ++i) {
    const auto a = Clock::now();
    auto b = Clock::now();
    while (b == a) b = Clock::now();
    best = std::min(best, std::chrono::duration<double, std::nano>(b - a).count());
  }
  return best;
}

void check(const ConvergeOptions& o) {
  if (o.elements.size() < 2)
    throw std::invalid_argument(
        "--elements: at least two meshes are needed (the last is the reference), e.g. "
        "--elements 1,2,4,8");
  for (std::size_t i = 0; i < o.elements.size(); ++i) {
    if (o.elements[i] < 1)
      throw std::invalid_argument("--elements: " + std::to_string(o.elements[i]) +
                                  " is not a number of elements >= 1");
    if (i && o.elements[i] <= o.elements[i - 1])
      throw std::invalid_argument(
          "--elements: the meshes must increase (the last, finest one is the reference), got " +
          std::to_string(o.elements[i - 1]) + " before " + std::to_string(o.elements[i]));
  }
  if (o.grid.size() == 0) throw std::invalid_argument("--grid: no poses");
  if (o.min_repeats < 1 || o.min_repeats > kMaxRepeats)
    throw std::invalid_argument("--repeats " + std::to_string(o.min_repeats) + ": from 1 to " +
                                std::to_string(kMaxRepeats) + " timed solves per pose and mesh");
}

// Per variant, the reachable poses whose FE solve is certified, not certified, failed.
nlohmann::json certificate_counts(const std::vector<ConvergeRow>& rows,
                                  const std::vector<std::size_t>& which) {
  nlohmann::json out = nlohmann::json::object();
  for (int vi = 0; vi < 2; ++vi) {
    std::size_t ok = 0, not_ok = 0, failed = 0;
    for (auto r : which) {
      const ConvergeVariant& c = rows[r].v[vi];
      if (c.failed)
        ++failed;
      else if (c.certified == 1)
        ++ok;
      else if (c.certified == 0)
        ++not_ok;
    }
    out[std::string("fe_") + name(kVariants[vi])] = {
        {"certified", ok}, {"not_certified", not_ok}, {"failed", failed}};
  }
  return out;
}

}  // namespace

nlohmann::json summarize_convergence(const std::vector<ConvergeRow>& rows_in) {
  const std::vector<Col> columns = convergence_columns();
  std::vector<int> order;
  std::map<int, std::vector<std::size_t>> rows;
  for (std::size_t r = 0; r < rows_in.size(); ++r) {
    const int n = static_cast<int>(rows_in[r].elements);
    if (!rows.count(n)) order.push_back(n);
    rows[n].push_back(r);
  }
  nlohmann::json meshes = nlohmann::json::array();
  for (int n : order) {
    nlohmann::json m;
    m["elements_per_link"] = n;
    std::size_t reachable = 0;
    for (auto r : rows[n]) reachable += rows_in[r].reachable == 1;
    m["poses"] = rows[n].size();
    m["reachable"] = reachable;
    nlohmann::json errors = nlohmann::json::object(), timing = nlohmann::json::object(),
                   size = nlohmann::json::object();
    for (const Col& c : columns) {
      const std::string& col = c.name;
      std::vector<double> v;
      std::vector<std::size_t> at;
      for (auto r : rows[n]) {
        const double x = c.get(rows_in[r]);
        if (std::isfinite(x)) v.push_back(x), at.push_back(r);
      }
      if (c.kind == io::ColumnKind::Error) {
        nlohmann::json e = {{"count", v.size()}};
        if (!v.empty()) {
          double sum = 0, sum2 = 0, mx = -1;
          std::size_t arg = 0;
          for (std::size_t k = 0; k < v.size(); ++k) {
            sum += v[k];
            sum2 += v[k] * v[k];
            if (std::abs(v[k]) > mx) mx = std::abs(v[k]), arg = k;
          }
          e["max_abs"] = mx;
          e["max_at_mm"] = {rows_in[at[arg]].x_mm, rows_in[at[arg]].y_mm};
          e["mean"] = sum / static_cast<double>(v.size());
          e["rms"] = std::sqrt(sum2 / static_cast<double>(v.size()));
        }
        errors[col] = e;
      } else if (c.kind == io::ColumnKind::Timing) {
        timing[col + "_median"] = json_number(median(v));
      } else if (c.kind == io::ColumnKind::Size && !v.empty()) {
        size[col] = {{"min", *std::min_element(v.begin(), v.end())},
                     {"max", *std::max_element(v.begin(), v.end())}};
      }
    }
    m["errors"] = errors;
    m["timing_us"] = timing;
    m["fe_size"] = size;
    m["fe_certificate"] = certificate_counts(rows_in, rows[n]);
    meshes.push_back(m);
  }

  // Observed order between consecutive meshes from the worst pose's error against the finest:
  // p = log(E_a / E_b) / log(n_b / n_a). The headline is the finest resolved pair.
  nlohmann::json orders = nlohmann::json::object();
  if (meshes.size() >= 3) {
    for (const auto& [col, unused] : meshes[0]["errors"].items()) {
      if (col.rfind("fe_", 0) != 0 || ends_with(col, "compliance_rel")) continue;
      nlohmann::json pairs = nlohmann::json::array();
      nlohmann::json headline = nullptr;
      // The second-finest mesh's error estimates the reference's own: errors within a decade
      // of it say more about the reference than about the coarser mesh.
      const auto& sf = meshes[meshes.size() - 2]["errors"][col];
      const double floor =
          std::max(kRoundOffFloor, sf.contains("max_abs") ? 10 * sf["max_abs"].get<double>() : 0.0);
      for (std::size_t k = 0; k + 2 < meshes.size(); ++k) {
        const auto& a = meshes[k]["errors"][col];
        const auto& b = meshes[k + 1]["errors"][col];
        if (!a.contains("max_abs") || !b.contains("max_abs")) continue;
        const double ea = a["max_abs"], eb = b["max_abs"];
        const double na = meshes[k]["elements_per_link"], nb = meshes[k + 1]["elements_per_link"];
        const double p = std::log(ea / eb) / std::log(nb / na);
        const bool above = ea > floor && eb > floor;
        pairs.push_back(
            {{"elements_per_link", {na, nb}}, {"order", json_number(p)}, {"resolved", above}});
        if (above && std::isfinite(p)) headline = {{"elements_per_link", {na, nb}}, {"order", p}};
      }
      orders[col] = {
          {"pairs", pairs}, {"finest_resolved_pair", headline}, {"resolved_above", floor}};
    }
  }

  nlohmann::json s;
  s["meshes"] = meshes;
  std::vector<std::size_t> all(rows_in.size());
  for (std::size_t r = 0; r < all.size(); ++r) all[r] = r;
  s["fe_certificate"] = certificate_counts(rows_in, all);
  s["observed_order"] = orders;
  s["observed_order_note"] =
      "order between consecutive meshes from the worst pose's error against the finest mesh; a "
      "pair is resolved when both errors exceed max(1e-10, 10 x the second-finest mesh's "
      "error); consistent-mass cubic elements should give 4";
  if (!meshes.empty()) {
    const auto& ref = meshes.back();
    nlohmann::json l = nlohmann::json::object();
    for (const auto& [col, e] : ref["errors"].items())
      if (col.rfind("lumped_", 0) == 0) l[col] = e;
    s["lumped_vs_finest"] = l;
    s["reference_elements_per_link"] = ref["elements_per_link"];
  }
  return s;
}

ConvergeOutcome run_converge(const Config& config, const Settings& settings,
                             const ConvergeOptions& o) {
  check(o);
  require_reachable(o.grid, settings);
  const auto t_start = Clock::now();
  const std::size_t np = o.grid.size(), nm = o.elements.size();
  const double L = settings.mech.link[5].length;
  const int threads = threads_for(o.threads);
  io::make_output_dir(o.out_dir);
  std::vector<std::vector<ConvergeRow>> rows(np);  // [pose][mesh]
  std::vector<char> done(np, 0);

  RunOptions ro;
  ro.threads = threads;
  ro.progress = o.progress;
  ro.what = "stiffmap converge";
  if (o.stop) ro.stop = [&](std::size_t meshes_done) { return o.stop(meshes_done / nm); };
  const auto make = [&] {
    std::vector<Evaluator> ev;
    for (int n : o.elements) {
      Settings s = settings;
      s.fe.elements_per_link = n;
      s.fe.element_length = 0;  // the mesh is set by elements per link alone here
      ev.emplace_back(s, Selection{});
    }
    return ev;
  };
  const RunStats stats = run_units<std::vector<Evaluator>>(
      np, nm, done, ro, make, [&](std::vector<Evaluator>& ev, std::size_t k, StepContext& step) {
        std::vector<Measured> m;
        m.reserve(nm);
        for (std::size_t j = 0; j < nm; ++j) {
          if (!step.proceed()) return false;
          m.push_back(measure(ev[j], o.grid.x(k), o.grid.y(k), o, step));
          if (!step.proceed()) return false;
          step.stepped();
        }
        for (std::size_t j = 0; j < nm; ++j)
          rows[k].push_back(make_row(m[j], m.back(), o.elements[j], L));
        return true;
      });

  const std::vector<Col> columns = convergence_columns();
  std::vector<std::string> names;
  for (const auto& c : columns) names.push_back(c.name);
  std::string csv = csv_header(names) + "\n";
  std::vector<ConvergeRow> written;
  ConvergeOutcome out;
  out.poses = np;
  for (std::size_t k = 0; k < np; ++k) {
    if (!done[k]) continue;
    for (const ConvergeRow& r : rows[k]) {
      for (std::size_t c = 0; c < columns.size(); ++c) {
        if (c) csv += ',';
        csv += format_double(columns[c].get(r));
      }
      csv += '\n';
      written.push_back(r);
    }
    ++out.poses_done;
  }
  out.complete = out.poses_done == np;
  out.interrupted = stats.interrupted;
  out.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();

  nlohmann::json s = summarize_convergence(written);
  s["complete"] = out.complete;
  s["poses"] = out.poses_done;
  s["grid"] = io::grid_json(o.grid, o.grid_spec);
  s["elements_per_link"] = o.elements;
  s["configuration_toml"] = config.to_toml();
  s["environment"] = environment(threads);
  s["timing"] = {
      {"clock", "std::chrono::steady_clock"},
      {"clock_resolution_ns", clock_resolution_ns()},
      {"fe", "median over repeats of one cold solve (no warm start), at least " +
                 std::to_string(o.min_repeats) + " repeats and " +
                 format_double(o.min_seconds * 1e3) + " ms per pose and mesh"},
      {"lumped", "one steady_clock pair around the lumped evaluation of the first repeat"},
      {"threads", threads}};
  s["run"] = {{"seconds", out.seconds}, {"poses_done", out.poses_done}, {"poses", np}};
  s["units"] = {
      {"fe_*_f*_rel",
       "(FE at this mesh - FE at the finest mesh) / |FE at the finest mesh|, of "
       "the FE mode paired with lumped mode i"},
      {"fe_*_compliance_rel",
       "|C - C_finest|_F / |C_finest|_F, rotations scaled by L5 so that every entry is m/N"},
      {"lumped_*_rel", "(lumped - FE at this mesh) / |FE at this mesh|"},
      {"fe_*_certified",
       "1: the FE solve's Sturm count and residuals passed (docs/mesh.md, \"Certificate\"); 0: "
       "not certified or failed; its numbers, and every error against it, are unverified"},
      {"timing_us", "microseconds per pose and variant"}};

  const fs::path dir(o.out_dir);
  write_file_atomically((dir / "convergence.csv").string(), csv);
  out.files.push_back((dir / "convergence.csv").string());
  write_file_atomically((dir / "summary.json").string(), s.dump(2) + "\n");
  out.files.push_back((dir / "summary.json").string());
  if (out.complete && o.figures) {
    for (auto& f : plots::write_convergence_figures(dir.string(), s)) out.files.push_back(f);
  } else if (!out.complete) {
    // Figures of an earlier run would not match these files.
    for (const char* f : {"convergence.png", "cost_accuracy.png"}) fs::remove(dir / f);
  }
  for (const auto& [variant, counts] : s["fe_certificate"].items())
    out.fe_uncertified +=
        counts["not_certified"].get<std::size_t>() + counts["failed"].get<std::size_t>();
  out.summary = std::move(s);
  return out;
}

}  // namespace stiffmap::jobs
