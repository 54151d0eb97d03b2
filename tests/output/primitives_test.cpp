#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "output/colormap.hpp"
#include "output/field.hpp"
#include "output/font.hpp"

namespace so = stiffmap::output;

TEST(ColorMap, ViridisIsMatplotlibs) {
  EXPECT_EQ(so::viridis().table[0], (so::Rgb{68, 1, 84}));
  EXPECT_EQ(so::viridis().table[128], (so::Rgb{33, 145, 140}));
  EXPECT_EQ(so::viridis().table[255], (so::Rgb{253, 231, 37}));
  EXPECT_EQ(so::viridis().at(0.0), so::viridis().table[0]);
  EXPECT_EQ(so::viridis().at(1.0), so::viridis().table[255]);
  EXPECT_EQ(so::viridis().at(-3.0), so::viridis().table[0]);
}

TEST(ColorMap, CoolWarmIsMorelands) {
  const auto& m = so::cool_warm();
  EXPECT_EQ(m.table[0], (so::Rgb{59, 76, 192}));
  EXPECT_EQ(m.table[255], (so::Rgb{180, 4, 38}));
  // Moreland's published midpoint is (221, 221, 221).
  const so::Rgb mid = m.at(0.5);
  EXPECT_NEAR(mid.r, 221, 3);
  EXPECT_NEAR(mid.g, 221, 3);
  EXPECT_NEAR(mid.b, 221, 3);
  // Lightness rises to the centre then falls: sum of channels as a proxy.
  auto sum = [&](int i) { return m.table[i].r + m.table[i].g + m.table[i].b; };
  EXPECT_LT(sum(0), sum(64));
  EXPECT_LT(sum(64), sum(127));
  EXPECT_GT(sum(128), sum(192));
  EXPECT_GT(sum(192), sum(255));
}

TEST(ColorMap, ParsesNames) {
  EXPECT_EQ(so::color_map_from_name("viridis"), so::ColorMapKind::viridis);
  EXPECT_EQ(so::color_map_from_name("cool-warm"), so::ColorMapKind::cool_warm);
  EXPECT_FALSE(so::color_map_from_name("jet").has_value());
}

TEST(Contours, StraightLineOnARamp) {
  so::FieldGrid g;
  g.x_mm = {0, 10, 20, 30};
  g.y_mm = {0, 5, 10};
  for (double y : g.y_mm) {
    for (double x : g.x_mm) g.values.push_back(x + 0 * y);
  }
  const auto lines = so::contour_lines(g, 14.0);
  ASSERT_EQ(lines.size(), 1u);
  ASSERT_EQ(lines[0].size(), 3u);
  for (const auto& p : lines[0]) EXPECT_NEAR(p.x(), 14.0, 1e-12);
}

TEST(Contours, ClosedLoopAroundAPeakAndNoneInUnreachableCells) {
  so::FieldGrid g;
  for (int i = 0; i <= 40; ++i) {
    g.x_mm.push_back(-20.0 + i);
    g.y_mm.push_back(-20.0 + i);
  }
  for (double y : g.y_mm) {
    for (double x : g.x_mm) g.values.push_back(x * x + y * y);
  }
  auto lines = so::contour_lines(g, 100.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NEAR((lines[0].front() - lines[0].back()).norm(), 0.0, 1e-12);  // closed
  for (const auto& p : lines[0]) EXPECT_NEAR(p.norm(), 10.0, 0.1);
  // Cut the loop with an unreachable column: it opens into one chain (x = 0 cells dropped).
  for (std::size_t j = 0; j < g.ny(); ++j)
    g.values[j * g.nx() + 20] = std::numeric_limits<double>::quiet_NaN();
  lines = so::contour_lines(g, 100.0);
  EXPECT_EQ(lines.size(), 2u);
  for (const auto& line : lines) {
    for (const auto& p : line) EXPECT_GE(std::abs(p.x()), 1.0 - 1e-9);
  }
}

TEST(Ticks, NiceStepsAndLabels) {
  EXPECT_EQ(so::nice_ticks(0, 1, 5),
            (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
  const auto t = so::nice_ticks(-63, 71, 5);
  EXPECT_DOUBLE_EQ(t.front(), -60);
  EXPECT_DOUBLE_EQ(t.back(), 60);
  EXPECT_EQ(so::format_number(-2.5, 0.5), "\u22122.5");
  EXPECT_EQ(so::format_number(40, 20), "40");
  EXPECT_EQ(so::format_number(-0.0, 0.1), "0.0");
  EXPECT_EQ(so::format_number(0.0025, 0.0005), "0.0025");
}

TEST(Font, RasterisesDejaVuWithSuperscripts) {
  const so::TextBitmap& plain = so::rasterize_text("10", 20);
  const so::TextBitmap& sup = so::rasterize_text("10^{3}", 20);
  EXPECT_GT(plain.width, 10);
  EXPECT_GT(sup.width, plain.width);
  int ink = 0;
  for (auto a : plain.alpha) ink += a > 128;
  EXPECT_GT(ink, 20);
  // The superscript's ink starts higher than the digits' (rows counted from the top).
  auto first_ink_row = [](const so::TextBitmap& b, int x0) {
    for (int y = 0; y < b.height; ++y) {
      for (int x = x0; x < b.width; ++x) {
        if (b.alpha[y * b.width + x] > 128) return y;
      }
    }
    return b.height;
  };
  EXPECT_LT(first_ink_row(sup, plain.width) + (sup.baseline - plain.baseline),
            first_ink_row(plain, 0));
  EXPECT_GT(so::rasterize_text("x (mm)", 30).width, so::rasterize_text("x (mm)", 15).width);
}

namespace {

double area(const so::Polyline& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - u.y() * v.x();
  }
  return 0.5 * a;
}

so::FieldGrid unit_cell(double v00, double v10, double v01, double v11) {
  return {{0.0, 1.0}, {0.0, 1.0}, {v00, v10, v01, v11}};
}

}  // namespace

TEST(Boundary, ReachablePartOfACell) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto one = so::reachable_part(unit_cell(1, nan, nan, nan), 0, 0);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_NEAR(area(one[0]), 0.125, 1e-12);  // counter-clockwise, so positive
  auto three = so::reachable_part(unit_cell(1, 1, 1, nan), 0, 0);
  ASSERT_EQ(three.size(), 1u);
  EXPECT_NEAR(area(three[0]), 0.875, 1e-12);
  auto saddle = so::reachable_part(unit_cell(1, nan, nan, 1), 0, 0);
  ASSERT_EQ(saddle.size(), 2u);
  EXPECT_NEAR(area(saddle[0]) + area(saddle[1]), 0.25, 1e-12);
  EXPECT_TRUE(so::reachable_part(unit_cell(nan, nan, nan, nan), 0, 0).empty());
  EXPECT_NEAR(area(so::reachable_part(unit_cell(1, 2, 3, 4), 0, 0).at(0)), 1.0, 1e-12);
}

TEST(Boundary, ContoursReachTheBoundaryOfALinearField) {
  so::FieldGrid g;
  g.x_mm = {0, 10, 20, 30, 40};
  g.y_mm = {0, 10, 20};
  for (double y : g.y_mm) {
    for (double x : g.x_mm)
      g.values.push_back(x > 35 ? std::numeric_limits<double>::quiet_NaN() : x + 0 * y);
  }
  const so::FieldGrid e = so::extend_to_boundary(g);
  EXPECT_NEAR(e.at(4, 1), 40.0, 1e-12);  // linear extrapolation is exact
  // x = 33 mm lies in the boundary cells (reachable up to 35 mm): plain marching squares skips
  // them, the boundary-aware version draws the line.
  EXPECT_TRUE(so::contour_lines(g, 33.0).empty());
  const auto lines = so::contour_lines_to_boundary(g, 33.0);
  ASSERT_EQ(lines.size(), 1u);
  for (const auto& p : lines[0]) EXPECT_NEAR(p.x(), 33.0, 1e-9);
  EXPECT_NEAR(lines[0].front().y(), 0.0, 1e-9);
  EXPECT_NEAR(lines[0].back().y(), 20.0, 1e-9);
  // Beyond the midpoint cut nothing is drawn.
  EXPECT_TRUE(so::contour_lines_to_boundary(g, 37.0).empty());
}

TEST(Primitives, TicksEndForRangesWithoutAFiniteScale) {
  EXPECT_TRUE(so::nice_ticks(0, std::numeric_limits<double>::infinity(), 5).empty());
  EXPECT_TRUE(so::nice_ticks(-1e308, 1e308, 5).empty()) << "the span overflows to inf";
  EXPECT_LE(so::nice_ticks(1e308, std::nextafter(1e308, std::numeric_limits<double>::infinity()), 5).size(), 60u);
}
