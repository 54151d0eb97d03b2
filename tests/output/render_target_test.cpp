#include "output/render_target.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace so = stiffmap::output;

TEST(RenderTarget, DrawsSolidRectangleAtTopLeft) {
  so::Canvas canvas(64, 32);
  canvas.rect(0, 0, 16, 8, so::Color{1, 0, 0, 1});
  const so::Image image = so::render_scene(canvas.scene());
  ASSERT_EQ(image.width, 64);
  ASSERT_EQ(image.height, 32);
  EXPECT_EQ(image.at(2, 2), (so::Rgb{255, 0, 0}));
  EXPECT_EQ(image.at(40, 20), (so::Rgb{255, 255, 255}));
  EXPECT_EQ(image.at(2, 30), (so::Rgb{255, 255, 255}));  // rows are top-down
}

// A run of grid cells drawn as one quad (values filtered from a grid texture) gives the pixels of
// one field_cell per cell, to within two colour levels (the texture filter's float weights, and
// partly covered edge pixels coloured at the run's edge rather than extrapolated).
TEST(RenderTarget, FieldRunMatchesCellByCell) {
  const int nx = 9, ny = 4;
  const double x0 = 3.3, y0 = 2.7, cell_w = 23.4, cell_h = 17.9;
  std::vector<double> value(nx * ny);
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) value[iy * nx + ix] = std::sin(0.9 * ix) * std::cos(1.3 * iy);
  }
  const double lo = -1.1, hi = 0.9;
  const so::ColorMap& map = so::viridis();
  auto px = [&](int ix) { return x0 + ix * cell_w; };
  auto py = [&](int iy) { return y0 + (ny - 1 - iy) * cell_h; };  // row 0 at the bottom
  so::Canvas cells(240, 64);
  for (int iy = 0; iy + 1 < ny; ++iy) {
    for (int ix = 0; ix + 1 < nx; ++ix) {
      const double v[4] = {value[(iy + 1) * nx + ix], value[(iy + 1) * nx + ix + 1],
                           value[iy * nx + ix], value[iy * nx + ix + 1]};
      cells.field_cell(px(ix), py(iy + 1), px(ix + 1), py(iy), v, map, lo, hi);
    }
  }
  so::Canvas runs(240, 64);
  so::ValueGrid grid{nx, ny, {}};
  for (double v : value) grid.t.push_back(static_cast<float>((v - lo) / (hi - lo)));
  const int g = runs.value_grid(grid);
  for (int iy = 0; iy + 1 < ny; ++iy) {
    runs.field_run(px(0), py(iy + 1), px(3), py(iy), g, 0, 3, iy, map);
    runs.field_run(px(3), py(iy + 1), px(nx - 1), py(iy), g, 3, nx - 1, iy, map);
  }
  const so::Image a = so::render_scene(cells.scene());
  const so::Image b = so::render_scene(runs.scene());
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  int worst = 0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    worst = std::max(worst, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
  }
  EXPECT_LE(worst, 2);
  EXPECT_NE(a.at(100, 30), (so::Rgb{255, 255, 255}));  // the field was drawn
}

// The framebuffer is kept at the largest size drawn so far; a smaller scene drawn after a larger
// one (in its corner, clipped batches included) gives the pixels of a fresh target.
TEST(RenderTarget, SmallerSceneAfterALargerOneMatchesAFreshTarget) {
  auto small = [] {
    so::Canvas canvas(90, 40);
    canvas.rect(0, 0, 20, 10, so::Color{1, 0, 0, 1});
    canvas.rect(70, 30, 90, 40, so::Color{0, 0, 1, 1});
    canvas.set_clip(so::ClipRect{10, 0, 80, 40});
    canvas.segment({5, 35}, {85, 5}, so::LineStyle{2.5, {0, 0.5, 0, 1}, {}});
    return canvas.scene();
  };
  so::Canvas large(200, 150);
  large.rect(0, 0, 200, 150, so::Color{0, 1, 0, 1});
  auto fresh = so::make_osmesa_target();
  const so::Image expected = so::render_scene(small(), *fresh);
  auto reused = so::make_osmesa_target();
  so::render_scene(large.scene(), *reused);
  const so::Image got = so::render_scene(small(), *reused);
  ASSERT_EQ(got.width, 90);
  ASSERT_EQ(got.height, 40);
  EXPECT_EQ(got.at(2, 2), (so::Rgb{255, 0, 0}));
  EXPECT_EQ(got.at(88, 38), (so::Rgb{0, 0, 255}));
  EXPECT_TRUE(got.rgba == expected.rgba);
}
