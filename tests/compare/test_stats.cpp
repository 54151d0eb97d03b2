#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "compare/stats.hpp"

using namespace stiffmap::compare;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST(Stats, MedianLeavesOutNonFiniteValues) {
  EXPECT_EQ(median({3, 1, 2}), 2);
  EXPECT_EQ(median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(median({kNaN, 5, kInf, 1, -kInf}), 3);
  EXPECT_TRUE(std::isnan(median({})));
  EXPECT_TRUE(std::isnan(median({kNaN, kInf})));
}

TEST(Stats, AccumulatorMatchesItsDefinitions) {
  Accumulator a;
  EXPECT_TRUE(std::isnan(a.mean()));
  const double v[] = {0.5, -2, kNaN, 1, 2, kInf};
  for (std::size_t k = 0; k < 6; ++k) a.add(v[k], k);
  EXPECT_EQ(a.count, 4u);
  EXPECT_EQ(a.max_abs, 2);
  EXPECT_EQ(a.max_signed, -2) << "the first of equal |values| is kept";
  EXPECT_EQ(a.max_at, 1u);
  EXPECT_DOUBLE_EQ(a.mean(), 1.5 / 4);
  EXPECT_DOUBLE_EQ(a.rms(), std::sqrt((0.25 + 4 + 1 + 4) / 4));
}
