#include "output/figure.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include "output/render_target.hpp"
#include "tests/output/synthetic.hpp"

namespace so = stiffmap::output;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

::testing::AssertionResult near_color(so::Rgb got, so::Rgb want, int tol = 3) {
  if (std::abs(got.r - want.r) <= tol && std::abs(got.g - want.g) <= tol &&
      std::abs(got.b - want.b) <= tol) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "got (" << int(got.r) << "," << int(got.g) << "," << int(got.b) << ") want ("
         << int(want.r) << "," << int(want.g) << "," << int(want.b) << ")";
}

so::Rgb pixel(const so::Image& im, Eigen::Vector2d p) {
  return im.at(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())));
}

int dark_pixels(const so::Image& im, const so::ClipRect& r) {
  int n = 0;
  for (int y = std::max(0, r.y0); y < std::min(im.height, r.y1); ++y) {
    for (int x = std::max(0, r.x0); x < std::min(im.width, r.x1); ++x) {
      const so::Rgb c = im.at(x, y);
      if (c.r + c.g + c.b < 3 * 100) ++n;
    }
  }
  return n;
}

// v = x_mm on an 11 × 9 grid over [0, 100] × [0, 80] mm, with the cells of x > 80 mm unreachable.
so::FieldGrid ramp(bool with_hole) {
  so::FieldGrid g;
  for (int i = 0; i <= 10; ++i) g.x_mm.push_back(10.0 * i);
  for (int j = 0; j <= 8; ++j) g.y_mm.push_back(10.0 * j);
  for (double y : g.y_mm) {
    for (double x : g.x_mm) g.values.push_back(with_hole && x > 85 && y > 35 ? kNaN : x);
  }
  (void)g.y_mm;
  return g;
}

so::Figure single(so::HeatMapPanel panel, int w = 800, int h = 600) {
  so::Figure fig;
  fig.width = w;
  fig.height = h;
  fig.panels.push_back(std::move(panel));
  return fig;
}

so::HeatMapPanel ramp_panel(bool with_hole) {
  so::HeatMapPanel p;
  p.title = "Synthetic ramp";
  p.field = ramp(with_hole);
  p.quantity = "stiffness";
  p.unit = "N/mm";
  return p;
}

}  // namespace

TEST(Backend, OsmesaGivesAGl3Context) {
  const std::string d = so::thread_render_target().describe();
  EXPECT_NE(d.find("OSMesa"), std::string::npos) << d;
  EXPECT_GE(so::thread_render_target().glsl_version(), 130);
}

TEST(Png, SizeAsAskedAndRoundTrip) {
  const so::Figure fig = single(ramp_panel(true), 733, 541);
  const so::Image image = so::render_figure(fig);
  const auto dir =
      std::filesystem::path(::testing::TempDir()) / ("png_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "ramp.png";
  so::write_png(image, file);
  const so::Image back = so::read_png(file);
  EXPECT_EQ(back.width, 733);
  EXPECT_EQ(back.height, 541);
  EXPECT_EQ(back.rgba, image.rgba);
  // Written through a temporary name: only the final file remains.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(so::write_png(image, dir / "missing" / "x.png"), std::runtime_error);
}

TEST(HeatMap, PixelAtKnownValueHasTheMapColour) {
  const so::Figure fig = single(ramp_panel(false));
  const so::DrawnFigure drawn = so::draw_figure(fig);
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_DOUBLE_EQ(L.color_lo, 0.0);
  EXPECT_DOUBLE_EQ(L.color_hi, 100.0);
  for (double x : {7.0, 33.0, 50.0, 71.0, 94.0}) {
    const so::Rgb want = so::viridis().at(x / 100.0);
    EXPECT_TRUE(near_color(pixel(image, L.to_pixel({x, 43.0})), want)) << "x = " << x << " mm";
  }
}

TEST(HeatMap, InterpolatesTheValueNotTheColour) {
  // One cell with v = x·y on the unit square: at the centre v = 1/4, whose viridis colour differs
  // clearly from the average of the corner colours.
  so::HeatMapPanel p;
  p.field = {{0.0, 1.0}, {0.0, 1.0}, {0.0, 0.0, 0.0, 1.0}};
  p.quantity = "v";
  p.unit = "1";
  const so::DrawnFigure drawn = so::draw_figure(single(p, 500, 400));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  const so::Rgb centre = pixel(image, L.to_pixel({0.5, 0.5}));
  EXPECT_TRUE(near_color(centre, so::viridis().at(0.25)));
  const so::Rgb a = so::viridis().at(0), b = so::viridis().at(1);
  const so::Rgb blend{static_cast<std::uint8_t>((3 * a.r + b.r) / 4),
                      static_cast<std::uint8_t>((3 * a.g + b.g) / 4),
                      static_cast<std::uint8_t>((3 * a.b + b.b) / 4)};
  EXPECT_FALSE(near_color(centre, blend, 10));
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({0.25, 0.75})), so::viridis().at(0.1875)));
}

TEST(HeatMap, UnreachableCellsAreGrey) {
  const so::DrawnFigure drawn = so::draw_figure(single(ramp_panel(true)));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_EQ(pixel(image, L.to_pixel({95.0, 65.0})), so::kUnreachableGrey);
  EXPECT_EQ(pixel(image, L.to_pixel({95.0, 55.0})), so::kUnreachableGrey);
  // A reachable cell next to them keeps its colour.
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({75.0, 65.0})), so::viridis().at(0.75)));
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({95.0, 15.0})), so::viridis().at(0.95)));
  // The boundary is drawn in black half-way between the last reachable and first unreachable node.
  int black = 0;
  const Eigen::Vector2d a = L.to_pixel({85.0, 60.0});
  for (int dx = -3; dx <= 3; ++dx) {
    const so::Rgb c = image.at(static_cast<int>(a.x()) + dx, static_cast<int>(a.y()));
    if (c.r < 60 && c.g < 60 && c.b < 60) ++black;
  }
  EXPECT_GT(black, 0);
}

TEST(HeatMap, TextWhereTitleAndLabelsGo) {
  const so::DrawnFigure drawn = so::draw_figure(single(ramp_panel(true)));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  for (const so::ClipRect& r : {L.title, L.x_label, L.y_label, L.colorbar_label}) {
    ASSERT_GT(r.x1 - r.x0, 10);
    ASSERT_GT(r.y1 - r.y0, 5);
    EXPECT_GE(r.x0, 0);
    EXPECT_GE(r.y0, 0);
    EXPECT_LE(r.x1, image.width);
    EXPECT_LE(r.y1, image.height);
    const int area = (r.x1 - r.x0) * (r.y1 - r.y0);
    EXPECT_GT(dark_pixels(image, r), area / 20);
  }
  EXPECT_LT(L.title.y1, L.plot.y0);               // above the plot
  EXPECT_GT(L.x_label.y0, L.plot.y1);             // below
  EXPECT_LT(L.y_label.x1, L.plot.x0);             // left
  EXPECT_GT(L.colorbar_label.x0, L.colorbar.x1);  // right of the bar
  // The vertical label reads upwards: taller than wide.
  EXPECT_GT(L.y_label.y1 - L.y_label.y0, L.y_label.x1 - L.y_label.x0);
  // A blank strip between the figure's top edge and the title has no ink.
  EXPECT_EQ(dark_pixels(image, {0, 0, image.width, 3}), 0);
}

TEST(HeatMap, SameInputSameBytes) {
  so::HeatMapPanel p = ramp_panel(true);
  p.auto_contours = 5;
  const so::Figure fig = single(p);
  const auto first = so::encode_png(so::render_figure(fig));
  const auto second = so::encode_png(so::render_figure(fig));
  EXPECT_EQ(first, second);
  // A different size in between must not leave state behind.
  (void)so::render_figure(single(p, 640, 480));
  EXPECT_EQ(so::encode_png(so::render_figure(fig)), first);
}

TEST(HeatMap, ColourBarEndsMatchTheDataRange) {
  so::HeatMapPanel p = ramp_panel(true);
  p.field.values[3] = -20.0;  // data range becomes [-20, 90]: x > 85 mm is partly unreachable
  const so::DrawnFigure drawn = so::draw_figure(single(p));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_DOUBLE_EQ(L.color_lo, -20.0);
  EXPECT_DOUBLE_EQ(L.color_hi, 100.0);
  const int mid = (L.colorbar.x0 + L.colorbar.x1) / 2;
  EXPECT_TRUE(near_color(image.at(mid, L.colorbar.y0 + 1), so::viridis().at(1.0), 4));
  EXPECT_TRUE(near_color(image.at(mid, L.colorbar.y1 - 2), so::viridis().at(0.0), 4));
  EXPECT_TRUE(
      near_color(image.at(mid, (L.colorbar.y0 + L.colorbar.y1) / 2), so::viridis().at(0.5), 4));
}

TEST(HeatMap, DivergingScaleIsCentredOnZero) {
  so::HeatMapPanel p;
  p.field = ramp(false);
  for (double& v : p.field.values) v = v - 30.0;  // [-30, 70]
  p.scale.map = so::ColorMapKind::cool_warm;
  p.quantity = "error";
  p.unit = "%";
  const so::DrawnFigure drawn = so::draw_figure(single(p));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_DOUBLE_EQ(L.color_lo, -70.0);
  EXPECT_DOUBLE_EQ(L.color_hi, 70.0);
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({30.0, 40.0})), so::cool_warm().at(0.5)));
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({65.0, 40.0})), so::cool_warm().at(0.75)));
}

TEST(HeatMap, ExplicitRangeClampsColours) {
  so::HeatMapPanel p = ramp_panel(false);
  p.scale.min = 20;
  p.scale.max = 60;
  const so::DrawnFigure drawn = so::draw_figure(single(p));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({5.0, 40.0})), so::viridis().at(0)));
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({95.0, 40.0})), so::viridis().at(1)));
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({40.0, 40.0})), so::viridis().at(0.5)));
}

TEST(HeatMap, ContoursAreDrawnOnTheirLevel) {
  so::HeatMapPanel p = ramp_panel(false);
  p.contour_levels = {55.0};
  const so::DrawnFigure drawn = so::draw_figure(single(p));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  // Scan a row crossing x = 55 mm away from the label (placed at the line's middle, y = 40 mm).
  const Eigen::Vector2d at = L.to_pixel({55.0, 12.0});
  int darkest_x = -1, darkest = 1000;
  for (int x = static_cast<int>(at.x()) - 15; x <= static_cast<int>(at.x()) + 15; ++x) {
    const so::Rgb c = image.at(x, static_cast<int>(at.y()));
    if (c.r + c.g + c.b < darkest) {
      darkest = c.r + c.g + c.b;
      darkest_x = x;
    }
  }
  EXPECT_LT(darkest, 150);
  EXPECT_NEAR(darkest_x, at.x(), 1.5);
}

TEST(HeatMap, RejectsMismatchedData) {
  so::HeatMapPanel p = ramp_panel(false);
  p.field.values.pop_back();
  EXPECT_THROW(so::draw_figure(single(p)), std::invalid_argument);
  so::HeatMapPanel q = ramp_panel(false);
  std::swap(q.field.x_mm[0], q.field.x_mm[1]);
  EXPECT_THROW(so::draw_figure(single(q)), std::invalid_argument);
}

TEST(Layout, TwoByTwoPanelsFillTheirCells) {
  so::Figure fig;
  fig.width = 1200;
  fig.height = 900;
  fig.columns = 2;
  fig.title = "Four panels";
  for (int k = 0; k < 4; ++k) fig.panels.push_back(ramp_panel(k % 2 == 0));
  const so::DrawnFigure drawn = so::draw_figure(fig);
  ASSERT_EQ(drawn.layout.panels.size(), 4u);
  const auto& P = drawn.layout.panels;
  EXPECT_LT(P[0].plot.x1, P[1].plot.x0);
  EXPECT_LT(P[0].plot.y1, P[2].plot.y0);
  EXPECT_GT(drawn.layout.title.y1, 0);
  EXPECT_LT(drawn.layout.title.y1, P[0].title.y0);
  for (const auto& L : P) {
    // Every element stays inside its own cell.
    for (const so::ClipRect& r : {L.title, L.x_label, L.y_label, L.colorbar_label, L.plot}) {
      EXPECT_GE(r.x0, L.cell.x0);
      EXPECT_LE(r.x1, L.cell.x1);
      EXPECT_GE(r.y0, L.cell.y0);
      EXPECT_LE(r.y1, L.cell.y1);
    }
    // Millimetres are square.
    const double sx = (L.plot.x1 - L.plot.x0) / (L.x_max - L.x_min);
    const double sy = (L.plot.y1 - L.plot.y0) / (L.y_max - L.y_min);
    EXPECT_NEAR(sx, sy, 0.02 * sx);
  }
}

TEST(CategoryMap, CellsTakeTheirCategoryColour) {
  so::Figure fig;
  fig.width = 900;
  fig.height = 650;
  fig.panels.push_back(synthetic::category_panel());
  const so::DrawnFigure drawn = so::draw_figure(fig);
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_EQ(pixel(image, L.to_pixel({0.0, 140.0})), so::qualitative_color(2));    // reachable
  EXPECT_EQ(pixel(image, L.to_pixel({-78.0, 195.0})), so::qualitative_color(5));  // out of reach
  EXPECT_EQ(pixel(image, L.to_pixel({-35.0, 88.0})), so::qualitative_color(1));   // collision
  EXPECT_EQ(pixel(image, L.to_pixel({62.0, 140.0})), so::qualitative_color(3));   // singular
  EXPECT_GT(dark_pixels(image, L.legend), 50);
  EXPECT_TRUE(L.legend.x0 >= L.plot.x1 || L.legend.y0 >= L.plot.y1);  // outside the map
}

TEST(LineChart, LogLogPointsLandOnTheirDecades) {
  so::LineChartPanel p;
  p.title = "Convergence";
  p.x = {"h (mm)", true, {}, {}};
  p.y = {"error (%)", true, {}, {}};
  p.series.push_back({"FE",
                      {1.0, 10.0, 100.0},
                      {1e-3, 1e-2, 1e-1},
                      so::Rgb{200, 0, 0},
                      so::Marker::square,
                      false});
  so::Figure fig;
  fig.width = 800;
  fig.height = 600;
  fig.panels.push_back(p);
  const so::DrawnFigure drawn = so::draw_figure(fig);
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_TRUE(L.log_x && L.log_y);
  const Eigen::Vector2d a = L.to_pixel({1.0, 1e-3}), b = L.to_pixel({10.0, 1e-2}),
                        c = L.to_pixel({100.0, 1e-1});
  EXPECT_NEAR((b - a).norm(), (c - b).norm(), 1e-6);  // equal spacing per decade
  for (const auto& q : {a, b, c}) EXPECT_EQ(pixel(image, q), (so::Rgb{200, 0, 0}));
  // Data never sits on the frame.
  EXPECT_GT(a.x(), L.plot.x0 + 2);
  EXPECT_LT(c.y(), L.plot.y1 - 2);
  EXPECT_GT(dark_pixels(image, L.legend), 20);
  EXPECT_GT(dark_pixels(image, L.x_label), 20);
}

TEST(Mechanism, LinksJointsAndModeShapeAreDrawn) {
  so::MechanismPanel p;
  p.title = "Mode 1";
  p.pose.links = {{{0, 0}, {100, 0}}, {{100, 0}, {100, 80}}};
  p.pose.joints = {{0, 0}, {100, 0}, {100, 80}};
  p.pose.ground = {{0, 0}};
  so::MechanismDrawing moved = p.pose;
  moved.links[1].second = {130, 80};
  p.deformed_pose = moved;
  so::Figure fig;
  fig.width = 800;
  fig.height = 700;
  fig.panels.push_back(p);
  const so::DrawnFigure drawn = so::draw_figure(fig);
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_EQ(pixel(image, L.to_pixel({100, 80})), (so::Rgb{255, 255, 255}));  // joint's white core
  const so::Rgb grey = pixel(image, L.to_pixel({100, 40}));
  EXPECT_TRUE(near_color(grey, {140, 140, 140}, 3));
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({115, 40})), p.deformed_color, 30));
  EXPECT_GT(dark_pixels(image, L.legend), 20);
}

TEST(Mechanism, FeMeshOverlayIsDrawnInItsColour) {
  auto [fe, lumped] = synthetic::mode_panels(0);
  so::Figure fig;
  fig.width = 1000;
  fig.height = 600;
  fig.columns = 2;
  fig.panels = {fe, lumped};
  const so::DrawnFigure drawn = so::draw_figure(fig);
  const so::Image image = so::render_scene(drawn.scene);
  int coloured = 0;
  const so::ClipRect r = drawn.layout.panels[0].plot;
  for (int y = r.y0; y < r.y1; ++y) {
    for (int x = r.x0; x < r.x1; ++x)
      coloured += near_color(image.at(x, y), fe.deformed_color, 20) ? 1 : 0;
  }
  EXPECT_GT(coloured, 200);
  // Paired panels share the view box, so both plots have the same scale.
  const auto& A = drawn.layout.panels[0];
  const auto& B = drawn.layout.panels[1];
  EXPECT_EQ(A.x_min, B.x_min);
  EXPECT_EQ(A.plot.x1 - A.plot.x0, B.plot.x1 - B.plot.x0);
}

TEST(HeatMap, NarrowRangeFarFromZeroKeepsItsContrast) {
  so::HeatMapPanel p = ramp_panel(false);
  // 100000 to 100000.01: in single precision (ulp 0.0078 there) the ramp would be two steps.
  for (double& v : p.field.values) v = 1e5 + 1e-4 * v;
  const so::DrawnFigure drawn = so::draw_figure(single(p));
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({25.0, 40.0})), so::viridis().at(0.25)));
  EXPECT_TRUE(near_color(pixel(image, L.to_pixel({75.0, 40.0})), so::viridis().at(0.75)));
}

TEST(Waterfall, StepsFloatFromTheValueBeforeAndTotalsStandOnTheAxis) {
  so::WaterfallPanel p;
  p.title = "f1";
  p.labels = {"start", "up", "down"};
  p.values = {10, 14, 12};
  p.y.label = "f (Hz)";
  so::Figure fig;
  fig.width = 800;
  fig.height = 600;
  fig.panels.push_back(p);
  const so::DrawnFigure drawn = so::draw_figure(fig);
  const so::Image image = so::render_scene(drawn.scene);
  const so::PanelLayout& L = drawn.layout.panels.at(0);
  // Bar i is centred on x = i; the end bar on x = 3.
  EXPECT_EQ(pixel(image, L.to_pixel({0, 9.5})), p.total) << "start bar from the axis up to 10";
  EXPECT_EQ(pixel(image, L.to_pixel({1, 12})), p.up) << "step 1 floats from 10 to 14";
  EXPECT_NE(pixel(image, L.to_pixel({1, 9})), p.up) << "and not below 10";
  EXPECT_EQ(pixel(image, L.to_pixel({2, 13})), p.down) << "step 2 from 14 down to 12";
  EXPECT_NE(pixel(image, L.to_pixel({2, 11})), p.down);
  EXPECT_EQ(pixel(image, L.to_pixel({3, 9.5})), p.total) << "end bar up to 12";
  EXPECT_NE(pixel(image, L.to_pixel({3, 13})), p.total);
  EXPECT_LE(L.y_min, 10);
  EXPECT_GE(L.y_min, 0) << "a positive quantity's axis does not go below zero";
  p.labels.pop_back();
  fig.panels[0] = p;
  EXPECT_THROW(so::draw_figure(fig), std::invalid_argument);
}
