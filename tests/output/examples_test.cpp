// Renders one example of every figure primitive; with $STIFFMAP_FIGURE_DIR set the PNGs are kept
// there for a person to look at.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include "output/figure.hpp"
#include "output/render_target.hpp"
#include "tests/output/image_diff.hpp"
#include "tests/output/synthetic.hpp"

namespace so = stiffmap::output;

namespace {

// Each example is drawn by both renderers, which must agree (image_diff.hpp); the CPU one, which
// save_figure uses, is kept.
void keep(const so::Figure& figure, const std::string& name) {
  const so::Image image = so::render_figure(figure, so::Renderer::cpu);
  EXPECT_EQ(image.width, figure.width);
  EXPECT_EQ(image.height, figure.height);
  image_diff::expect_equivalent(image, so::render_figure(figure, so::Renderer::gl));
  if (const char* dir = std::getenv("STIFFMAP_FIGURE_DIR"); dir != nullptr && *dir != '\0') {
    std::filesystem::create_directories(dir);
    so::write_png(image, std::filesystem::path(dir) / name);
  }
}

}  // namespace

TEST(Examples, DeflectionMaps2x2) {
  so::Figure fig;
  fig.title = "Lumped model: deflection under a 10 N load";
  fig.columns = 2;
  const char* names[4] = {"x deflection, with passive chain", "y deflection, with passive chain",
                          "x deflection, without passive chain",
                          "y deflection, without passive chain"};
  for (int k = 0; k < 4; ++k) {
    so::HeatMapPanel p;
    p.title = names[k];
    p.field = synthetic::workspace_field(41, 37, 1.0 + 0.5 * k, k % 2 == 1);
    p.quantity = k % 2 == 0 ? "δ_{x}" : "δ_{y}";
    p.unit = "µm";
    p.auto_contours = 6;
    p.overlays.push_back(
        {synthetic::rectangle(-40, 100, 40, 170), true, {255, 255, 255}, 0, true, ""});
    fig.panels.push_back(p);
  }
  keep(fig, "deflection_2x2.png");
}

TEST(Examples, SignedErrorMap) {
  so::Figure fig;
  fig.width = 900;
  fig.height = 700;
  so::HeatMapPanel p;
  p.title = "First frequency: lumped − FE";
  p.field = synthetic::signed_field(51, 45);
  p.quantity = "relative error";
  p.unit = "%";
  p.scale.map = so::ColorMapKind::cool_warm;
  p.contour_levels = {-4, -2, 0, 2, 4};
  fig.panels.push_back(p);
  keep(fig, "error_map.png");
}

TEST(Examples, WorkspaceCategories) {
  so::Figure fig;
  fig.width = 1000;
  fig.height = 750;
  fig.panels.push_back(synthetic::category_panel());
  keep(fig, "workspace.png");
}

TEST(Examples, ConvergenceAndCost) {
  so::Figure fig;
  fig.width = 1600;
  fig.height = 650;
  fig.columns = 2;
  fig.panels.push_back(synthetic::convergence_panel());
  fig.panels.push_back(synthetic::cost_panel());
  keep(fig, "convergence_cost.png");
}

TEST(Examples, ModeShapes) {
  so::Figure fig;
  fig.width = 1400;
  fig.height = 1200;
  fig.columns = 2;
  fig.title = "Modes at the centre pose";
  for (int mode = 0; mode < 2; ++mode) {
    auto [fe, lumped] = synthetic::mode_panels(mode);
    fig.panels.push_back(fe);
    fig.panels.push_back(lumped);
  }
  keep(fig, "modes.png");
}

TEST(Examples, SmallMagnitudesAndSmallFigure) {
  so::Figure fig;
  fig.width = 640;
  fig.height = 480;
  fig.columns = 2;
  fig.title = "Edge cases";
  so::HeatMapPanel tiny;
  tiny.title = "tiny values";
  tiny.field = synthetic::workspace_field(21, 19, 1e-6, false);
  tiny.quantity = "δ";
  tiny.unit = "mm";
  so::HeatMapPanel narrow;
  narrow.title = "narrow range";
  narrow.field = synthetic::workspace_field(21, 19, 1.0, false);
  for (double& v : narrow.field.values) v = 1234.5 + 0.01 * v;
  narrow.quantity = "f_{1}";
  narrow.unit = "Hz";
  so::HeatMapPanel constant;
  constant.title = "constant";
  constant.field = synthetic::workspace_field(21, 19, 1.0, false);
  for (double& v : constant.field.values) v = std::isfinite(v) ? 3.0 : v;
  constant.quantity = "k";
  constant.unit = "N/mm";
  fig.panels = {tiny, narrow, constant, synthetic::convergence_panel()};
  keep(fig, "edge_cases.png");
}
