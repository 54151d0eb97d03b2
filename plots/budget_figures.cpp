#include "plots/budget_figures.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

#include "output/field.hpp"
#include "output/figure.hpp"

namespace stiffmap::plots {
namespace {

namespace fs = std::filesystem;
using compare::BudgetRecord;
using mechanism::Variant;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Quantity {
  const char* key;
  const char* symbol;
  const char* unit;
  double scale;  // SI to the unit shown
};
const Quantity kQuantities[] = {{"f1", "f₁", "Hz", 1},
                                {"f2", "f₂", "Hz", 1},
                                {"f3", "f₃", "Hz", 1},
                                {"dy", "δy", "µm", 1e6},
                                {"ctt", "Cθθ", "µrad/(N·m)", 1e6}};

std::string pose_text(const BudgetRecord& b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%g, %g) mm", b.x_mm, b.y_mm);
  return buf;
}

double total_change(const BudgetRecord& b, const std::string& q) {
  const int vi = static_cast<int>(Variant::Passive);
  const double a = compare::budget_quantity(b.rungs.front()[vi], q),
               z = compare::budget_quantity(b.rungs.back()[vi], q);
  return std::abs(std::log(std::abs(z / a)));
}

output::WaterfallPanel waterfall(const BudgetRecord& b, const Quantity& q,
                                 const std::vector<compare::Rung>& ladder, std::string title) {
  output::WaterfallPanel p;
  p.title = std::move(title);
  p.y.label = std::string(q.symbol) + " (" + q.unit + ")";
  for (std::size_t k = 0; k < ladder.size(); ++k) {
    p.labels.push_back(compare::rung_key(ladder[k]));
    p.values.push_back(
        q.scale * compare::budget_quantity(b.rungs[k][static_cast<int>(Variant::Passive)], q.key));
  }
  p.labels[0] = std::string(compare::rung_key(ladder[0]));
  p.end_label = std::string(compare::rung_key(ladder.back())) + " (end)";
  return p;
}

void budget_figure(const fs::path& path, const compare::Grid& grid,
                   const std::vector<compare::Rung>& ladder,
                   const std::vector<BudgetRecord>& records, const BudgetFigureOptions& o) {
  const std::size_t nx = grid.x_mm.size();
  const BudgetRecord& centre = records[grid.y_mm.size() / 2 * nx + nx / 2];
  output::Figure f;
  f.width = o.width;
  f.height = o.height;
  f.columns = 5;
  f.title =
      "Error budget with the passive chain: each rung relaxes one assumption of the one "
      "before (top: centre pose " +
      pose_text(centre) + "; bottom: where the quantity changes most)";
  std::vector<output::WaterfallPanel> bottom;
  for (const Quantity& q : kQuantities) {
    f.panels.push_back(
        waterfall(centre, q, ladder, std::string(q.symbol) + " at " + pose_text(centre)));
    std::size_t best = records.size();
    double most = -1;
    for (std::size_t k = 0; k < records.size(); ++k) {
      if (records[k].reason != mechanism::Reason::Reachable) continue;
      const double c = total_change(records[k], q.key);
      if (std::isfinite(c) && c > most) {
        most = c;
        best = k;
      }
    }
    if (best < records.size())
      bottom.push_back(waterfall(records[best], q, ladder,
                                 std::string(q.symbol) + " at " + pose_text(records[best])));
    else
      bottom.push_back(waterfall(centre, q, ladder, std::string(q.symbol) + ": no pose"));
  }
  for (auto& p : bottom) f.panels.push_back(std::move(p));
  output::save_figure(f, path);
}

void budget_maps_figure(const fs::path& path, const compare::Grid& grid,
                        const std::vector<compare::Rung>& ladder,
                        const std::vector<BudgetRecord>& records, const BudgetFigureOptions& o) {
  const std::size_t nx = grid.x_mm.size(), ny = grid.y_mm.size();
  std::vector<output::FieldGrid> fields;
  double extreme = 0;
  for (std::size_t k = 1; k <= ladder.size(); ++k) {
    output::FieldGrid g;
    g.x_mm = grid.x_mm;
    g.y_mm = grid.y_mm;
    g.values.assign(nx * ny, kNaN);
    for (std::size_t i = 0; i < records.size(); ++i) {
      const BudgetRecord& b = records[i];
      if (b.reason != mechanism::Reason::Reachable) continue;
      double d;
      if (k < ladder.size()) {
        d = compare::budget_delta(b, k, Variant::Passive, "f1");
      } else {
        const int vi = static_cast<int>(Variant::Passive);
        const double a = compare::budget_quantity(b.rungs.front()[vi], "f1"),
                     z = compare::budget_quantity(b.rungs.back()[vi], "f1");
        d = (z - a) / std::abs(a);
      }
      g.values[i] = 100 * d;
      if (std::isfinite(d) && k < ladder.size()) extreme = std::max(extreme, 100 * std::abs(d));
    }
    fields.push_back(std::move(g));
  }
  if (!(extreme > 0)) extreme = 1;
  output::Figure f;
  f.width = o.width;
  f.height = o.width * 9 / 10;  // two columns of the workspace's wide panels
  f.columns = 2;
  f.title =
      "Error budget: each step's change of f₁ with the passive chain, (rung − rung before) "
      "/ |rung before|, one colour scale for the steps";
  for (std::size_t k = 1; k <= ladder.size(); ++k) {
    output::HeatMapPanel p;
    const bool total = k == ladder.size();
    p.title = total ? std::string("total: ") + compare::rung_key(ladder.front()) + " → " +
                          compare::rung_key(ladder.back()) + " (own scale)"
                    : std::string(compare::rung_key(ladder[k - 1])) + " → " +
                          compare::rung_key(ladder[k]);
    p.field = std::move(fields[k - 1]);
    // Contours from the panel's own range: a small step's pattern shows on the common scale.
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, most = 0;
    for (double v : p.field.values)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        most = std::max(most, std::abs(v));
      }
    if (hi > lo)
      for (double level : output::nice_ticks(lo, hi, 4))
        if (level > lo && level < hi) p.contour_levels.push_back(level);
    char buf[64];
    std::snprintf(buf, sizeof buf, ": max |Δf₁| %.2g %%", most);
    p.title += buf;
    p.quantity = "Δf₁";
    p.unit = "%";
    p.scale.map = output::ColorMapKind::cool_warm;
    if (!total) {
      p.scale.min = -extreme;
      p.scale.max = extreme;
    }
    f.panels.push_back(std::move(p));
  }
  output::save_figure(f, path);
}

}  // namespace

std::vector<std::string> budget_figure_files() { return {"budget.png", "budget_maps.png"}; }

std::vector<std::string> write_budget_figures(const std::string& dir, const compare::Grid& grid,
                                              const std::vector<compare::Rung>& ladder,
                                              const std::vector<BudgetRecord>& records,
                                              const BudgetFigureOptions& o) {
  std::vector<std::string> written;
  const fs::path d(dir);
  if (o.stop && o.stop()) return written;
  budget_figure(d / "budget.png", grid, ladder, records, o);
  written.push_back((d / "budget.png").string());
  if (o.stop && o.stop()) return written;
  budget_maps_figure(d / "budget_maps.png", grid, ladder, records, o);
  written.push_back((d / "budget_maps.png").string());
  return written;
}

}  // namespace stiffmap::plots
