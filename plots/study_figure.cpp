#include "plots/study_figure.hpp"

#include <cmath>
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

}  // namespace stiffmap::plots
