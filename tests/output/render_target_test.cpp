#include "output/render_target.hpp"

#include <gtest/gtest.h>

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
