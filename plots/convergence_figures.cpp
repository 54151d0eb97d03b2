#include "plots/convergence_figures.hpp"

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
const char* const kVariantNames[2] = {"passive", "no_passive"};
}  // namespace

std::vector<std::string> write_convergence_figures(const std::string& dir,
                                                   const nlohmann::json& s) {
  using output::Axis;
  using output::LineChartPanel;
  using output::LineSeries;
  const auto& meshes = s.at("meshes");
  if (meshes.size() < 2) return {};
  auto max_abs = [](const nlohmann::json& m, const std::string& col) {
    const auto& e = m["errors"];
    return e.contains(col) && e[col].contains("max_abs") ? e[col]["max_abs"].get<double>() : kNaN;
  };
  auto timing = [](const nlohmann::json& m, const std::string& col) {
    const auto& t = m["timing_us"];
    return t.contains(col) && t[col].is_number() ? t[col].get<double>() : kNaN;
  };
  const int ref = s.at("reference_elements_per_link");
  // FE numbers the solver cannot vouch for are drawn, and the titles say how many.
  std::size_t uncertified = 0;
  const nlohmann::json certificate = s.value("fe_certificate", nlohmann::json::object());
  for (const auto& [variant, counts] : certificate.items())
    uncertified +=
        counts.value("not_certified", std::size_t{0}) + counts.value("failed", std::size_t{0});
  const std::string certificate_note =
      uncertified == 0
          ? ""
          : " — " + std::to_string(uncertified) +
                (uncertified == 1 ? " FE solve not certified" : " FE solves not certified");
  const output::Rgb colors[4] = {{0, 114, 178}, {213, 94, 0}, {0, 158, 115}, {204, 121, 167}};
  const output::Marker markers[2] = {output::Marker::circle, output::Marker::square};
  std::vector<std::string> files;

  auto mesh_list = [&] {
    std::string t;
    for (std::size_t k = 0; k + 1 < meshes.size(); ++k)
      t += (k ? ", " : "") + std::to_string(meshes[k]["elements_per_link"].get<int>());
    return t;
  };
  auto series = [&](const std::string& label, const std::string& col, int color, int vi) {
    LineSeries l;
    l.label = label;
    l.color = colors[color];
    l.marker = markers[vi];
    l.dashed = vi == 1;
    for (const auto& m : meshes) {
      l.x.push_back(m["elements_per_link"].get<double>());
      l.y.push_back(max_abs(m, col));
    }
    return l;
  };
  const char* vshort[2] = {"passive chain", "no passive chain"};
  {
    LineChartPanel fe, lu, co;
    const Axis x{"elements per link", true, {}, {}};
    fe.title = "(a) FE frequencies against " + std::to_string(ref) + " elements per link";
    fe.x = x;
    fe.y = Axis{"max over poses of |relative error|", true, {}, {}};
    lu.title = "(b) lumped frequencies against each FE mesh";
    lu.x = x;
    lu.y = Axis{"max over poses of |relative difference|", true, 1e-4, 1.0};
    co.title = "(c) compliance: round-off only";
    co.x = x;
    co.y = Axis{"max over poses of |relative difference|", true, {}, {}};
    for (int vi = 0; vi < 2; ++vi) {
      const std::string v = kVariantNames[vi];
      for (int i = 1; i <= 2; ++i) {
        const std::string f = "f" + std::to_string(i);
        const std::string label = f + ", " + vshort[vi];
        fe.series.push_back(series(label, "fe_" + v + "_" + f + "_rel", vi * 2 + i - 1, vi));
        lu.series.push_back(series(label, "lumped_" + v + "_" + f + "_rel", vi * 2 + i - 1, vi));
      }
      co.series.push_back(series(std::string("FE vs finest, ") + vshort[vi],
                                 "fe_" + v + "_compliance_rel", vi * 2, vi));
      co.series.push_back(series(std::string("lumped vs mesh, ") + vshort[vi],
                                 "lumped_" + v + "_compliance_rel", vi * 2 + 1, vi));
    }
    output::Figure f;
    f.width = 2400;
    f.height = 850;
    f.columns = 3;
    f.title = "Mesh convergence over " + std::to_string(s.value("poses", 0)) +
              " poses (frequencies: the FE modes paired with lumped f1, f2)" + certificate_note;
    f.panels = {fe, lu, co};
    const auto p = fs::path(dir) / "convergence.png";
    output::save_figure(f, p);
    files.push_back(p.string());
  }
  {
    LineChartPanel panel;
    panel.title = "reference: FE with " + std::to_string(ref) + " elements per link";
    panel.x = Axis{"time per pose and variant (µs, median)", true, {}, {}};
    panel.y = Axis{"max over poses of |relative error of f1|", true, {}, 1.0};
    for (int vi = 0; vi < 2; ++vi) {
      const std::string v = kVariantNames[vi];
      LineSeries fe, lu;
      fe.label = "FE with " + mesh_list() + " elements per link, " + vshort[vi];
      fe.color = colors[vi * 2];
      fe.marker = markers[vi];
      fe.dashed = vi == 1;
      for (std::size_t k = 0; k + 1 < meshes.size(); ++k) {
        fe.x.push_back(timing(meshes[k], "fe_" + v + "_us_median"));
        fe.y.push_back(max_abs(meshes[k], "fe_" + v + "_f1_rel"));
      }
      lu.label = std::string("lumped, ") + vshort[vi];
      lu.color = colors[vi * 2 + 1];
      lu.marker = output::Marker::diamond;
      const auto& last = meshes.back();
      lu.x.push_back(timing(last, "lumped_" + v + "_us_median"));
      lu.y.push_back(max_abs(last, "lumped_" + v + "_f1_rel"));
      panel.series.push_back(fe);
      panel.series.push_back(lu);
    }
    output::Figure f;
    f.width = 1600;
    f.height = 1100;
    f.title = "Accuracy of f1 against cost" + certificate_note;
    f.font_scale = 0.85;
    f.panels = {panel};
    const auto p = fs::path(dir) / "cost_accuracy.png";
    output::save_figure(f, p);
    files.push_back(p.string());
  }
  return files;
}

}  // namespace stiffmap::plots
