#include <gtest/gtest.h>

#include <stdexcept>

#include "compare/grid.hpp"

using stiffmap::compare::make_grid;

TEST(Grid, DefaultRegionAndStepGive4141Poses) {
  const auto g = make_grid("-250:250,450:650", 5, "");
  ASSERT_EQ(g.x_mm.size(), 101u);
  ASSERT_EQ(g.y_mm.size(), 41u);
  EXPECT_EQ(g.size(), 4141u);
  EXPECT_EQ(g.x_mm.front(), -250.0);
  EXPECT_EQ(g.x_mm.back(), 250.0);
  EXPECT_EQ(g.y_mm.back(), 650.0);
  EXPECT_DOUBLE_EQ(g.x_mm[50], 0.0);
  EXPECT_EQ(g.x(101), -250.0);  // x runs fastest
  EXPECT_EQ(g.y(101), 455.0);
}

TEST(Grid, ExplicitPointCounts) {
  const auto g = make_grid("-100:100,500:600", 5, "5x3");
  ASSERT_EQ(g.x_mm.size(), 5u);
  EXPECT_EQ(g.x_mm[1], -50.0);
  EXPECT_EQ(g.y_mm[1], 550.0);
  const auto one = make_grid("0:0,550:550", 5, "1x1");
  EXPECT_EQ(one.size(), 1u);
}

TEST(Grid, BadInputNamesTheOption) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message([] { make_grid("-250:250,450:650", 7, ""); }).find("--step"),
            std::string::npos);
  EXPECT_NE(message([] { make_grid("-250;250,450:650", 5, ""); }).find("--region"),
            std::string::npos);
  EXPECT_NE(message([] { make_grid("250:-250,450:650", 5, ""); }).find("--region"),
            std::string::npos);
  EXPECT_NE(message([] { make_grid("-250:250,450:650", 5, "10by4"); }).find("--grid"),
            std::string::npos);
  EXPECT_NE(message([] { make_grid("-250:250,450:650", 0, ""); }).find("--step"),
            std::string::npos);
  EXPECT_NE(message([] { make_grid("-250:250,450:650", 5, "1x4"); }).find("--grid"),
            std::string::npos);
}

TEST(Grid, AStepGivingMillionsOfPointsIsRefused) {
  EXPECT_THROW(make_grid("-250:250,450:650", 1e-300, ""), std::invalid_argument);
  EXPECT_THROW(make_grid("-250:250,450:650", 1e-4, ""), std::invalid_argument);
  EXPECT_EQ(make_grid("-250:250,450:650", 1, "").size(), 501u * 201u);
}

TEST(Grid, MoreThanAHundredMillionPosesOrAMillionAlongAnAxisIsRefused) {
  EXPECT_THROW(make_grid("-250:250,450:650", 1e-3, ""), std::invalid_argument);
  EXPECT_THROW(make_grid("-250:250,450:650", 0, "1000000000x1000000000"), std::invalid_argument);
  EXPECT_THROW(make_grid("-250:250,450:650", 0, "1000001x2"), std::invalid_argument);
  EXPECT_THROW(make_grid("-250:250,450:650", 0, "10001x10000"), std::invalid_argument);
  EXPECT_EQ(make_grid("-250:250,450:650", 0, "10000x10000").size(), 100000000u);
}

TEST(Grid, RegionsWhoseValuesOverflowOrRepeatAreRefused) {
  for (const char* region : {"-1e308:1e308,450:650", "-250:250,-1e308:1e308",
                             "100:100.00000000000003,450:650", "-250:250,550:550.0000000000001"}) {
    SCOPED_TRACE(region);
    try {
      make_grid(region, 0, "5x3");
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--region"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(make_grid("-1e308:1e308,450:650", 5, ""), std::invalid_argument);
  EXPECT_EQ(make_grid("100:100.0001,450:650", 0, "5x3").size(), 15u);
}
