#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>

#include "io/columns.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "io/map_folder.hpp"
#include "jobs/map.hpp"
#include "jobs/progress.hpp"
#include "mechanism/kinematics.hpp"
#include "plots/map_figures.hpp"
#include "scratch.hpp"

namespace fs = std::filesystem;
using namespace stiffmap;
using namespace stiffmap::compare;
using namespace stiffmap::io;
using namespace stiffmap::jobs;
using namespace stiffmap::plots;

namespace {

fs::path scratch(const std::string& name) { return scratch_dir("map", name); }

// A small grid that crosses the workspace boundary, so both reachable and unreachable rows occur.
MapOptions small(const fs::path& dir, int threads = 1) {
  MapOptions o;
  o.grid = make_grid("-350:350,350:700", 5, "8x6");
  o.grid_spec = "test";
  o.threads = threads;
  o.out_dir = dir.string();
  o.progress = false;
  o.figures = false;
  return o;
}

struct MapRun {
  CsvTable map, timings;
  nlohmann::json summary;
  std::string map_text;
};

MapRun run(const MapOptions& o) {
  const Config config = Config::defaults();
  run_map(config, settings(config), o);
  MapRun r;
  r.map_text = read_file((fs::path(o.out_dir) / "map.csv").string());
  r.map = parse_csv(r.map_text);
  r.timings = parse_csv(read_file((fs::path(o.out_dir) / "timings.csv").string()));
  r.summary = nlohmann::json::parse(read_file((fs::path(o.out_dir) / "summary.json").string()));
  return r;
}

}  // namespace

TEST(Map, RowsAgreeWithSinglePoseEvaluation) {
  const auto dir = scratch("rows");
  const auto o = small(dir);
  const MapRun r = run(o);
  ASSERT_EQ(r.map.rows.size(), o.grid.size());
  const Config config = Config::defaults();
  const Settings s = settings(config);
  Evaluator ev(s, o.selection);
  mechanism::Model mech(s.mech);
  mechanism::Data data;
  const MapTable table(o.selection, s.fe.modes, s.mech.link[5].length);
  std::size_t reachable = 0;
  for (std::size_t k = 0; k < o.grid.size(); ++k) {
    const double x = o.grid.x(k), y = o.grid.y(k);
    EXPECT_EQ(r.map.number(k, r.map.column("x_mm")), x);
    EXPECT_EQ(r.map.number(k, r.map.column("y_mm")), y);
    const auto reason = mechanism::workspace_check(mech, data, {x * 1e-3, y * 1e-3, 0});
    EXPECT_EQ(r.map.rows[k][r.map.column("reason")], mechanism::to_key(reason)) << x << ", " << y;
    const bool ok = reason == mechanism::Reason::Reachable;
    reachable += ok;
    EXPECT_EQ(r.map.number(k, r.map.column("reachable")), ok ? 1.0 : 0.0);
    const int dy = r.map.column("lumped_passive_dy_m");
    ASSERT_GE(dy, 0);
    if (!ok) {
      EXPECT_TRUE(std::isnan(r.map.number(k, dy))) << "unreachable rows carry empty values";
      continue;
    }
    const PoseResult p = ev.evaluate(x, y);
    const auto expected = parse_csv(table.header() + "\n" + table.row(p));
    for (std::size_t c = 0; c < expected.columns.size(); ++c) {
      const double a = r.map.number(k, static_cast<int>(c)),
                   b = expected.number(0, static_cast<int>(c));
      if (std::isnan(b)) {
        EXPECT_TRUE(std::isnan(a)) << expected.columns[c];
      } else {
        // The map warm-starts its eigen solves along a grid line, this evaluation starts cold:
        // both converge to the solver's tolerance. Mode shares and MACs are fractions of 1.
        const bool fraction = expected.columns[c].find("share") != std::string::npos ||
                              expected.columns[c].find("mac") != std::string::npos;
        EXPECT_NEAR(a, b, fraction ? 1e-6 : 1e-9 * std::abs(b))
            << expected.columns[c] << " at " << x << ", " << y;
      }
    }
    EXPECT_NEAR(r.map.number(k, dy), p.at(ModelKind::Lumped, VariantKind::Passive).deflection(1),
                0);
  }
  EXPECT_GT(reachable, 0u);
  EXPECT_LT(reachable, o.grid.size());
  EXPECT_EQ(r.summary["counts"]["reachable"].get<std::size_t>(), reachable);
}

TEST(Map, ErrorColumnsFollowFromTheValueColumns) {
  const auto dir = scratch("errors");
  const MapRun r = run(small(dir));
  const auto& m = r.map;
  const double L5 = settings(Config::defaults()).mech.link[5].length;
  std::size_t checked = 0;
  for (const std::string v : {"passive", "no_passive"}) {
    auto num = [&](std::size_t k, const std::string& col) {
      const int c = m.column(col);
      EXPECT_GE(c, 0) << col;
      return m.number(k, c);
    };
    const bool passive = v == "passive";
    for (std::size_t k = 0; k < m.rows.size(); ++k) {
      if (num(k, "reachable") != 1) continue;
      ++checked;
      const double f1 = num(k, "fe_" + v + "_f1_hz");
      EXPECT_NEAR(num(k, "err_" + v + "_f1_lowest_rel"),
                  (num(k, "lumped_" + v + "_f1_hz") - f1) / f1, 1e-12);
      for (int i = 1; i <= (passive ? 3 : 2); ++i) {
        const std::string is = std::to_string(i);
        const double j = num(k, "fe_" + v + "_match" + is);
        const double err = num(k, "err_" + v + "_f" + is + "_rel");
        if (std::isnan(j)) {
          EXPECT_TRUE(std::isnan(err)) << "an unpaired lumped mode has no error";
          continue;
        }
        const double fe = num(k, "fe_" + v + "_f" + std::to_string(static_cast<int>(j)) + "_hz");
        EXPECT_NEAR(err, (num(k, "lumped_" + v + "_f" + is + "_hz") - fe) / fe, 1e-12);
      }
      Eigen::Vector3d a(num(k, "lumped_" + v + "_dx_m"), num(k, "lumped_" + v + "_dy_m"), 0);
      Eigen::Vector3d b(num(k, "fe_" + v + "_dx_m"), num(k, "fe_" + v + "_dy_m"), 0);
      if (passive) {
        a(2) = L5 * num(k, "lumped_" + v + "_dtheta_rad");
        b(2) = L5 * num(k, "fe_" + v + "_dtheta_rad");
      }
      const double ref = b.norm();
      EXPECT_NEAR(num(k, "err_" + v + "_dx_rel"), (a(0) - b(0)) / ref, 1e-15);
      EXPECT_NEAR(num(k, "err_" + v + "_dy_rel"), (a(1) - b(1)) / ref, 1e-15);
      EXPECT_NEAR(num(k, "err_" + v + "_deflection_rel"), (a - b).norm() / ref, 1e-15);
      if (passive) {
        EXPECT_NEAR(num(k, "err_" + v + "_dtheta_rel"), (a(2) - b(2)) / ref, 1e-15);
      }
    }
  }
  EXPECT_GT(checked, 0u);
}

TEST(Map, SummaryStatisticsMatchTheCsv) {
  const auto dir = scratch("summary");
  const MapRun r = run(small(dir));
  const auto& m = r.map;
  std::size_t n_err = 0;
  for (std::size_t c = 0; c < m.columns.size(); ++c) {
    if (m.columns[c].rfind("err_", 0) != 0) continue;
    ++n_err;
    double mx = 0, sum = 0, sum2 = 0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < m.rows.size(); ++k) {
      const double v = m.number(k, static_cast<int>(c));
      if (std::isnan(v)) continue;
      mx = std::max(mx, std::abs(v));
      sum += v;
      sum2 += v * v;
      ++n;
    }
    const auto& s = r.summary["errors"][m.columns[c]];
    ASSERT_EQ(s["count"].get<std::size_t>(), n);
    if (!n) continue;
    EXPECT_EQ(s["max_abs"].get<double>(), mx);
    EXPECT_NEAR(s["mean"].get<double>(), sum / n, 1e-15 * std::abs(sum / n) + 1e-300);
    EXPECT_NEAR(s["rms"].get<double>(), std::sqrt(sum2 / n), 1e-15 * std::sqrt(sum2 / n));
  }
  EXPECT_EQ(r.summary["counts"]["poses"].get<std::size_t>(), m.rows.size());
  EXPECT_TRUE(r.summary["complete"].get<bool>());
  EXPECT_TRUE(r.summary.contains("environment"));
  EXPECT_TRUE(r.summary["timing_us"].contains("lumped_passive_us_median"));
}

TEST(Map, OneAndTwoThreadsGiveIdenticalFiles) {
  const auto d1 = scratch("t1"), d2 = scratch("t2");
  const MapRun a = run(small(d1, 1));
  const MapRun b = run(small(d2, 2));
  EXPECT_EQ(a.map_text, b.map_text);
}

TEST(Map, InterruptedThenResumedEqualsUninterrupted) {
  const auto whole = scratch("whole"), parts = scratch("parts");
  const MapRun a = run(small(whole, 2));

  MapOptions o = small(parts, 2);
  o.stop = [](std::size_t done) { return done >= 13; };
  const Config config = Config::defaults();
  const auto first = run_map(config, settings(config), o);
  EXPECT_FALSE(first.complete);
  EXPECT_TRUE(first.interrupted);
  EXPECT_LT(first.poses_written, o.grid.size());
  const auto partial = parse_csv(read_file((parts / "map.csv").string()));
  EXPECT_EQ(partial.rows.size(), first.poses_written) << "finished rows are written";

  o.stop = nullptr;
  o.resume = true;
  const auto second = run_map(config, settings(config), o);
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(second.poses_computed + first.poses_written, o.grid.size());
  EXPECT_EQ(read_file((parts / "map.csv").string()), a.map_text);
}

TEST(Map, ResumeRefusesAnotherConfiguration) {
  const auto dir = scratch("refuse");
  MapOptions o = small(dir);
  o.stop = [](std::size_t done) { return done >= 3; };
  Config config = Config::defaults();
  run_map(config, settings(config), o);
  config.set("material.E_GPa", "70");
  o.stop = nullptr;
  o.resume = true;
  EXPECT_THROW(run_map(config, settings(config), o), std::invalid_argument);
}

TEST(Map, FiguresAreWrittenAgainFromTheFolderReadBack) {
  const auto dir = scratch("figures");
  MapOptions o = small(dir);
  o.grid = make_grid("-200:200,450:650", 5, "21x11");
  o.figures = true;
  const Config config = Config::defaults();
  const auto r = run_map(config, settings(config), o);
  ASSERT_TRUE(r.complete);
  for (const char* f : {"workspace.png", "deflection_lumped.png", "frequency_lumped.png"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  FigureOptions fo;
  fo.width = 800;
  fo.height = 600;
  const auto again = write_map_figures(dir.string(), read_map_folder(dir.string()).map, fo);
  EXPECT_EQ(again.size(), r.figures.size());
}

TEST(Map, NestedInterruptGuardKeepsARequestedStop) {
  InterruptGuard outer;
  std::raise(SIGINT);
  EXPECT_TRUE(InterruptGuard::requested());
  {
    InterruptGuard inner;
    EXPECT_TRUE(InterruptGuard::requested()) << "an inner guard must not clear the outer's stop";
  }
  EXPECT_TRUE(InterruptGuard::requested());
  InterruptGuard::reset();
}
