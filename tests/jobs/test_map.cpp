#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>

#include "compare/parts.hpp"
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
  const MapTable table(o.selection, compare::fe_mode_columns(s), s.mech.link[5].length);
  std::size_t reachable = 0;
  PoseRecord previous;  // the previous pose of the grid line, for lowest_changed
  for (std::size_t k = 0; k < o.grid.size(); ++k) {
    const double x = o.grid.x(k), y = o.grid.y(k);
    const bool first_of_line = k % o.grid.x_mm.size() == 0;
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
      previous = PoseRecord{};
      continue;
    }
    // The map solves its FE in batches, every pose cold and independent of its batch: the pose
    // alone in a batch gives the same bits.
    PoseRecord p;
    ev.record_batch(&x, y, 1, &p);
    // Whether the lowest mode changed is a property of the grid line: followed from the
    // previous pose as the map does.
    if (!first_of_line) compare::track_lowest_mode(previous, p);
    const auto expected = parse_csv(table.header() + "\n" + table.row(p));
    for (std::size_t c = 0; c < expected.columns.size(); ++c) {
      const double a = r.map.number(k, static_cast<int>(c)),
                   b = expected.number(0, static_cast<int>(c));
      if (std::isnan(b)) {
        EXPECT_TRUE(std::isnan(a)) << expected.columns[c];
      } else {
        EXPECT_EQ(a, b) << expected.columns[c] << " at " << x << ", " << y;
      }
    }
    EXPECT_NEAR(r.map.number(k, dy), p.at(ModelKind::Lumped, Variant::Passive).deflection(1), 0);
    previous = std::move(p);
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

// The map in memory (the Python module's) is the map run_map writes: map.csv's rows formatted
// from compute_map's records are the file's, at one thread and at two.
TEST(Map, ComputedInMemoryEqualsTheWrittenFile) {
  const auto dir = scratch("memory");
  const MapRun a = run(small(dir, 2));
  const Config config = Config::defaults();
  const Settings s = settings(config);
  const MapOptions o = small(dir);
  for (int threads : {1, 2}) {
    const MapResult m = compute_map(s, o.selection, o.grid, threads);
    ASSERT_TRUE(m.complete());
    const MapTable table(o.selection, fe_mode_columns(s), m.error_length());
    std::string text = table.header() + "\n";
    for (const auto& p : m.poses) text += table.row(p) + "\n";
    EXPECT_EQ(text, a.map_text) << threads << " threads";
  }
}

TEST(Map, ComputeMapStopsWhenAsked) {
  const Config config = Config::defaults();
  const MapOptions o = small(scratch("memory_stop"));
  const MapResult m = compute_map(settings(config), o.selection, o.grid, 1,
                                  [](std::size_t done) { return done >= 10; });
  EXPECT_FALSE(m.complete());
  // 8 poses a line, one batch of the FE (Evaluator::kBatch): a stop is seen between batches, so
  // the second line, begun at 8 poses, is finished, and the third is not begun.
  EXPECT_EQ(m.line_done[0], 1);
  EXPECT_EQ(m.line_done[1], 1);
  EXPECT_EQ(m.line_done[2], 0);
}

TEST(Map, ComputeMapStopsWithinALineWithoutBatches) {
  const Config config = Config::defaults();
  MapOptions o = small(scratch("memory_stop_one"));
  o.selection.fe_batch = false;
  const MapResult m = compute_map(settings(config), o.selection, o.grid, 1,
                                  [](std::size_t done) { return done >= 10; });
  EXPECT_FALSE(m.complete());
  EXPECT_EQ(m.line_done[0], 1);  // 8 poses a line: the first line is whole, the second is not
  EXPECT_EQ(m.line_done[1], 0);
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

namespace {

// Byte offset just past the first `rows` rows (after the header) of a CSV text.
std::size_t offset_after_rows(const std::string& text, std::size_t rows) {
  std::size_t pos = text.find('\n') + 1;
  for (std::size_t r = 0; r < rows; ++r) pos = text.find('\n', pos) + 1;
  return pos;
}

// The folder a crash would leave: the manifest of a checkpoint after `lines` grid lines, and the
// files holding `map_bytes` and `timing_bytes` of the complete run's.
void leave_crashed(const fs::path& dir, const std::string& map_csv, const std::string& timings,
                   std::size_t nx, std::size_t lines, std::size_t map_bytes,
                   std::size_t timing_bytes) {
  auto s = nlohmann::json::parse(read_file((dir / "summary.json").string()));
  nlohmann::json m;
  for (const char* k : {"grid", "selection", "configuration_toml"}) m[k] = s[k];
  m["complete"] = false;
  m["checkpoint"] = {{"lines", lines},
                     {"map_csv_bytes", offset_after_rows(map_csv, lines * nx)},
                     {"timings_csv_bytes", offset_after_rows(timings, lines * nx)}};
  write_file_atomically((dir / "summary.json").string(), m.dump(2));
  write_file_atomically((dir / "map.csv").string(), map_csv.substr(0, map_bytes));
  write_file_atomically((dir / "timings.csv").string(), timings.substr(0, timing_bytes));
}

}  // namespace

// What a kill or a power loss leaves past the last checkpoint (a row cut mid-line, rows of one
// file and not the other, a partial grid line) is dropped by --resume, which then computes those
// poses again: the result is byte-identical to an uninterrupted run.
TEST(Map, ResumeRecoversFromATornTailPastTheCheckpoint) {
  const auto dir = scratch("torn");
  MapOptions o = small(dir);
  const Config config = Config::defaults();
  run_map(config, settings(config), o);
  const std::string map_csv = read_file((dir / "map.csv").string());
  const std::string timings = read_file((dir / "timings.csv").string());
  const std::size_t nx = o.grid.x_mm.size(), ny = o.grid.y_mm.size();
  struct Case {
    std::string what;
    std::size_t lines, map_bytes, timing_bytes;
  };
  const std::vector<Case> cases = {
      {"row cut mid-line", 2, offset_after_rows(map_csv, 3 * nx + 2) - 9,
       offset_after_rows(timings, 3 * nx + 2)},
      {"map.csv ahead of timings.csv", 1, offset_after_rows(map_csv, 3 * nx),
       offset_after_rows(timings, 2 * nx + 1)},
      {"partial grid line", 0, offset_after_rows(map_csv, nx + 3),
       offset_after_rows(timings, nx + 3)},
      {"checkpoint at the end, nothing torn", 2, offset_after_rows(map_csv, 2 * nx),
       offset_after_rows(timings, 2 * nx)},
      {"crash before the final summary", ny, map_csv.size(), timings.size()},
  };
  o.resume = true;
  for (const auto& c : cases) {
    leave_crashed(dir, map_csv, timings, nx, c.lines, c.map_bytes, c.timing_bytes);
    const auto r = run_map(config, settings(config), o);
    EXPECT_TRUE(r.complete) << c.what;
    EXPECT_EQ(read_file((dir / "map.csv").string()), map_csv) << c.what;
    EXPECT_EQ(parse_csv(read_file((dir / "timings.csv").string())).rows.size(), o.grid.size())
        << c.what;
    const bool torn = c.what != "checkpoint at the end, nothing torn" &&
                      c.what != "crash before the final summary";
    EXPECT_EQ(!r.recovered.empty(), torn) << c.what << ": " << r.recovered;
    if (c.lines == ny) {
      EXPECT_EQ(r.poses_computed, 0u) << "nothing left to compute";
    }
    const auto s = nlohmann::json::parse(read_file((dir / "summary.json").string()));
    EXPECT_TRUE(s["complete"].get<bool>()) << c.what;
    EXPECT_EQ(s["counts"]["poses"].get<std::size_t>(), o.grid.size()) << c.what;
  }
}

// Inside the checkpoint the files were synced: damage there is not a crash's, and is refused.
TEST(Map, ResumeRefusesDamageInsideTheCheckpoint) {
  const auto dir = scratch("inside");
  MapOptions o = small(dir);
  const Config config = Config::defaults();
  run_map(config, settings(config), o);
  const std::string map_csv = read_file((dir / "map.csv").string());
  const std::string timings = read_file((dir / "timings.csv").string());
  const std::size_t nx = o.grid.x_mm.size();
  o.resume = true;
  // Files shorter than the checkpoint, and a row cut inside it.
  leave_crashed(dir, map_csv, timings, nx, 3, offset_after_rows(map_csv, 2 * nx), timings.size());
  EXPECT_THROW(run_map(config, settings(config), o), ReadError);
  leave_crashed(dir, map_csv, timings, nx, 3, offset_after_rows(map_csv, nx + 2) - 4,
                timings.size());
  EXPECT_THROW(run_map(config, settings(config), o), ReadError);
  EXPECT_EQ(read_file((dir / "map.csv").string()).size(), offset_after_rows(map_csv, nx + 2) - 4)
      << "a refused folder is not rewritten";
}

// Each checkpoint leaves a manifest that a resume can continue from: the lines it names are in
// the files, synced, at the sizes it gives.
TEST(Map, CheckpointsNameWhatTheFilesHold) {
  const auto dir = scratch("checkpoints");
  MapOptions o = small(dir);
  o.checkpoint_seconds = 0;  // one a grid line
  const std::size_t nx = o.grid.x_mm.size();
  std::vector<nlohmann::json> seen;
  o.stop = [&](std::size_t done) {
    if (done % nx == 0 && fs::exists(dir / "summary.json"))
      seen.push_back(nlohmann::json::parse(read_file((dir / "summary.json").string())));
    return false;
  };
  const Config config = Config::defaults();
  run_map(config, settings(config), o);
  const std::string map_csv = read_file((dir / "map.csv").string());
  std::size_t grew = 0, last = 0;
  for (const auto& s : seen) {
    if (s["complete"].get<bool>()) continue;
    const std::size_t lines = s["checkpoint"]["lines"].get<std::size_t>();
    EXPECT_EQ(s["checkpoint"]["map_csv_bytes"].get<std::size_t>(),
              offset_after_rows(map_csv, lines * nx));
    grew += lines > last;
    last = lines;
  }
  EXPECT_GE(grew, o.grid.y_mm.size() - 1) << "a checkpoint after each grid line";
}

// Along a grid line the lowest FE mode is followed by the MAC of its shape with the previous
// pose's (compare::track_lowest_mode). With links.l2.I_mm4 = 350 the two global modes cross at
// y = 470 mm near x = -25 mm (40.474 and 40.516 Hz at x = -30): the lowest mode of x = -30 is the
// second at x = -20 (lumped f1 pairs with FE mode 1 before and mode 2 after). Both put most of
// their energy in the platform, so where the energy is could not tell them apart.
TEST(Map, TheLowestModeIsFollowedByMacAndMarkedWhereTwoModesCross) {
  Config config = Config::defaults();
  config.set("links.l2.I_mm4", "350");
  Selection sel;
  sel.no_passive = false;
  const MapResult m = compute_map(settings(config), sel, make_grid("-60:20,470:470", 10, ""), 1);
  ASSERT_TRUE(m.complete());
  ASSERT_EQ(m.poses.size(), 9u);
  for (std::size_t k = 0; k < m.poses.size(); ++k) {
    const auto& fe = m.poses[k].at(ModelKind::Fe, Variant::Passive);
    ASSERT_TRUE(fe.computed);
    EXPECT_TRUE(fe.mode_shapes.size() == 0) << "a map keeps no mode shapes";
    if (k == 0) {
      EXPECT_TRUE(std::isnan(fe.lowest_changed));
      continue;
    }
    EXPECT_EQ(fe.lowest_changed, m.poses[k].x_mm == -20 ? 1.0 : 0.0) << m.poses[k].x_mm;
    EXPECT_EQ(fe.mode_part[0], compare::kPlatformPart) << m.poses[k].x_mm;
  }
  EXPECT_EQ(m.poses[3].at(ModelKind::Fe, Variant::Passive).mode_part[1], compare::kPlatformPart);
}

// With links.l2.I_mm4 = 150 the lowest mode's dominant part changes from the platform to link 2
// along y = 500 mm between x = -150 and -140 mm, but that is a veering, not a crossing: the two
// lowest frequencies stay 2.5 Hz or more apart and the lowest mode's shape changes a little from
// pose to pose, so it is followed as the same mode (lowest_changed 0) while lowest_part changes.
TEST(Map, AVeeringChangesTheLowestPartButNotTheLowestMode) {
  Config config = Config::defaults();
  config.set("links.l2.I_mm4", "150");
  Selection sel;
  sel.no_passive = false;
  const MapResult m = compute_map(settings(config), sel, make_grid("-250:0,500:500", 10, ""), 1);
  ASSERT_TRUE(m.complete());
  int platform = 0, link2 = 0;
  for (std::size_t k = 0; k < m.poses.size(); ++k) {
    const auto& fe = m.poses[k].at(ModelKind::Fe, Variant::Passive);
    ASSERT_TRUE(fe.computed);
    EXPECT_GT(fe.frequencies_hz[1] - fe.frequencies_hz[0], 2.5) << m.poses[k].x_mm;
    if (k > 0) {
      EXPECT_EQ(fe.lowest_changed, 0.0) << m.poses[k].x_mm;
    }
    const int part = fe.mode_part[0];
    platform += part == compare::kPlatformPart;
    link2 += part == 1;
    EXPECT_EQ(part, m.poses[k].x_mm <= -150 ? compare::kPlatformPart : 1) << m.poses[k].x_mm;
  }
  EXPECT_GT(platform, 5);
  EXPECT_GT(link2, 5);
}
