#include "output/raster.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <thread>
#include <vector>

#include "output/colormap.hpp"
#include "output/figure.hpp"
#include "output/render_target.hpp"
#include "tests/output/image_diff.hpp"
#include "tests/output/synthetic.hpp"

namespace so = stiffmap::output;

namespace {

constexpr so::Color kBlack{0, 0, 0, 1};

int channel_gap(so::Rgb a, so::Rgb b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

// Cells of a smooth field with a diagonal line, a circle, translucent and clipped primitives and
// text: every batch kind and the edge cases of coverage.
so::Scene mixed_scene() {
  so::Canvas c(300, 200, {250, 250, 250});
  const int nx = 12, ny = 7;
  so::ValueGrid grid{nx, ny, {}};
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix)
      grid.t.push_back(static_cast<float>(0.5 + 0.5 * std::sin(0.7 * ix) * std::cos(0.9 * iy)));
  const int g = c.value_grid(grid);
  const double x0 = 10.3, w = 21.7, top = 5.6, h = 23.1;
  for (int iy = 0; iy + 1 < ny; ++iy)
    c.field_run(x0, top + (ny - 2 - iy) * h, x0 + (nx - 1) * w, top + (ny - 1 - iy) * h, g, 0,
                nx - 1, iy, so::viridis());
  const double v[4] = {-1, 0.5, 0.2, 1};
  c.field_cell(250.2, 20.5, 290.7, 80.1, v, so::cool_warm(), -1, 1);
  c.segment({15, 190}, {280, 12}, so::LineStyle{2.2, kBlack, {}});
  c.polyline({{20, 30}, {120, 60}, {60, 150}}, so::LineStyle{3.0, {0.8, 0.1, 0.1, 0.6}, {}});
  c.circle({200, 150}, 17.3, {0, 0.4, 0.9, 1});
  // Clipped on its top and right only: llvmpipe's multisampled scissor lets the samples of the
  // half pixel beyond the box's left and bottom edges through; the CPU clips whole pixels, as GL
  // specifies (TranslucentColourBlendsAndClipHolds).
  c.set_clip(so::ClipRect{100, 100, 160, 140});
  c.rect(100, 90.5, 170.25, 140, {1, 0.5, 0, 0.5});
  c.set_clip(std::nullopt);
  c.text("δx = 12.5 µm", 150, 190, 14, kBlack, so::HAlign::center);
  c.text("y (mm)", 8, 100, 12, kBlack, so::HAlign::center, so::VAlign::top, true);
  return c.scene();
}

}  // namespace

TEST(Raster, MatchesGlOnAMixedScene) {
  const so::Scene scene = mixed_scene();
  image_diff::expect_equivalent(so::raster_scene(scene), so::render_scene(scene));
}

// Four samples a pixel at the standard 4x positions (x offsets 3/8, 7/8, 1/8, 5/8): a rectangle
// ending half-way across a column covers two of them there.
TEST(Raster, PartlyCoveredPixelsAverageTheirSamples) {
  so::Canvas c(20, 10);
  c.rect(2, 0, 10.5, 10, kBlack);
  const so::Image image = so::raster_scene(c.scene());
  EXPECT_EQ(image.at(5, 5), (so::Rgb{0, 0, 0}));
  EXPECT_EQ(image.at(10, 5), (so::Rgb{128, 128, 128}));
  EXPECT_EQ(image.at(11, 5), (so::Rgb{255, 255, 255}));
  EXPECT_EQ(image.at(1, 5), (so::Rgb{255, 255, 255}));
  // Two rectangles meeting on a sample-free line leave no seam.
  so::Canvas d(20, 10);
  d.rect(0, 0, 10.5, 10, kBlack);
  d.rect(10.5, 0, 20, 10, kBlack);
  EXPECT_EQ(so::raster_scene(d.scene()).at(10, 5), (so::Rgb{0, 0, 0}));
}

// A cell of one value has, at every pixel, the colour map's colour of that value.
TEST(Raster, ConstantCellsHaveTheColourMapsColour) {
  for (const so::ColorMap* map : {&so::viridis(), &so::cool_warm()}) {
    for (double t : {0.0, 0.1234, 0.5, 0.77, 1.0}) {
      so::Canvas c(40, 30);
      const double v[4] = {t, t, t, t};
      c.field_cell(3.4, 2.2, 36.9, 27.5, v, *map, 0, 1);
      const so::Image image = so::raster_scene(c.scene());
      for (int y = 4; y < 26; y += 7)
        for (int x = 5; x < 35; x += 9) EXPECT_LE(channel_gap(image.at(x, y), map->at(t)), 1);
    }
  }
}

// A range of zero width in float (1e-50 wide) gives NaN positions on the map: they take its low
// end instead of reading outside the colour table.
TEST(Raster, ARangeOfNoWidthInFloatColoursWithTheLowEnd) {
  for (const double hi : {1e-50, 0.0}) {
    so::Canvas c(40, 30);
    const double v[4] = {0, 0, 0, 0};
    c.field_cell(3.4, 2.2, 36.9, 27.5, v, so::viridis(), 0, hi);
    const so::Image image = so::raster_scene(c.scene());
    EXPECT_LE(channel_gap(image.at(20, 15), so::viridis().at(0)), 1);
  }
}

TEST(Raster, TranslucentColourBlendsAndClipHolds) {
  so::Canvas c(40, 40);
  c.set_clip(so::ClipRect{10, 10, 30, 30});
  c.rect(0, 0, 40, 40, {0, 0, 0, 0.5});
  const so::Image image = so::raster_scene(c.scene());
  EXPECT_LE(channel_gap(image.at(20, 20), {128, 128, 128}), 1);
  EXPECT_EQ(image.at(5, 20), (so::Rgb{255, 255, 255}));
  EXPECT_EQ(image.at(30, 20), (so::Rgb{255, 255, 255}));
  EXPECT_EQ(image.at(20, 9), (so::Rgb{255, 255, 255}));
}

// Buffers are kept per thread: a scene drawn after a larger one with many edges gives the bytes
// of a thread that draws it first.
TEST(Raster, SceneAfterALargerOneMatchesAFreshThread) {
  const so::Scene small = mixed_scene();
  so::Image fresh;
  std::thread([&] { fresh = so::raster_scene(small); }).join();
  so::Canvas large(640, 480);
  for (int i = 0; i < 40; ++i)
    large.segment({3.3 * i, 0}, {640 - 5.1 * i, 480}, so::LineStyle{1.5, kBlack, {}});
  (void)so::raster_scene(large.scene());
  const so::Image again = so::raster_scene(small);
  EXPECT_TRUE(again.rgba == fresh.rgba);
  EXPECT_EQ(again.width, 300);
}

TEST(Raster, RefusesAnEmptyFrame) {
  EXPECT_THROW(so::raster_scene(so::Canvas(0, 10).scene()), std::invalid_argument);
}

TEST(Raster, SaveFigureWritesTheCpuRender) {
  so::Figure fig;
  fig.width = 400;
  fig.height = 300;
  so::HeatMapPanel p;
  p.field = synthetic::workspace_field(21, 17, 1.0, false);
  p.quantity = "δx";
  p.unit = "µm";
  fig.panels.push_back(p);
  const auto path = std::filesystem::temp_directory_path() / "stiffmap_raster_test.png";
  so::save_figure(fig, path, so::Renderer::cpu);
  const so::Image saved = so::read_png(path);
  std::filesystem::remove(path);
  EXPECT_TRUE(saved.rgba == so::render_figure(fig, so::Renderer::cpu).rgba);
}
