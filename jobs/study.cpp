#include "jobs/study.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>

#include "compare/errors.hpp"
#include "compare/stats.hpp"
#include "io/bytes.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "io/map_folder.hpp"
#include "io/summary.hpp"
#include "jobs/design.hpp"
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
    c.push_back(fe + "not_certified_poses");
    c.push_back(fe + "failed_poses");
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

StudyDesign single_key_design(const std::string& key, const std::vector<StudyValue>& values,
                              bool scaled) {
  StudyDesign d;
  d.kind = scaled ? "scale" : "values";
  d.keys = {key};
  d.varied = 1;
  d.levels = {values.size()};
  for (const auto& v : values) d.points.push_back({{v.text}, {v.number}, v.multiplier});
  return d;
}

namespace {

// An unknown key: Config names the nearest valid one.
void check_known(const Config& config, const std::string& key, const std::string& option) {
  const auto& k = Config::keys();
  if (std::find(k.begin(), k.end(), key) != k.end()) return;
  Config probe = config;
  set_as(probe, key, "0", option);
  throw ConfigError(option + ": unknown key " + key + "; `stiffmap config` lists the keys");
}

bool is_integer_key(const Config& config, const std::string& key) {
  return std::holds_alternative<std::int64_t>(config.get(key));
}

void check_numeric(const Config& config, const std::string& key, const std::string& option,
                   const std::string& fix) {
  if (std::holds_alternative<std::string>(config.get(key)))
    throw std::invalid_argument(option + ": " + key + " = \"" + config.text(key) +
                                "\" is not a number; " + fix);
}

// The text a number is run with: integer keys rounded, others exactly (shortest round trip).
std::string number_text(const Config& config, const std::string& key, double value) {
  if (is_integer_key(config, key)) return std::to_string(std::llround(value));
  return format_double(value);
}

StudyTie parse_tie(const Config& config, const std::string& tie,
                   const std::vector<std::string>& keys) {
  const std::string option = "--tie " + tie;
  const std::string form =
      "; give --tie A=B or --tie A=F*B (A follows F times B), e.g. --tie "
      "links.l4.I_mm4=links.l2.I_mm4";
  const auto eq = tie.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == tie.size())
    throw std::invalid_argument(option + ": expected A=B or A=F*B" + form);
  StudyTie t;
  t.key = tie.substr(0, eq);
  std::string rhs = tie.substr(eq + 1);
  if (const auto star = rhs.find('*'); star != std::string::npos) {
    const std::string f = rhs.substr(0, star);
    if (!parse_double(f, t.factor))
      throw std::invalid_argument(option + ": the factor \"" + f + "\" is not a finite number" +
                                  form);
    rhs = rhs.substr(star + 1);
  }
  t.source = rhs;
  check_known(config, t.key, option);
  check_known(config, t.source, option);
  const std::string fix = "a tie sets numbers only";
  check_numeric(config, t.key, option, fix);
  check_numeric(config, t.source, option, fix);
  if (t.key == t.source)
    throw std::invalid_argument(option + ": a key cannot follow itself" + form);
  if (std::find(keys.begin(), keys.end(), t.key) != keys.end())
    throw std::invalid_argument(option + ": " + t.key +
                                " is already varied or tied; a key follows one rule, drop "
                                "its --param or its other --tie");
  return t;
}

void parse_range(const std::string& range, const std::string& key, double& a, double& b) {
  const auto parts = split(range, ':');
  if (parts.size() != 2 || !parse_double(parts[0], a) || !parse_double(parts[1], b) || !(a < b))
    throw std::invalid_argument(
        "--range " + range + " (--param " + key +
        "): expected A:B with finite numbers A < B, e.g. --range 1000:3000");
}

}  // namespace

StudyDesign study_design(const Config& config, const StudyDesignSpec& spec) {
  if (spec.params.empty())
    throw std::invalid_argument(
        "--param: no key to study; give --param KEY --values a,b,c (repeatable: a full "
        "factorial) or --param KEY --range A:B with --samples N");
  const bool ranged = std::any_of(spec.params.begin(), spec.params.end(),
                                  [](const StudyParamSpec& p) { return !p.range.empty(); });
  StudyDesign d;
  for (const auto& p : spec.params) {
    if (std::find(d.keys.begin(), d.keys.end(), p.key) != d.keys.end())
      throw std::invalid_argument("--param " + p.key +
                                  ": given twice; give each key once, with all its values");
    d.keys.push_back(p.key);
  }
  d.keys.clear();
  const bool single = spec.params.size() == 1 && !ranged && spec.ties.empty() && spec.samples < 0 &&
                      spec.design.empty() && !spec.seed_given;
  if (single) {
    const auto& p = spec.params[0];
    return single_key_design(p.key, study_values(config, p.key, p.values, p.scale),
                             !p.scale.empty());
  }
  for (const auto& p : spec.params) {
    const int given = !p.values.empty() + !p.scale.empty() + !p.range.empty();
    if (given != 1)
      throw std::invalid_argument("--param " + p.key +
                                  ": give exactly one of --values a,b,c, --scale A:B:N or "
                                  "--range A:B right after it, e.g. --param " +
                                  p.key + " --values 1,2");
  }
  if (ranged) {
    for (const auto& p : spec.params)
      if (p.range.empty())
        throw std::invalid_argument(
            "--param " + p.key +
            ": --values/--scale cannot be mixed with --range in one study; "
            "give every key a --range (a sampled design) or every key --values (a factorial)");
    if (spec.samples < 0)
      throw std::invalid_argument(
          "--range: give the number of design points with --samples N, "
          "e.g. --samples 16");
    if (spec.samples < 1 || spec.samples > 100000)
      throw std::invalid_argument("--samples " + std::to_string(spec.samples) +
                                  ": expected a whole count from 1 to 100000, e.g. --samples 16");
    d.kind = spec.design.empty() ? "lhs" : spec.design;
    if (d.kind != "lhs" && d.kind != "sobol")
      throw std::invalid_argument("--design " + spec.design +
                                  ": expected lhs (Latin hypercube) or sobol");
    if (d.kind == "sobol" && spec.params.size() > sobol_max_dims())
      throw std::invalid_argument("--design sobol: " + std::to_string(spec.params.size()) +
                                  " keys, at most " + std::to_string(sobol_max_dims()) +
                                  " are tabulated; use --design lhs");
    if (d.kind == "sobol" && spec.seed_given)
      throw std::invalid_argument(
          "--seed: the Sobol sequence here is not scrambled and takes no seed; drop --seed, or "
          "use --design lhs");
    d.samples = spec.samples;
    d.seed = spec.seed;
  } else {
    if (spec.samples >= 0 || !spec.design.empty() || spec.seed_given)
      throw std::invalid_argument(
          std::string(spec.samples >= 0      ? "--samples"
                      : !spec.design.empty() ? "--design"
                                             : "--seed") +
          ": only with --range A:B keys (a sampled design); a --values design runs every "
          "combination");
    d.kind = "factorial";
  }
  // The varied keys, and their levels or ranges.
  std::vector<std::vector<StudyValue>> levels;
  for (const auto& p : spec.params) {
    const std::string option = "--param " + p.key;
    check_known(config, p.key, option);
    if (ranged) {
      double a = 0, b = 0;
      parse_range(p.range, p.key, a, b);
      check_numeric(config, p.key, "--range " + p.range + " (" + option + ")",
                    "sample it with --values instead");
      d.ranges.push_back({a, b});
    } else {
      levels.push_back(study_values(config, p.key, p.values, p.scale));
      d.levels.push_back(levels.back().size());
    }
    d.keys.push_back(p.key);
  }
  d.varied = d.keys.size();
  for (const auto& tie : spec.ties) {
    d.ties.push_back(parse_tie(config, tie, d.keys));
    d.tie_text.push_back(tie);
    d.keys.push_back(d.ties.back().key);
  }
  // The points' varied values.
  std::vector<std::vector<std::string>> texts;
  std::vector<std::vector<double>> numbers;
  if (ranged) {
    const auto unit = d.kind == "lhs"
                          ? latin_hypercube(static_cast<std::size_t>(d.samples), d.varied, d.seed)
                          : sobol_points(static_cast<std::size_t>(d.samples), d.varied);
    for (const auto& u : unit) {
      std::vector<std::string> t;
      for (std::size_t k = 0; k < d.varied; ++k)
        t.push_back(number_text(config, d.keys[k],
                                d.ranges[k][0] + u[k] * (d.ranges[k][1] - d.ranges[k][0])));
      texts.push_back(t);
    }
  } else {
    for (const auto& idx : factorial_indices(d.levels)) {
      std::vector<std::string> t;
      for (std::size_t k = 0; k < d.varied; ++k) t.push_back(levels[k][idx[k]].text);
      texts.push_back(t);
    }
  }
  if (texts.empty())
    throw std::invalid_argument("--param: the design has no points; give each key a value");
  // Apply every point, its ties, and check the whole configuration.
  for (std::size_t n = 0; n < texts.size(); ++n) {
    Config c = config;
    StudyPoint pt;
    pt.text = texts[n];
    pt.multiplier = kNaN;
    const auto where = [&] {
      std::string w = "design point " + std::to_string(n + 1) + " (";
      for (std::size_t k = 0; k < pt.text.size(); ++k)
        w += (k ? ", " : "") + d.keys[k] + " = " + pt.text[k];
      return w + ")";
    };
    for (std::size_t k = 0; k < d.varied; ++k) {
      const std::string option =
          ranged ? "--range " + spec.params[k].range + " (--param " + d.keys[k] + ") at " + where()
                 : "--param " + d.keys[k];
      set_as(c, d.keys[k], pt.text[k], option);
    }
    for (std::size_t k = 0; k < d.ties.size(); ++k) {
      const StudyTie& t = d.ties[k];
      const std::string text = number_text(c, t.key, t.factor * c.number(t.source));
      pt.text.push_back(text);
      set_as(c, t.key, text, "--tie " + d.tie_text[k] + " at " + where());
    }
    try {
      (void)settings(c);
    } catch (const ConfigError& e) {
      throw ConfigError(where() + ": " + e.what() +
                        "; change the --values/--range/--tie so that every point is allowed");
    }
    for (const auto& t : pt.text) {
      double x = kNaN;
      if (!parse_double(t, x)) x = kNaN;
      pt.number.push_back(x);
    }
    d.points.push_back(std::move(pt));
  }
  return d;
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
    std::size_t not_certified = 0, failed = 0;
    for (const auto& pose : map.poses) {
      const VariantResult& r = pose.at(ModelKind::Fe, v);
      not_certified += r.computed && !r.certified;
      failed += !r.computed && !r.error.empty();
    }
    m[fe + "not_certified_poses"] = not_certified;
    m[fe + "failed_poses"] = failed;
  }
  return m;
}

namespace {

nlohmann::json design_json(const StudyDesign& d) {
  nlohmann::json j;
  j["kind"] = d.kind;
  j["keys"] = d.keys;
  j["varied"] = d.varied;
  nlohmann::json ties = nlohmann::json::array();
  for (const auto& t : d.ties)
    ties.push_back({{"key", t.key}, {"source", t.source}, {"factor", t.factor}});
  j["ties"] = ties;
  if (d.kind == "factorial") j["levels"] = d.levels;
  if (d.kind == "lhs" || d.kind == "sobol") {
    j["ranges"] = d.ranges;
    j["samples"] = d.samples;
  }
  if (d.kind == "lhs") j["seed"] = d.seed;
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : d.points) points.push_back(p.text);
  j["points"] = points;
  return j;
}

std::string folder_name(const StudyDesign& d, std::size_t k) {
  char folder[40];
  if (d.single_key())
    std::snprintf(folder, sizeof folder, "value_%02zu", k + 1);
  else
    std::snprintf(folder, sizeof folder, "point_%04zu", k + 1);
  return folder;
}

// --resume: the folder must hold this study (design, grid, configuration).
void check_resume(const fs::path& dir, const Config& config, const StudyDesign& d,
                  const StudyOptions& o) {
  const fs::path path = dir / "summary.json";
  if (!fs::exists(path))
    throw std::invalid_argument("--resume: " + path.string() +
                                " does not exist; run without --resume first");
  nlohmann::json s;
  try {
    s = nlohmann::json::parse(read_file(path.string()));
  } catch (const std::exception& e) {
    throw std::invalid_argument("--resume: " + path.string() + " is not a study summary (" +
                                e.what() + "); run without --resume into another --out");
  }
  nlohmann::json values = nlohmann::json::array();
  for (const auto& p : d.points) values.push_back(p.text[0]);
  const bool same_design = d.single_key() ? s.value("key", "") == d.keys[0] &&
                                                s.value("values", nlohmann::json()) == values &&
                                                s.value("mode", "") == d.kind
                                          : s.value("design", nlohmann::json()) == design_json(d);
  const nlohmann::json grid = io::grid_json(o.grid, o.grid_spec);
  if (!same_design || s.value("grid", nlohmann::json()) != grid ||
      s.value("configuration_toml", "") != config.to_toml())
    throw std::invalid_argument("--resume: " + o.out_dir +
                                " holds another study (design, grid or configuration); give the "
                                "same options as the interrupted run, or another --out");
}

// The configuration of design point k.
Config point_config(const Config& config, const StudyDesign& d, std::size_t k) {
  Config c = config;
  for (std::size_t j = 0; j < d.keys.size(); ++j) c.set(d.keys[j], d.points[k].text[j]);
  return c;
}

// Another rank's part of a study: each design point rank 0 hands it mapped in a scratch folder of
// its own, then sent back whole (map.csv, timings.csv, summary.json and the point's metrics);
// nothing is written to --out.
void run_study_elsewhere(const Config& config, const StudyDesign& d, const StudyOptions& o) {
  std::string failures;
  if (!o.ranks->start("", failures))
    throw std::invalid_argument("another rank refused the input; rank 0 says why");
  const fs::path scratch =
      fs::temp_directory_path() / ("stiffmap-rank" + std::to_string(o.ranks->rank()) + "-" +
                                   std::to_string(static_cast<long long>(getpid())));
  try {
    while (!InterruptGuard::requested()) {
      const std::optional<std::size_t> k = o.ranks->take();
      if (!k) break;
      const Config c = point_config(config, d, *k);
      MapOptions mo;
      mo.grid = o.grid;
      mo.grid_spec = o.grid_spec;
      mo.threads = o.threads;
      mo.out_dir = (scratch / folder_name(d, *k)).string();
      mo.progress = false;
      mo.figures = false;
      mo.keep_records = true;
      const MapOutcome r = run_map(c, settings(c), mo);
      if (!r.complete) break;
      const nlohmann::json m =
          study_metrics(r.map, r.summary.value("timing_us", nlohmann::json::object()));
      io::ByteWriter w;
      for (const char* f : {"map.csv", "timings.csv", "summary.json"})
        w.text(read_file((fs::path(mo.out_dir) / f).string()));
      w.text(m.dump());
      o.ranks->send(*k, w.bytes());
      fs::remove_all(mo.out_dir);
    }
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove_all(scratch, ec);
    o.ranks->finish(e.what());
    throw;
  }
  std::error_code ec;
  fs::remove_all(scratch, ec);
  o.ranks->finish("");
}

}  // namespace

StudyOutcome run_study(const Config& config, const StudyOptions& o) {
  const StudyDesign d =
      o.design.points.empty() ? single_key_design(o.key, o.values, o.scaled) : o.design;
  if (d.points.empty()) throw std::invalid_argument("--values/--scale: no values to study");
  const auto t_start = Clock::now();
  const fs::path dir(o.out_dir);
  const int threads = threads_for(o.threads);
  const std::vector<std::string> metrics = metric_columns();
  std::vector<std::string> cols;
  if (d.single_key())
    cols = {"index", "key", "value", "multiplier", "folder"};
  else {
    cols = {"index", "folder"};
    cols.insert(cols.end(), d.keys.begin(), d.keys.end());
  }
  cols.insert(cols.end(), metrics.begin(), metrics.end());

  Ranks* const ranks = o.ranks && o.ranks->size() > 1 ? o.ranks : nullptr;
  {
    MapOptions each;
    each.grid = o.grid;
    each.grid_spec = o.grid_spec;
    each.figures = false;
    each.keep_records = true;
    check_map_memory(each);
    bool reachable = false;
    for (std::size_t k = 0; k < d.points.size() && !reachable; ++k)
      reachable = any_reachable(o.grid, settings(point_config(config, d, k)));
    if (!reachable) refuse_unreachable(o.grid);
  }
  StudyOutcome out;
  out.values = d.points.size();
  if (ranks && !ranks->root()) {
    run_study_elsewhere(config, d, o);
    return out;
  }
  if (o.resume) check_resume(dir, config, d, o);
  if (ranks) {
    std::string failures;
    if (!ranks->start("", failures)) throw std::invalid_argument(failures);
  }
  io::make_output_dir(o.out_dir);
  InterruptGuard guard;
  std::string csv = csv_header(cols) + "\n";
  nlohmann::json rows = nlohmann::json::array();
  // An MPI run: what rank 0 received from the other ranks, and its time writing it.
  std::mutex mutex;
  std::size_t points_elsewhere = 0, bytes_elsewhere = 0;
  double receive_seconds = 0;
  const auto write_files = [&](bool complete) {
    nlohmann::json summary;
    summary["complete"] = complete;
    if (d.single_key()) {
      summary["key"] = d.keys[0];
      summary["mode"] = d.kind;
      summary["base_value"] = config.get(d.keys[0]).index() == 2
                                  ? nlohmann::json(config.text(d.keys[0]))
                                  : nlohmann::json(config.number(d.keys[0]));
      nlohmann::json vals = nlohmann::json::array();
      for (const auto& v : d.points) vals.push_back(v.text[0]);
      summary["values"] = vals;
      summary["values_done"] = out.values_done;
    } else {
      summary["design"] = design_json(d);
      nlohmann::json base = nlohmann::json::object();
      for (const auto& key : d.keys)
        base[key] = config.get(key).index() == 2 ? nlohmann::json(config.text(key))
                                                 : nlohmann::json(config.number(key));
      summary["base_values"] = base;
      summary["points_done"] = out.values_done;
    }
    summary["grid"] = io::grid_json(o.grid, o.grid_spec);
    summary["results"] = rows;
    summary["configuration_toml"] = config.to_toml();
    summary["environment"] = environment(threads);
    summary["run"] = {{"seconds", std::chrono::duration<double>(Clock::now() - t_start).count()}};
    if (ranks)
      summary["run"]["ranks"] = {{"size", ranks->size()},
                                 {"points_from_other_ranks", points_elsewhere},
                                 {"bytes_from_other_ranks", bytes_elsewhere},
                                 {"rank0_receive_seconds", receive_seconds}};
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
        {"*_us_median", "microseconds per pose and variant, median over the poses (map's timing)"},
        {"fe_*_not_certified_poses, fe_*_failed_poses",
         "poses of the point's map whose FE result is not certified, or failed (docs/mesh.md, "
         "\"Certificate\"); its numbers and the errors against them are unverified"}};
    std::size_t not_certified = 0, failed = 0, points = 0;
    for (const auto& row : rows) {
      std::size_t here = 0;
      for (const char* v : {"passive", "no_passive"}) {
        const std::string fe = std::string("fe_") + v + "_";
        const auto count = [&](const std::string& col) {
          return row.contains(col) && row[col].is_number() ? row[col].get<std::size_t>()
                                                           : std::size_t{0};
        };
        not_certified += count(fe + "not_certified_poses");
        failed += count(fe + "failed_poses");
        here += count(fe + "not_certified_poses") + count(fe + "failed_poses");
      }
      points += here > 0;
    }
    summary["fe_certificate"] = {
        {"points_with_uncertified", points}, {"not_certified", not_certified}, {"failed", failed}};
    out.fe_uncertified_points = points;
    write_file_atomically((dir / "study.csv").string(), csv);
    write_file_atomically((dir / "summary.json").string(), summary.dump(2) + "\n");
    return summary;
  };
  // A design point's map into `where` (resumed there when allowed and an earlier run left one):
  // its study.csv line and summary row, or none when the map was interrupted.
  struct PointDone {
    nlohmann::json row;
    std::string line;
  };
  const auto point_done = [&](std::size_t k, const nlohmann::json& m) {
    const StudyPoint& v = d.points[k];
    const std::string folder = folder_name(d, k);
    PointDone p;
    p.line = std::to_string(k + 1) + ",";
    if (d.single_key()) {
      p.row = {{"index", k + 1},
               {"key", d.keys[0]},
               {"value", v.text[0]},
               {"multiplier", json_number(v.multiplier)},
               {"folder", folder}};
      p.line += d.keys[0] + "," + v.text[0] + "," + format_double(v.multiplier) + "," + folder;
    } else {
      p.row = {{"index", k + 1}, {"folder", folder}};
      p.line += folder;
      nlohmann::json point = nlohmann::json::object();
      for (std::size_t j = 0; j < d.keys.size(); ++j) {
        point[d.keys[j]] = v.text[j];
        p.line += "," + v.text[j];
      }
      p.row["point"] = point;
    }
    for (const auto& col : metrics) {
      p.row[col] = m[col];
      p.line += ',';
      if (m[col].is_number()) p.line += format_double(m[col].get<double>());
    }
    return p;
  };
  const auto map_point = [&](std::size_t k, const fs::path& where, bool may_resume,
                             bool progress) -> std::optional<nlohmann::json> {
    const StudyPoint& v = d.points[k];
    const Config c = point_config(config, d, k);
    const Settings s = settings(c);
    if (progress) {
      std::string what;
      for (std::size_t j = 0; j < d.keys.size(); ++j)
        what += (j ? ", " : "") + d.keys[j] + " = " + v.text[j];
      std::fprintf(stderr, "stiffmap study: %s %zu of %zu: %s\n",
                   d.single_key() ? "value" : "design point", k + 1, d.points.size(), what.c_str());
    }
    MapOptions mo;
    mo.grid = o.grid;
    mo.grid_spec = o.grid_spec;
    mo.threads = o.threads;
    mo.out_dir = where.string();
    mo.progress = progress;
    mo.figures = false;
    mo.keep_records = true;
    if (o.stop) mo.stop = [&](std::size_t) { return o.stop(k); };
    MapOutcome r;
    bool done = false;
    if (may_resume && fs::exists(where / "summary.json")) {
      // An earlier run's map of this point: kept when it reads back checked (map --resume reads
      // and verifies every row before touching the folder), finished when it was cut short.
      mo.resume = true;
      try {
        r = run_map(c, s, mo);
        done = true;
      } catch (const std::exception& e) {
        if (progress)
          std::fprintf(stderr, "stiffmap study: %s is not reusable (%s); computing it again\n",
                       folder_name(d, k).c_str(), e.what());
        mo.resume = false;
      }
    }
    if (!done) r = run_map(c, s, mo);
    if (!r.complete) return std::nullopt;
    return study_metrics(r.map, r.summary.value("timing_us", nlohmann::json::object()));
  };
  // study.csv and summary.json are rewritten whole: every point's would make a study of N points
  // write O(N^2) bytes, so at most every 2 s (a resumed study re-reads the points' folders).
  auto last_write = Clock::now();
  const auto add_point = [&](const PointDone& p) {
    csv += p.line + "\n";
    rows.push_back(p.row);
    ++out.values_done;
    if (out.values_done < d.points.size() &&
        std::chrono::duration<double>(Clock::now() - last_write).count() >= 2) {
      write_files(false);
      last_write = Clock::now();
    }
  };

  if (!ranks) {
    write_files(false);
    for (std::size_t k = 0; k < d.points.size(); ++k) {
      if (InterruptGuard::requested() || (o.stop && o.stop(k))) {
        out.interrupted = true;
        break;
      }
      const auto m = map_point(k, dir / folder_name(d, k), o.resume, o.progress);
      if (!m) {
        out.interrupted = true;
        break;
      }
      add_point(point_done(k, *m));
    }
  } else {
    write_files(false);
    // Points finished out of order (on any rank), added to study.csv in design order.
    std::map<std::size_t, PointDone> ready;
    const auto finished = [&](std::size_t k, PointDone p) {
      std::lock_guard lock(mutex);
      ready.emplace(k, std::move(p));
      while (!ready.empty() && ready.begin()->first == out.values_done) {
        add_point(ready.begin()->second);
        ready.erase(ready.begin());
      }
    };
    // A finished map folder of an earlier run is checked here; the others are handed out.
    std::vector<std::size_t> kept, todo;
    for (std::size_t k = 0; k < d.points.size(); ++k) {
      bool complete = false;
      if (o.resume) {
        try {
          complete = read_map_manifest((dir / folder_name(d, k)).string()).complete;
        } catch (const std::exception&) {
        }
      }
      (complete ? kept : todo).push_back(k);
    }
    const auto stop_now = [&] { return InterruptGuard::requested() || (o.stop && o.stop(0)); };
    ranks->serve(
        todo,
        [&](std::size_t k, std::string&& bytes) {
          if (k >= d.points.size())
            throw std::runtime_error("another rank sent design point " + std::to_string(k));
          const auto t0 = Clock::now();
          io::ByteReader r(bytes);
          const std::string map_csv = r.text(), timings_csv = r.text(), summary = r.text();
          const nlohmann::json m = nlohmann::json::parse(r.text());
          const fs::path where = dir / folder_name(d, k);
          fs::create_directories(where);
          fs::remove(where / "summary.json");
          // Only the manifest, last, is synced: an fsync a file is what limits rank 0 (9 ms a
          // default point here, docs/cluster.md); after a power loss --resume reads every row
          // back and maps a damaged point again.
          write_file_atomically((where / "map.csv").string(), map_csv, false);
          write_file_atomically((where / "timings.csv").string(), timings_csv, false);
          write_file_atomically((where / "summary.json").string(), summary);
          finished(k, point_done(k, m));
          {
            std::lock_guard lock(mutex);
            receive_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
            bytes_elsewhere += bytes.size();
            ++points_elsewhere;
          }
          if (o.progress)
            std::fprintf(stderr, "stiffmap study: design point %zu of %zu done by another rank\n",
                         k + 1, d.points.size());
        },
        stop_now);
    std::string failures;
    try {
      for (std::size_t k : kept) {
        const auto m = map_point(k, dir / folder_name(d, k), true, o.progress);
        if (!m) break;
        finished(k, point_done(k, *m));
      }
      while (!stop_now() && !ranks->failed()) {
        const std::optional<std::size_t> k = ranks->take();
        if (!k) break;
        const auto m = map_point(*k, dir / folder_name(d, *k), o.resume, o.progress);
        if (!m) break;
        finished(*k, point_done(*k, *m));
      }
    } catch (const std::exception& e) {
      failures = ranks->finish("");
      throw std::runtime_error(e.what() + (failures.empty() ? "" : "\n" + failures));
    }
    failures = ranks->finish("");
    if (!failures.empty()) {
      write_files(false);
      throw std::runtime_error(failures);
    }
    out.interrupted = out.values_done < d.points.size();
  }
  out.complete = out.values_done == d.points.size();
  out.interrupted = out.interrupted || InterruptGuard::requested();
  out.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  nlohmann::json summary = write_files(out.complete);
  out.files.push_back((dir / "study.csv").string());
  out.files.push_back((dir / "summary.json").string());
  // An earlier run's figures would not match these files.
  for (const char* f : {"study.png", "study_pairs.png"}) fs::remove(dir / f);
  if (out.complete && o.figures && !rows.empty()) {
    plots::StudyDesignAxes axes;
    axes.keys = d.keys;
    axes.varied = d.varied;
    axes.factorial = d.kind == "factorial" || d.single_key();
    axes.scaled = d.kind == "scale";
    axes.levels = d.levels;
    axes.poses = o.grid.size();
    for (const auto& p : d.points) axes.values.push_back(p.number);
    for (auto& f : plots::write_study_figures(dir.string(), axes, rows)) out.files.push_back(f);
  }
  out.summary = std::move(summary);
  return out;
}

}  // namespace stiffmap::jobs
