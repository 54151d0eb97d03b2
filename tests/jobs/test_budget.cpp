// `stiffmap budget` over a small grid: its rows agree with the ladder at single poses, each step's
// change follows from the value columns, and the steps' shares of the total change add up to 1.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "io/config.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "jobs/budget.hpp"
#include "scratch.hpp"

namespace fs = std::filesystem;
using namespace stiffmap;

TEST(BudgetJob, StepsFollowFromTheRungsAndSharesAddUpToOne) {
  const auto dir = scratch_dir("budget", "small");
  jobs::BudgetOptions o;
  o.grid = compare::make_grid("-200:200,450:650", 0, "3x2");
  o.grid_spec = "test";
  o.threads = 2;
  o.out_dir = dir.string();
  o.progress = false;
  const io::Config config = io::Config::defaults();
  const auto r = jobs::run_budget(config, io::settings(config), o);
  ASSERT_TRUE(r.complete);
  const io::CsvTable t = io::parse_csv(io::read_file((dir / "budget.csv").string()));
  ASSERT_EQ(t.rows.size(), 6u);
  compare::BudgetEvaluator ev(io::settings(config));
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const auto b = ev.record(o.grid.x(k), o.grid.y(k));
    // The job's evaluator has solved other poses first (reused meshes, other start vectors).
    const double f = b.rungs[4][0].frequencies_hz[0];
    EXPECT_NEAR(t.number(k, t.column("fe_cursor_passive_f1_hz")), f, 1e-9 * f);
    const auto num = [&](const std::string& c) {
      EXPECT_GE(t.column(c), 0) << c;
      return t.number(k, t.column(c));
    };
    const double a = num("fe_passive_f1_hz"), z = num("fe_cursor_passive_f1_hz");
    EXPECT_NEAR(num("delta_fe_cursor_passive_f1_rel"), (z - a) / a, 1e-15);
    const double dy0 = num("fe_platform_no_passive_dy_m"), dy1 = num("fe_shear_no_passive_dy_m");
    EXPECT_NEAR(num("delta_fe_shear_no_passive_dy_rel"), (dy1 - dy0) / std::abs(dy0), 1e-15);
  }
  for (const auto& [key, s] : r.summary["share_of_total"].items()) {
    if (!s["total_mean_log_ratio"].is_number() || s["total_mean_log_ratio"].get<double>() == 0)
      continue;
    double sum = 0;
    for (const auto& [rung, v] : s.items())
      if (rung != "poses" && rung != "total_mean_log_ratio") sum += v.get<double>();
    EXPECT_NEAR(sum, 1.0, 1e-12) << key;
  }
  EXPECT_GT(r.summary["share_of_total"]["passive_f1"]["fe_cursor"].get<double>(), 0.5)
      << "the beam cursor dominates the chain variant's f1 change (issue 12's table)";
  fs::remove_all(dir);
}
