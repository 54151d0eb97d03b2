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

namespace {

jobs::BudgetOptions small_budget(const fs::path& dir) {
  jobs::BudgetOptions o;
  o.grid = compare::make_grid("-200:200,450:650", 0, "4x3");
  o.grid_spec = "test";
  o.threads = 2;
  o.out_dir = dir.string();
  o.progress = false;
  return o;
}

}  // namespace

TEST(BudgetJob, InterruptedThenResumedEqualsUninterrupted) {
  const auto whole = scratch_dir("budget", "whole"), parts = scratch_dir("budget", "parts");
  const io::Config config = io::Config::defaults();
  const auto a = jobs::run_budget(config, io::settings(config), small_budget(whole));
  ASSERT_TRUE(a.complete);
  EXPECT_EQ(a.figures.size(), 2u);
  for (const auto& f : a.figures) EXPECT_GT(fs::file_size(f), 10000u) << f;

  jobs::BudgetOptions o = small_budget(parts);
  o.stop = [](std::size_t done) { return done >= 5; };
  const auto first = jobs::run_budget(config, io::settings(config), o);
  EXPECT_FALSE(first.complete);
  EXPECT_LT(first.poses_written, o.grid.size());
  EXPECT_EQ(first.poses_written % 4, 0u) << "whole grid lines";
  EXPECT_FALSE(fs::exists(parts / "budget.png"));
  EXPECT_EQ(io::parse_csv(io::read_file((parts / "budget.csv").string())).rows.size(),
            first.poses_written);

  o.stop = nullptr;
  o.resume = true;
  const auto second = jobs::run_budget(config, io::settings(config), o);
  ASSERT_TRUE(second.complete);
  EXPECT_EQ(second.poses_computed + first.poses_written, o.grid.size());
  EXPECT_EQ(io::read_file((parts / "budget.csv").string()),
            io::read_file((whole / "budget.csv").string()));
  // The statistics of the lines read back equal those computed in one go.
  EXPECT_EQ(second.summary["steps"], a.summary["steps"]);
  EXPECT_EQ(second.summary["share_of_total"], a.summary["share_of_total"]);
  EXPECT_EQ(second.summary["fe_certificate"], a.summary["fe_certificate"]);
  EXPECT_TRUE(fs::exists(parts / "budget_maps.png"));
  fs::remove_all(whole);
  fs::remove_all(parts);
}

TEST(BudgetJob, ResumeRefusesAnotherLadderOrConfigurationAndDamagedRows) {
  const auto dir = scratch_dir("budget", "refuse");
  io::Config config = io::Config::defaults();
  jobs::BudgetOptions o = small_budget(dir);
  o.figures = false;
  o.threads = 1;
  o.stop = [](std::size_t done) { return done >= 6; };
  ASSERT_EQ(jobs::run_budget(config, io::settings(config), o).poses_written, 4u);
  const std::string csv = io::read_file((dir / "budget.csv").string());
  o.stop = nullptr;
  o.resume = true;
  jobs::BudgetOptions other = o;
  other.ladder = {compare::Rung::LumpedPaper, compare::Rung::Fe};
  EXPECT_THROW(jobs::run_budget(config, io::settings(config), other), std::invalid_argument);
  io::Config edited = config;
  edited.set("material.E_GPa", "70");
  EXPECT_THROW(jobs::run_budget(edited, io::settings(edited), o), std::invalid_argument);
  EXPECT_EQ(io::read_file((dir / "budget.csv").string()), csv) << "refused: nothing touched";

  // A delta cell edited inside the checkpoint: the row no longer follows from its values.
  const std::string key = "delta_fe_cursor_passive_f1_rel";
  const io::CsvTable t = io::parse_csv(csv);
  const int col = t.column(key);
  ASSERT_GE(col, 0);
  std::string damaged = csv;
  const std::size_t row1 = damaged.find('\n') + 1;
  std::size_t at = row1;
  for (int c = 0; c < col; ++c) at = damaged.find(',', at) + 1;
  damaged.insert(at, "9");
  io::write_file_atomically((dir / "budget.csv").string(), damaged);
  try {
    jobs::run_budget(config, io::settings(config), o);
    ADD_FAILURE() << "a damaged row was read back";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("budget.csv line 2"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}
