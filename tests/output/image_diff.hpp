#pragma once
// Pixel difference statistics of two renders of one scene (the CPU rasteriser against GL).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "output/image.hpp"

namespace image_diff {

struct Stats {
  long pixels = 0;
  long over_two = 0;  // pixels whose largest channel difference exceeds 2 levels
  int worst = 0;      // largest channel difference
};

inline Stats compare(const stiffmap::output::Image& a, const stiffmap::output::Image& b) {
  Stats s;
  s.pixels = static_cast<long>(a.width) * a.height;
  for (long i = 0; i < s.pixels; ++i) {
    int m = 0;
    for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(a.rgba[4 * i + c] - b.rgba[4 * i + c]));
    s.worst = std::max(s.worst, m);
    if (m > 2) ++s.over_two;
  }
  return s;
}

// The same picture up to anti-aliasing: colours within 2 levels (rounding of colour lookups and
// blends) but at a few edge pixels, which differ by at most one of their four samples (a sample
// exactly on an edge, decided by another rounding of the vertex).
inline void expect_equivalent(const stiffmap::output::Image& cpu,
                              const stiffmap::output::Image& gl) {
  ASSERT_EQ(cpu.width, gl.width);
  ASSERT_EQ(cpu.height, gl.height);
  const Stats s = compare(cpu, gl);
  EXPECT_LE(s.worst, 65);
  EXPECT_LE(s.over_two, s.pixels / 5000) << s.over_two << " of " << s.pixels << " pixels";
}

}  // namespace image_diff
