#include "plots/study_figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "output/figure.hpp"

namespace stiffmap::plots {
namespace {
namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kVariants[2] = {"passive", "no_passive"};
}  // namespace

std::vector<std::string> write_study_figure(const std::string& dir, const StudyAxis& o,
                                            const nlohmann::json& rows) {
  using output::Axis;
  using output::LineChartPanel;
  using output::LineSeries;
  bool numeric = true;
  for (double v : o.values) numeric = numeric && std::isfinite(v);
  const bool log_x = o.scaled && numeric;
  std::vector<double> x;
  for (std::size_t k = 0; k < rows.size(); ++k)
    x.push_back(numeric ? o.values[k] : static_cast<double>(k + 1));
  const std::string xlabel = numeric ? o.key : o.key + " (value number, see study.csv)";
  auto get = [](const nlohmann::json& r, const std::string& c) {
    return r.contains(c) && r[c].is_number() ? r[c].get<double>() : kNaN;
  };
  const output::Rgb colors[6] = {{0, 114, 178},   {213, 94, 0},  {0, 158, 115},
                                 {204, 121, 167}, {230, 159, 0}, {86, 180, 233}};
  const output::Marker markers[3] = {output::Marker::circle, output::Marker::square,
                                     output::Marker::triangle};
  const char* vshort[2] = {"passive chain", "no passive chain"};
  auto series = [&](const std::string& label, const std::string& col, int color, int vi,
                    int marker) {
    LineSeries s;
    s.label = label;
    s.color = colors[color];
    s.marker = markers[marker];
    s.dashed = vi == 1;
    s.x = x;
    for (const auto& r : rows) s.y.push_back(get(r, col));
    return s;
  };
  LineChartPanel freq, err, defl, local, ratio, cost;
  const Axis ax{xlabel, log_x, {}, {}};
  freq.title = "(a) f1, median over poses";
  freq.x = ax;
  freq.y = Axis{"f1 (Hz)", log_x, {}, {}};
  err.title = "(b) lumped frequencies against FE, worst pose";
  err.x = ax;
  err.y = Axis{"max over poses of |relative error|", true, 1e-4, 10.0};
  defl.title = "(c) lumped deflection against FE, worst pose";
  defl.x = ax;
  defl.y = Axis{"max over poses of |relative error|", true, {}, {}};
  local.title = "(d) poses whose lowest FE mode is a local one";
  local.x = ax;
  local.y = Axis{"fraction of poses", false, 0.0, 1.0};
  ratio.title = "(e) lowest local FE mode over the FE f1";
  ratio.x = ax;
  ratio.y = Axis{"min over poses of f_local / f1 (ratio)", true, {}, {}};
  cost.title = "(f) cost, median over poses";
  cost.x = ax;
  cost.y = Axis{"time per pose and variant (µs)", true, 0.1, 1e4};
  for (int vi = 0; vi < 2; ++vi) {
    const std::string v = kVariants[vi];
    freq.series.push_back(
        series(std::string("FE, ") + vshort[vi], "fe_" + v + "_f1_median_hz", vi * 3, vi, 0));
    freq.series.push_back(series(std::string("lumped, ") + vshort[vi],
                                 "lumped_" + v + "_f1_median_hz", vi * 3 + 1, vi, 1));
    for (int k = 0; k < 2; ++k) {
      const std::string q = "f" + std::to_string(k + 1);
      err.series.push_back(
          series(q + ", " + vshort[vi], "err_" + v + "_" + q + "_max_abs_rel", k + 3 * vi, vi, k));
    }
    defl.series.push_back(
        series(vshort[vi], "err_" + v + "_deflection_max_abs_rel", vi * 3, vi, 0));
    local.series.push_back(series(vshort[vi], "fe_" + v + "_local_first_frac", vi * 3, vi, 0));
    ratio.series.push_back(
        series(vshort[vi], "fe_" + v + "_min_local_over_f1_ratio", vi * 3, vi, 0));
    cost.series.push_back(
        series(std::string("FE, ") + vshort[vi], "fe_" + v + "_us_median", vi * 3, vi, 0));
    cost.series.push_back(series(std::string("lumped, ") + vshort[vi], "lumped_" + v + "_us_median",
                                 vi * 3 + 1, vi, 1));
  }
  // Headroom above the data for the legend.
  double top = 1;
  for (const auto& sr : ratio.series)
    for (double y : sr.y)
      if (std::isfinite(y)) top = std::max(top, y);
  ratio.y.max = std::pow(10.0, std::ceil(std::log10(top)) + 1);
  LineSeries one;
  one.label = "f_local = f1";
  one.color = output::Rgb{90, 90, 90};
  one.marker = output::Marker::none;
  one.dashed = true;
  one.x = {x.front(), x.back()};
  one.y = {1.0, 1.0};
  ratio.series.push_back(one);
  output::Figure f;
  f.width = 2400;
  f.height = 1400;
  f.columns = 3;
  f.font_scale = 0.85;
  f.title = "Study of " + o.key + " over " + std::to_string(o.poses) + " poses";
  f.panels = {freq, err, defl, local, ratio, cost};
  const auto p = fs::path(dir) / "study.png";
  output::save_figure(f, p);
  return {p.string()};
}

namespace {

double metric(const nlohmann::json& r, const std::string& c) {
  return r.contains(c) && r[c].is_number() ? r[c].get<double>() : kNaN;
}

struct Metric {
  const char* column;
  const char* title;
  const char* label;
  bool log;
};
// The passive chain's headline metrics (study.csv has both variants).
const Metric kMetrics[] = {
    {"fe_passive_f1_median_hz", "FE f1, median over poses", "f1 (Hz)", false},
    {"err_passive_f1_max_abs_rel", "lumped f1 against FE, worst pose",
     "max |relative error| (ratio)", true},
    {"err_passive_deflection_max_abs_rel", "lumped deflection against FE, worst pose",
     "max |relative error| (ratio)", true},
    {"fe_passive_local_first_frac", "poses whose lowest FE mode is local", "fraction of poses",
     false},
    {"fe_passive_min_local_over_f1_ratio", "lowest local FE mode over FE f1",
     "min f_local / f1 (ratio)", true},
    {"fe_passive_us_median", "FE cost, median over poses", "µs per pose", true},
};

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// Logarithmic when every value is positive and they span a decade or more.
bool log_axis(const std::vector<double>& v) {
  if (v.empty() || !all_finite(v)) return false;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *lo > 0 && *hi >= 10 * *lo;
}

// study.png of two keys: the six metrics' panels in two rows.
std::string six_panel_study(const std::string& dir, std::string title,
                            std::vector<output::Panel> panels) {
  output::Figure f;
  f.width = 2400;
  f.height = 1400;
  f.columns = 3;
  f.font_scale = 0.85;
  f.title = std::move(title);
  f.panels = std::move(panels);
  const auto path = fs::path(dir) / "study.png";
  output::save_figure(f, path);
  return path.string();
}

bool all_finite_values(const StudyDesignAxes& o) {
  for (const auto& v : o.values)
    if (v.size() < 2 || !std::isfinite(v[0]) || !std::isfinite(v[1])) return false;
  return true;
}

std::string two_key_lines(const std::string& dir, const StudyDesignAxes& o,
                          const nlohmann::json& rows) {
  using output::Axis;
  using output::LineChartPanel;
  using output::LineSeries;
  const std::size_t n1 = o.levels[0], n2 = o.levels[1];
  std::vector<double> x1;
  for (std::size_t i = 0; i < n1; ++i) x1.push_back(o.values[i * n2][0]);
  const bool numeric = all_finite(x1);
  if (!numeric)
    for (std::size_t i = 0; i < n1; ++i) x1[i] = static_cast<double>(i + 1);
  const Axis ax{numeric ? o.keys[0] : o.keys[0] + " (level number, see study.csv)",
                numeric && log_axis(x1),
                {},
                {}};
  const output::Marker markers[4] = {output::Marker::circle, output::Marker::square,
                                     output::Marker::triangle, output::Marker::diamond};
  std::vector<output::Panel> panels;
  char letter = 'a';
  for (const Metric& m : kMetrics) {
    LineChartPanel p;
    p.title = std::string("(") + letter++ + ") " + m.title;
    p.x = ax;
    p.y = Axis{m.label, m.log, {}, {}};
    for (std::size_t j = 0; j < n2; ++j) {
      LineSeries s;
      const std::size_t first = j;  // row of (level 0 of key 1, level j of key 2)
      const double v2 = first < o.values.size() ? o.values[first][1] : kNaN;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%g", v2);
      s.label = o.keys[1] + " = " + (std::isfinite(v2) ? std::string(buf) : std::to_string(j + 1));
      s.marker = markers[j % 4];
      s.dashed = j >= 4;
      s.x = x1;
      for (std::size_t i = 0; i < n1; ++i) s.y.push_back(metric(rows[i * n2 + j], m.column));
      p.series.push_back(s);
    }
    panels.push_back(p);
  }
  return six_panel_study(dir,
                         "Study of " + o.keys[0] + " x " + o.keys[1] + " over " +
                             std::to_string(o.poses) + " poses (passive chain)",
                         std::move(panels));
}

// Two sampled keys (Latin hypercube, Sobol): each metric over the plane of the two keys, every
// point of the plane coloured as its nearest design point (in each key's range, scaled to one),
// the design points marked.
std::string two_key_maps(const std::string& dir, const StudyDesignAxes& o,
                         const nlohmann::json& rows) {
  std::vector<double> k1, k2;
  for (const auto& v : o.values) {
    k1.push_back(v[0]);
    k2.push_back(v[1]);
  }
  const auto [a1, b1] = std::minmax_element(k1.begin(), k1.end());
  const auto [a2, b2] = std::minmax_element(k2.begin(), k2.end());
  const double lo1 = *a1, hi1 = *b1 > *a1 ? *b1 : *a1 + 1, lo2 = *a2,
               hi2 = *b2 > *a2 ? *b2 : *a2 + 1;
  constexpr std::size_t kCells = 120;
  output::FieldGrid grid;
  for (std::size_t i = 0; i < kCells; ++i) {
    grid.x_mm.push_back(lo1 + (hi1 - lo1) * static_cast<double>(i) / (kCells - 1));
    grid.y_mm.push_back(lo2 + (hi2 - lo2) * static_cast<double>(i) / (kCells - 1));
  }
  std::vector<std::size_t> nearest(kCells * kCells);
  for (std::size_t iy = 0; iy < kCells; ++iy)
    for (std::size_t ix = 0; ix < kCells; ++ix) {
      double best = 1e300;
      for (std::size_t r = 0; r < rows.size(); ++r) {
        const double dx = (k1[r] - grid.x_mm[ix]) / (hi1 - lo1),
                     dy = (k2[r] - grid.y_mm[iy]) / (hi2 - lo2), d = dx * dx + dy * dy;
        if (d < best) best = d, nearest[iy * kCells + ix] = r;
      }
    }
  std::vector<output::Overlay> marks;
  const double h1 = (hi1 - lo1) / 150, h2 = (hi2 - lo2) / 150;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    output::Overlay m;
    m.points_mm = {{k1[r] - h1, k2[r] - h2},
                   {k1[r] + h1, k2[r] - h2},
                   {k1[r] + h1, k2[r] + h2},
                   {k1[r] - h1, k2[r] + h2}};
    m.closed = true;
    m.color = output::Rgb{0, 0, 0};
    if (r == 0) m.label = "design point";
    marks.push_back(m);
  }
  std::vector<output::Panel> panels;
  char letter = 'a';
  for (const Metric& m : kMetrics) {
    output::HeatMapPanel p;
    p.title = std::string("(") + letter++ + ") " + m.title;
    p.field = grid;
    for (std::size_t c = 0; c < nearest.size(); ++c)
      p.field.values.push_back(metric(rows[nearest[c]], m.column));
    p.quantity = m.label;
    p.draw_boundary = false;
    p.missing_label = "no value";
    p.overlays = marks;
    p.x_label = o.keys[0];
    p.y_label = o.keys[1];
    p.equal_aspect = false;
    panels.push_back(p);
  }
  return six_panel_study(dir,
                         "Study of " + o.keys[0] + " x " + o.keys[1] + ", " +
                             std::to_string(rows.size()) + " design points of " +
                             std::to_string(o.poses) +
                             " poses (passive chain; each colour is the nearest design point's)",
                         std::move(panels));
}

std::string pairs(const std::string& dir, const StudyDesignAxes& o, const nlohmann::json& rows) {
  using output::Axis;
  using output::LineChartPanel;
  using output::LineSeries;
  const Metric* shown[3] = {&kMetrics[1], &kMetrics[0], &kMetrics[4]};
  std::vector<output::Panel> panels;
  for (const Metric* m : shown)
    for (std::size_t k = 0; k < o.varied; ++k) {
      LineChartPanel p;
      p.title = std::string(m->title);
      LineSeries s;
      s.lines = false;
      s.color = output::Rgb{0, 114, 178};
      for (std::size_t r = 0; r < rows.size(); ++r) {
        s.x.push_back(o.values[r][k]);
        s.y.push_back(metric(rows[r], m->column));
      }
      p.x = Axis{o.keys[k], log_axis(s.x), {}, {}};
      p.y = Axis{m->label, m->log, {}, {}};
      p.series.push_back(s);
      panels.push_back(p);
    }
  output::Figure f;
  f.columns = static_cast<int>(o.varied);
  f.width = static_cast<int>(std::min<std::size_t>(8, o.varied)) * 700;
  f.height = 1500;
  f.font_scale = 0.8;
  f.title = "Study over " + std::to_string(o.varied) + " keys, " + std::to_string(rows.size()) +
            " design points of " + std::to_string(o.poses) + " poses (passive chain)";
  f.panels = panels;
  const auto path = fs::path(dir) / "study_pairs.png";
  output::save_figure(f, path);
  return path.string();
}

}  // namespace

std::vector<std::string> write_study_figures(const std::string& dir, const StudyDesignAxes& o,
                                             const nlohmann::json& rows) {
  if (rows.empty()) return {};
  if (o.varied == 1) {
    std::vector<std::size_t> order(rows.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    if (!o.factorial)
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return o.values[a][0] < o.values[b][0];
      });
    StudyAxis axis{o.keys[0], {}, o.scaled, o.poses};
    nlohmann::json sorted = nlohmann::json::array();
    for (std::size_t k : order) {
      axis.values.push_back(o.values[k][0]);
      sorted.push_back(rows[k]);
    }
    return write_study_figure(dir, axis, sorted);
  }
  if (o.varied == 2 && o.factorial && o.levels.size() == 2 &&
      o.levels[0] * o.levels[1] == rows.size())
    return {two_key_lines(dir, o, rows)};
  if (o.varied == 2 && !o.factorial && rows.size() >= 2 && all_finite_values(o))
    return {two_key_maps(dir, o, rows)};
  return {pairs(dir, o, rows)};
}

}  // namespace stiffmap::plots
