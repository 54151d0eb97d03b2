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
    const PoseRecord p = ev.record(x, y);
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
    EXPECT_NEAR(r.map.number(k, dy), p.at(ModelKind::Lumped, Variant::Passive).deflection(1), 0);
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

// A damaged folder is refused, not trusted: each damage a hostile user or a crash could leave.
TEST(Map, ResumeAndReadBackRefuseDamagedFiles) {
  const auto dir = scratch("damaged");
  MapOptions o = small(dir);
  const Config config = Config::defaults();
  run_map(config, settings(config), o);
  const std::string map_csv = read_file((dir / "map.csv").string());
  const std::string timings = read_file((dir / "timings.csv").string());
  std::vector<std::string> lines;
  for (std::size_t a = 0, b; (b = map_csv.find('\n', a)) != std::string::npos; a = b + 1)
    lines.push_back(map_csv.substr(a, b - a + 1));
  const std::size_t nx = o.grid.x_mm.size();
  auto joined = [&](const std::vector<std::string>& l) {
    std::string s;
    for (const auto& x : l) s += x;
    return s;
  };
  std::vector<std::pair<std::string, std::string>> damaged;
  damaged.push_back({"cut mid-line", map_csv.substr(0, map_csv.size() - 7)});
  auto dup = lines;  // the first grid line twice, in place of the second
  for (std::size_t k = 0; k < nx; ++k) dup[1 + nx + k] = dup[1 + k];
  damaged.push_back({"duplicated block", joined(dup)});
  auto rotated = lines;  // rows of the first grid line rotated by one
  std::rotate(rotated.begin() + 1, rotated.begin() + 2, rotated.begin() + 1 + nx);
  damaged.push_back({"rotated rows", joined(rotated)});
  auto edited = lines;  // one error cell changed
  const auto comma = edited[3].rfind(',');
  const auto before = edited[3].rfind(',', comma - 1);
  edited[3] = edited[3].substr(0, before + 1) + "0.5" + edited[3].substr(comma);
  damaged.push_back({"edited derived cell", joined(edited)});
  auto renamed = lines;
  renamed[0].replace(0, 4, "X_mm");
  damaged.push_back({"renamed header", joined(renamed)});

  o.resume = true;
  for (const auto& [what, text] : damaged) {
    write_file_atomically((dir / "map.csv").string(), text);
    EXPECT_THROW(run_map(config, settings(config), o), ReadError) << what;
    EXPECT_THROW(read_map_folder(dir.string()), ReadError) << what;
    EXPECT_EQ(read_file((dir / "map.csv").string()), text) << what << ": nothing rewritten";
  }
  write_file_atomically((dir / "map.csv").string(), map_csv);
  write_file_atomically((dir / "timings.csv").string(), timings.substr(0, timings.size() - 3));
  EXPECT_THROW(read_map_folder(dir.string()), ReadError) << "timings.csv cut";
}

// Writing a record and reading it back gives the same record, so a resumed or re-rendered map
// is the map that was computed.
TEST(Map, FolderReadBackHoldsTheSameRecords) {
  const auto dir = scratch("readback");
  const Config config = Config::defaults();
  MapOptions o = small(dir);
  o.keep_records = true;
  const auto r = run_map(config, settings(config), o);
  const MapFolder f = read_map_folder(dir.string());
  ASSERT_EQ(f.map.poses.size(), r.map.poses.size());
  EXPECT_TRUE(f.map.complete());
  for (std::size_t k = 0; k < f.map.poses.size(); ++k) {
    const auto& a = r.map.poses[k];
    const auto& b = f.map.poses[k];
    EXPECT_EQ(a.reason, b.reason);
    for (int m = 0; m < 2; ++m)
      for (int v = 0; v < 2; ++v) {
        const auto &x = a.r[m][v], &y = b.r[m][v];
        ASSERT_EQ(x.computed, y.computed) << k;
        if (!x.computed) continue;
        EXPECT_EQ(x.deflection, y.deflection);
        EXPECT_EQ(x.frequencies_hz, y.frequencies_hz);
        const int n = v == 0 ? 3 : 2;
        for (int i = 0; i < n; ++i)
          for (int j = i; j < n; ++j) EXPECT_EQ(x.compliance(i, j), y.compliance(i, j));
        if (m == 1) {
          EXPECT_EQ(x.matched_to_lumped, y.matched_to_lumped);
          EXPECT_EQ(x.platform_share, y.platform_share);
          EXPECT_EQ(x.dofs, y.dofs);
        }
      }
    EXPECT_EQ(r.map.timing[k].ik_us, f.map.timing[k].ik_us);
    const double fa = r.map.timing[k].fe_us[0], fb = f.map.timing[k].fe_us[0];
    EXPECT_TRUE(fa == fb || (std::isnan(fa) && std::isnan(fb))) << fa << " " << fb;
  }
}

TEST(Map, ALineOfPosesNeedsNoFiguresAndOtherwiseIsRefusedBeforeWriting) {
  const auto dir = scratch("line");
  MapOptions o = small(dir);
  o.grid = make_grid("0:0,450:650", 0, "1x11");
  o.figures = true;
  const Config config = Config::defaults();
  EXPECT_THROW(run_map(config, settings(config), o), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir)) << "nothing written";
  o.figures = false;
  const auto r = run_map(config, settings(config), o);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.poses_written, 11u);
}

TEST(Map, AnOutputPathThatIsNoFolderIsRefusedBeforeComputing) {
  const auto file = scratch("outfile");
  write_file_atomically(file.string(), "x");
  const Config config = Config::defaults();
  for (const std::string& out : {file.string(), std::string(), file.string() + "/sub"}) {
    MapOptions o = small(out);
    o.out_dir = out;
    try {
      run_map(config, settings(config), o);
      ADD_FAILURE() << "accepted --out " << out;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--out"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(read_file(file.string()), "x");
  fs::remove(file);
}
