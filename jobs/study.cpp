#include "jobs/study.hpp"

#include <omp.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>

#include "compare/errors.hpp"
#include "compare/stats.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "io/summary.hpp"
#include "jobs/map.hpp"
#include "jobs/progress.hpp"
#include "jobs/runner.hpp"
#include "plots/study_figure.hpp"

namespace stiffmap::jobs {
using namespace stiffmap::compare;
using namespace stiffmap::io;
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kVariants[] = {"passive", "no_passive"};

bool parse_double(const std::string& text, double& out) {
  const char* end = text.data() + text.size();
  const auto res = std::from_chars(text.data(), end, out);
  return !text.empty() && res.ec == std::errc() && res.ptr == end && std::isfinite(out);
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= text.size()) {
    const std::size_t b = std::min(text.find(sep, a), text.size());
    out.push_back(text.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

// The metrics, in study.csv's column order; the names carry the units.
std::vector<std::string> metric_columns() {
  std::vector<std::string> c = {"poses", "reachable"};
  for (const char* v : kVariants) {
    const std::string e = std::string("err_") + v + "_";
    for (const char* q : {"f1", "f2", "deflection"})
      for (const char* s : {"max_abs", "mean_abs", "rms"}) c.push_back(e + q + "_" + s + "_rel");
    const std::string fe = std::string("fe_") + v + "_";
    c.push_back(fe + "local_first_frac");
    c.push_back(fe + "f1_not_lowest_frac");
    c.push_back(fe + "f1_unpaired_poses");
    c.push_back(fe + "min_local_over_f1_ratio");
    c.push_back(fe + "local_ratio_poses");
    c.push_back(fe + "f1_median_hz");
    c.push_back(std::string("lumped_") + v + "_f1_median_hz");
    c.push_back(fe + "us_median");
    c.push_back(std::string("lumped_") + v + "_us_median");
  }
  return c;
}

void check_scale_key(const Config& config, const std::string& key, double& base, bool& integer) {
  const Value& v = config.get(key);
  if (std::holds_alternative<std::string>(v))
    throw std::invalid_argument("--scale: " + key + " = \"" + std::get<std::string>(v) +
                                "\" is not a number; sweep it with --values instead");
  integer = std::holds_alternative<std::int64_t>(v);
  base = config.number(key);
  if (base == 0)
    throw std::invalid_argument("--scale: " + key +
                                " is 0 here and every multiple of 0 is 0; give the values with "
                                "--values instead, e.g. --values 1,2,5");
}

// Config::set names its error after --set; here the value came from another option.
void set_as(Config& c, const std::string& key, const std::string& text, const std::string& option) {
  try {
    c.set(key, text);
  } catch (const ConfigError& e) {
    std::string m = e.what();
    const std::string prefix = "--set " + key + "=" + text + ": ";
    if (m.rfind(prefix, 0) == 0) m = m.substr(prefix.size());
    throw ConfigError(option + ": " + m);
  }
}

}  // namespace

std::vector<StudyValue> study_values(const Config& config, const std::string& key,
                                     const std::string& values, const std::string& scale) {
  if (values.empty() == scale.empty())
    throw std::invalid_argument(
        "--param " + key +
        ": give exactly one of --values a,b,c or --scale A:B:N (N log-spaced multipliers of the "
        "current value from A to B), e.g. --scale 0.1:10:9");
  {
    // An unknown key: let Config name the nearest valid one.
    const auto& k = Config::keys();
    if (std::find(k.begin(), k.end(), key) == k.end()) {
      Config probe = config;
      set_as(probe, key, "0", "--param " + key);
    }
  }
  std::vector<StudyValue> out;
  if (!values.empty()) {
    for (const std::string& item : split(values, ',')) {
      if (item.empty())
        throw std::invalid_argument("--values " + values +
                                    ": an empty value; give a comma-separated list without "
                                    "spaces or empty items, e.g. --values 60,69,80");
      StudyValue v;
      v.text = item;
      if (!parse_double(item, v.number)) v.number = kNaN;
      v.multiplier = kNaN;
      out.push_back(v);
    }
  } else {
    const auto parts = split(scale, ':');
    double a = 0, b = 0, n = 0;
    if (parts.size() != 3 || !parse_double(parts[0], a) || !parse_double(parts[1], b) ||
        !parse_double(parts[2], n) || !(a > 0) || !(b > 0) || n != std::floor(n) || n < 2 ||
        n > 1000)
      throw std::invalid_argument(
          "--scale " + scale +
          ": expected A:B:N with multipliers A, B > 0 and a whole count 2 <= N <= 1000, e.g. "
          "--scale 0.1:10:9");
    double base = 0;
    bool integer = false;
    check_scale_key(config, key, base, integer);
    const int count = static_cast<int>(n);
    for (int k = 0; k < count; ++k) {
      const double m = a * std::pow(b / a, static_cast<double>(k) / (count - 1));
      StudyValue v;
      // Six significant digits: the value shown is the value run, and reads back the same.
      char buf[32];
      if (integer)
        std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(std::llround(base * m)));
      else
        std::snprintf(buf, sizeof buf, "%.6g", base * m);
      v.text = buf;
      parse_double(v.text, v.number);
      v.multiplier = v.number / base;
      if (!out.empty() && out.back().text == v.text) continue;  // integer keys: rounded twins
      out.push_back(v);
    }
  }
  const std::string option = values.empty() ? "--scale " + scale : "--values " + values;
  for (const auto& v : out) {
    Config c = config;
    set_as(c, key, v.text, option);
    try {
      (void)settings(c);
    } catch (const ConfigError& e) {
      throw ConfigError(option + ": with " + key + " = " + v.text + ": " + e.what());
    }
  }
  return out;
}

nlohmann::json study_metrics(const MapResult& map, const nlohmann::json& timing_us) {
  nlohmann::json m;
  std::size_t reachable = 0;
  for (const auto& p : map.poses) reachable += p.reason == mechanism::Reason::Reachable;
  m["poses"] = map.poses.size();
  m["reachable"] = reachable;
  const double L = map.error_length();
  const int fe_modes = compare::fe_mode_columns(map.settings);
  for (const Variant v : {Variant::Passive, Variant::NoPassive}) {
    const std::string p = compare::name(v);
    const std::function<double(const PoseRecord&)> errors[3] = {
        [v](const PoseRecord& r) { return frequency_error(r, v, 0); },
        [v](const PoseRecord& r) { return frequency_error(r, v, 1); },
        [v, L](const PoseRecord& r) { return deflection_errors(r, v, L).norm; }};
    const char* quantities[3] = {"f1", "f2", "deflection"};
    for (int q = 0; q < 3; ++q) {
      Accumulator a;
      for (std::size_t k = 0; k < map.poses.size(); ++k)
        a.add(std::abs(errors[q](map.poses[k])), k);
      const std::string e = "err_" + p + "_" + quantities[q] + "_";
      m[e + "max_abs_rel"] = json_number(a.count ? a.max_abs : kNaN);
      m[e + "mean_abs_rel"] = json_number(a.mean());
      m[e + "rms_rel"] = json_number(a.rms());
    }
    // Local modes: FE modes paired with no lumped mode.
    const int lumped_modes = pose_dofs(v);
    std::size_t fe_poses = 0, paired_poses = 0, local_first = 0, not_lowest = 0, unpaired = 0,
                ratio_poses = 0;
    double min_ratio = kNaN;
    std::vector<double> fe_f1, lu_f1;
    for (const auto& pose : map.poses) {
      const VariantResult& fe = pose.at(ModelKind::Fe, v);
      const VariantResult& lu = pose.at(ModelKind::Lumped, v);
      const auto frequency = [&fe](int j) {  // FE mode j, 1-based
        return j >= 1 && j <= static_cast<int>(fe.frequencies_hz.size()) ? fe.frequencies_hz[j - 1]
                                                                         : kNaN;
      };
      if (!fe.computed || !std::isfinite(frequency(1))) continue;  // no FE here
      ++fe_poses;
      lu_f1.push_back(lu.computed && !lu.frequencies_hz.empty() ? lu.frequencies_hz[0] : kNaN);
      std::set<int> matched;
      for (int i = 0; i < lumped_modes && i < static_cast<int>(fe.matched_to_lumped.size()); ++i)
        if (fe.matched_to_lumped[i] >= 0) matched.insert(fe.matched_to_lumped[i] + 1);
      if (!matched.count(1)) ++local_first;
      const int m1 = fe.matched_to_lumped.empty() ? -1 : fe.matched_to_lumped[0] + 1;
      if (m1 < 1) {
        ++unpaired;
        continue;
      }
      ++paired_poses;
      if (m1 > 1) ++not_lowest;
      const double f1 = frequency(m1);
      fe_f1.push_back(f1);
      for (int j = 1; j <= fe_modes; ++j) {
        if (matched.count(j)) continue;
        const double fj = frequency(j);
        if (!std::isfinite(fj)) break;
        const double ratio = fj / f1;
        min_ratio = ratio_poses ? std::min(min_ratio, ratio) : ratio;
        ++ratio_poses;
        break;  // modes ascend: the first unpaired one is the lowest
      }
    }
    const std::string fe = "fe_" + p + "_";
    m[fe + "local_first_frac"] =
        json_number(fe_poses ? static_cast<double>(local_first) / fe_poses : kNaN);
    m[fe + "f1_not_lowest_frac"] =
        json_number(paired_poses ? static_cast<double>(not_lowest) / paired_poses : kNaN);
    m[fe + "f1_unpaired_poses"] = unpaired;
    m[fe + "min_local_over_f1_ratio"] = json_number(min_ratio);
    m[fe + "local_ratio_poses"] = ratio_poses;
    m[fe + "f1_median_hz"] = json_number(median(fe_f1));
    m["lumped_" + p + "_f1_median_hz"] = json_number(median(lu_f1));
    auto tm = [&](const std::string& col) {
      return timing_us.contains(col) && timing_us[col].is_number() ? timing_us[col].get<double>()
                                                                   : kNaN;
    };
    m[fe + "us_median"] = json_number(tm(fe + "us_median"));
    m["lumped_" + p + "_us_median"] = json_number(tm("lumped_" + p + "_us_median"));
  }
  return m;
}

StudyOutcome run_study(const Config& config, const StudyOptions& o) {
  if (o.values.empty()) throw std::invalid_argument("--values/--scale: no values to study");
  const auto t_start = Clock::now();
  const fs::path dir(o.out_dir);
  const int threads = threads_for(o.threads);
  const std::vector<std::string> metrics = metric_columns();
  std::vector<std::string> cols = {"index", "key", "value", "multiplier", "folder"};
  cols.insert(cols.end(), metrics.begin(), metrics.end());

  StudyOutcome out;
  out.values = o.values.size();
  io::make_output_dir(o.out_dir);
  InterruptGuard guard;
  std::string csv = csv_header(cols) + "\n";
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t k = 0; k < o.values.size(); ++k) {
    if (InterruptGuard::requested() || (o.stop && o.stop(k))) {
      out.interrupted = true;
      break;
    }
    const StudyValue& v = o.values[k];
    Config c = config;
    c.set(o.key, v.text);
    const Settings s = settings(c);
    char folder[32];
    std::snprintf(folder, sizeof folder, "value_%02zu", k + 1);
    if (o.progress)
      std::fprintf(stderr, "stiffmap study: value %zu of %zu: %s = %s\n", k + 1, o.values.size(),
                   o.key.c_str(), v.text.c_str());
    MapOptions mo;
    mo.grid = o.grid;
    mo.grid_spec = o.grid_spec;
    mo.threads = o.threads;
    mo.out_dir = (dir / folder).string();
    mo.progress = o.progress;
    mo.figures = false;
    mo.keep_records = true;
    if (o.stop) mo.stop = [&](std::size_t) { return o.stop(k); };
    const MapOutcome r = run_map(c, s, mo);
    if (!r.complete) {
      out.interrupted = true;
      break;
    }
    nlohmann::json m = study_metrics(r.map, r.summary.value("timing_us", nlohmann::json::object()));
    nlohmann::json row = {{"index", k + 1},
                          {"key", o.key},
                          {"value", v.text},
                          {"multiplier", json_number(v.multiplier)},
                          {"folder", folder}};
    std::string line = std::to_string(k + 1) + "," + o.key + "," + v.text + "," +
                       format_double(v.multiplier) + "," + folder;
    for (const auto& col : metrics) {
      row[col] = m[col];
      line += ',';
      if (m[col].is_number()) line += format_double(m[col].get<double>());
    }
    csv += line + "\n";
    rows.push_back(row);
    ++out.values_done;
  }
  out.complete = out.values_done == o.values.size();
  out.interrupted = out.interrupted || InterruptGuard::requested();
  out.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();

  nlohmann::json summary;
  summary["complete"] = out.complete;
  summary["key"] = o.key;
  summary["mode"] = o.scaled ? "scale" : "values";
  summary["base_value"] = config.get(o.key).index() == 2 ? nlohmann::json(config.text(o.key))
                                                         : nlohmann::json(config.number(o.key));
  nlohmann::json vals = nlohmann::json::array();
  for (const auto& v : o.values) vals.push_back(v.text);
  summary["values"] = vals;
  summary["values_done"] = out.values_done;
  summary["grid"] = {{"spec", o.grid_spec},
                     {"nx", o.grid.x_mm.size()},
                     {"ny", o.grid.y_mm.size()},
                     {"x_mm", o.grid.x_mm},
                     {"y_mm", o.grid.y_mm}};
  summary["results"] = rows;
  summary["configuration_toml"] = config.to_toml();
  summary["environment"] = environment(threads);
  summary["run"] = {{"seconds", out.seconds}};
  summary["units"] = {
      {"err_*_rel",
       "|relative error| of the lumped model against FE over the reachable poses: max, mean "
       "and RMS of |(lumped - fe) / fe| (f1, f2: the FE modes paired with lumped f1, f2; "
       "deflection as in map.csv)"},
      {"fe_*_local_first_frac",
       "fraction of the poses with FE results whose lowest FE mode is paired with no lumped "
       "mode (a local mode)"},
      {"fe_*_f1_not_lowest_frac",
       "fraction of the poses with a paired f1 whose lowest FE mode is not f1's counterpart "
       "(a local mode, or lumped modes whose FE counterparts swap order)"},
      {"fe_*_min_local_over_f1_ratio",
       "min over poses of (lowest FE mode paired with no lumped mode) / (FE counterpart of f1), "
       "over the poses where such a mode is among the fe.modes computed (local_ratio_poses)"},
      {"*_us_median", "microseconds per pose and variant, median over the poses (map's timing)"}};
  write_file_atomically((dir / "study.csv").string(), csv);
  out.files.push_back((dir / "study.csv").string());
  write_file_atomically((dir / "summary.json").string(), summary.dump(2) + "\n");
  out.files.push_back((dir / "summary.json").string());
  if (out.complete && o.figures && !rows.empty()) {
    plots::StudyAxis axis{o.key, {}, o.scaled, o.grid.size()};
    for (const auto& v : o.values) axis.values.push_back(v.number);
    for (auto& f : plots::write_study_figure(dir.string(), axis, rows)) out.files.push_back(f);
  } else if (!out.complete) {
    fs::remove(dir / "study.png");  // an earlier run's figure would not match these files
  }
  out.summary = std::move(summary);
  return out;
}

}  // namespace stiffmap::jobs
