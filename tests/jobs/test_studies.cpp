#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "compare/errors.hpp"
#include "compare/evaluate.hpp"
#include "io/csv.hpp"
#include "io/files.hpp"
#include "jobs/converge.hpp"
#include "jobs/study.hpp"
#include "scratch.hpp"

namespace fs = std::filesystem;
using namespace stiffmap;
using namespace stiffmap::compare;
using namespace stiffmap::io;
using namespace stiffmap::jobs;

namespace {

fs::path scratch(const std::string& name) { return scratch_dir("studies", name); }

ConvergeOptions small_converge(const fs::path& dir) {
  ConvergeOptions o;
  o.grid = make_grid("-250:250,450:650", 0, "2x2");
  o.grid_spec = "test";
  o.elements = {1, 2, 4, 8};
  o.out_dir = dir.string();
  o.progress = false;
  o.figures = false;
  o.min_repeats = 1;
  o.min_seconds = 0;
  return o;
}

struct ConvergeRun {
  CsvTable csv;
  nlohmann::json summary;
};

ConvergeRun converge(const ConvergeOptions& o) {
  const Config config = Config::defaults();
  run_converge(config, settings(config), o);
  ConvergeRun r;
  r.csv = parse_csv(read_file((fs::path(o.out_dir) / "convergence.csv").string()));
  r.summary = nlohmann::json::parse(read_file((fs::path(o.out_dir) / "summary.json").string()));
  return r;
}

// The rows of one mesh, in file order.
std::vector<std::size_t> rows_of(const CsvTable& t, int elements) {
  std::vector<std::size_t> r;
  for (std::size_t k = 0; k < t.rows.size(); ++k)
    if (t.number(k, t.column("elements_per_link")) == elements) r.push_back(k);
  return r;
}

}  // namespace

TEST(Converge, OneRowPerPoseAndMeshAndTheSummaryRestatesTheCsv) {
  const auto dir = scratch("rows");
  const auto o = small_converge(dir);
  const ConvergeRun r = converge(o);
  ASSERT_EQ(r.csv.rows.size(), o.grid.size() * o.elements.size());
  ASSERT_EQ(r.summary["meshes"].size(), o.elements.size());
  EXPECT_TRUE(r.summary["complete"].get<bool>());
  EXPECT_EQ(r.summary["environment"]["threads"], 1);

  int checked = 0;
  for (std::size_t m = 0; m < o.elements.size(); ++m) {
    const auto& mesh = r.summary["meshes"][m];
    ASSERT_EQ(mesh["elements_per_link"], o.elements[m]);
    const auto rows = rows_of(r.csv, o.elements[m]);
    ASSERT_EQ(rows.size(), o.grid.size());
    for (const auto& [col, stats] : mesh["errors"].items()) {
      const int c = r.csv.column(col);
      ASSERT_GE(c, 0) << col;
      double mx = 0, sum = 0, sum2 = 0;
      std::size_t n = 0;
      for (auto k : rows) {
        const double v = r.csv.number(k, c);
        if (!std::isfinite(v)) continue;
        ++n;
        mx = std::max(mx, std::abs(v));
        sum += v;
        sum2 += v * v;
      }
      ASSERT_EQ(stats["count"].get<std::size_t>(), n) << col;
      if (!n) continue;
      EXPECT_EQ(stats["max_abs"].get<double>(), mx) << col;
      EXPECT_DOUBLE_EQ(stats["mean"].get<double>(), sum / n) << col;
      EXPECT_DOUBLE_EQ(stats["rms"].get<double>(), std::sqrt(sum2 / n)) << col;
      ++checked;
    }
    // Every pose of the small grid is reachable and every FE timing is there.
    std::vector<double> t;
    for (auto k : rows) t.push_back(r.csv.number(k, r.csv.column("fe_passive_us")));
    std::sort(t.begin(), t.end());
    EXPECT_DOUBLE_EQ(mesh["timing_us"]["fe_passive_us_median"].get<double>(), 0.5 * (t[1] + t[2]));
  }
  EXPECT_GT(checked, 40);
}

TEST(Converge, FrequencyErrorFallsAsTheFourthPowerOfTheElementSize) {
  const auto dir = scratch("order");
  const ConvergeRun r = converge(small_converge(dir));
  for (const char* col : {"fe_passive_f1_rel", "fe_no_passive_f1_rel"}) {
    const auto& ord = r.summary["observed_order"][col];
    ASSERT_EQ(ord["pairs"].size(), 2u) << col;  // 1-2 and 2-4; 8 is the reference
    const auto& finest = ord["pairs"][1];
    EXPECT_EQ(finest["elements_per_link"][0], 2.0);
    EXPECT_NEAR(finest["order"].get<double>(), 4.0, 0.5) << col;
    ASSERT_FALSE(ord["finest_resolved_pair"].is_null()) << col;
    EXPECT_NEAR(ord["finest_resolved_pair"]["order"].get<double>(), 4.0, 0.5) << col;
  }
  // The reference's own error is zero, not omitted.
  const auto& ref = r.summary["meshes"].back()["errors"]["fe_passive_f1_rel"];
  EXPECT_EQ(ref["max_abs"].get<double>(), 0.0);
}

TEST(Converge, LumpedColumnsCompareWithTheSameRowsFeResults) {
  const auto dir = scratch("lumped");
  const ConvergeRun r = converge(small_converge(dir));
  const auto& t = r.csv;
  const auto first = rows_of(t, 1);  // rows run through the 4 meshes pose by pose
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    for (const char* v : {"passive", "no_passive"}) {
      const std::string p = v;
      const double lf1 = t.number(k, t.column("lumped_" + p + "_f1_hz"));
      const double ff1 = t.number(k, t.column("fe_" + p + "_f1_hz"));
      EXPECT_EQ(t.number(k, t.column("lumped_" + p + "_f1_rel")), relative(lf1, ff1));
      // The lumped model does not depend on the mesh.
      EXPECT_EQ(lf1, t.number(first[k / 4], t.column("lumped_" + p + "_f1_hz")));
      // With rigid cursor and platform the FE compliance is the lumped one at any mesh.
      EXPECT_LT(t.number(k, t.column("lumped_" + p + "_compliance_rel")), 1e-9);
      EXPECT_LT(t.number(k, t.column("fe_" + p + "_compliance_rel")), 1e-9);
    }
  }
}

TEST(Converge, StoppedRunWritesTheFinishedPosesMarkedIncomplete) {
  const auto dir = scratch("stop");
  auto o = small_converge(dir);
  o.stop = [](std::size_t done) { return done >= 1; };
  fs::create_directories(dir);
  write_file_atomically((dir / "convergence.png").string(), "an earlier run's figure");
  const Config config = Config::defaults();
  const ConvergeOutcome out = run_converge(config, settings(config), o);
  EXPECT_FALSE(out.complete);
  EXPECT_TRUE(out.interrupted);
  EXPECT_EQ(out.poses_done, 1u);
  const auto csv = parse_csv(read_file((dir / "convergence.csv").string()));
  EXPECT_EQ(csv.rows.size(), o.elements.size());
  const auto s = nlohmann::json::parse(read_file((dir / "summary.json").string()));
  EXPECT_FALSE(s["complete"].get<bool>());
  EXPECT_FALSE(fs::exists(dir / "convergence.png"));
}

TEST(Converge, BadMeshListIsRejectedBeforeAnythingIsWritten) {
  const Config config = Config::defaults();
  for (std::vector<int> e : {std::vector<int>{8}, {1, 4, 2}, {0, 2}}) {
    const auto dir = scratch("bad");
    auto o = small_converge(dir);
    o.elements = e;
    EXPECT_THROW(run_converge(config, settings(config), o), std::invalid_argument);
    EXPECT_FALSE(fs::exists(dir));
  }
}

TEST(Converge, WritesBothFigures) {
  const auto dir = scratch("figures");
  auto o = small_converge(dir);
  o.elements = {1, 2, 4};
  o.figures = true;
  const Config config = Config::defaults();
  const auto out = run_converge(config, settings(config), o);
  for (const char* f : {"convergence.png", "cost_accuracy.png"}) {
    ASSERT_TRUE(fs::exists(dir / f)) << f;
    EXPECT_EQ(read_file((dir / f).string()).substr(1, 3), "PNG");
  }
  EXPECT_EQ(out.files.size(), 4u);
}

namespace {

StudyOptions small_study(const fs::path& dir, const std::string& key,
                         const std::vector<StudyValue>& values) {
  StudyOptions o;
  o.key = key;
  o.values = values;
  o.grid = make_grid("-250:250,450:650", 0, "3x2");
  o.grid_spec = "test";
  o.threads = 1;
  o.out_dir = dir.string();
  o.progress = false;
  o.figures = false;
  return o;
}

// Runs a shell command; returns its exit status and what it printed on stderr.
std::pair<int, std::string> shell(const std::string& args, const fs::path& err) {
  const std::string cmd = std::string(STIFFMAP_BINARY) + " " + args + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_file(err.string())};
}

}  // namespace

TEST(Study, StifferMaterialRaisesEveryFrequencyBySqrtOfTheRatio) {
  const auto dir = scratch("stiffer");
  const Config config = Config::defaults();
  const auto values = study_values(config, "material.E_GPa", "69,276", "");
  ASSERT_EQ(values.size(), 2u);
  const auto out = run_study(config, small_study(dir, "material.E_GPa", values));
  ASSERT_TRUE(out.complete);
  const CsvTable a = parse_csv(read_file((dir / "value_01" / "map.csv").string()));
  const CsvTable b = parse_csv(read_file((dir / "value_02" / "map.csv").string()));
  ASSERT_EQ(a.rows.size(), 6u);
  ASSERT_EQ(b.rows.size(), 6u);
  int checked = 0;
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    for (const char* col : {"lumped_passive_f1_hz", "lumped_no_passive_f2_hz", "fe_passive_f1_hz",
                            "fe_passive_f4_hz", "fe_no_passive_f1_hz"}) {
      const double fa = a.number(r, a.column(col)), fb = b.number(r, b.column(col));
      ASSERT_TRUE(std::isfinite(fa) && std::isfinite(fb)) << col;
      EXPECT_NEAR(fb / fa, 2.0, 1e-9) << col;  // sqrt(276 / 69)
      ++checked;
    }
    const int c = a.column("lumped_passive_dy_m");
    EXPECT_NEAR(b.number(r, c) / a.number(r, c), 0.25, 1e-12);
  }
  EXPECT_EQ(checked, 30);
  // Relative errors do not depend on E: both models scale alike.
  const auto& rows = out.summary["results"];
  EXPECT_NEAR(rows[0]["err_passive_f1_max_abs_rel"].get<double>(),
              rows[1]["err_passive_f1_max_abs_rel"].get<double>(), 1e-9);
  EXPECT_NEAR(rows[1]["fe_passive_f1_median_hz"].get<double>() /
                  rows[0]["fe_passive_f1_median_hz"].get<double>(),
              2.0, 1e-9);
}

TEST(Study, CsvRowsAreTheValuesAndRestateEachMapSummary) {
  const auto dir = scratch("rows");
  const Config config = Config::defaults();
  const auto values = study_values(config, "links.l2.I_mm4", "", "0.01:1:3");
  ASSERT_EQ(values.size(), 3u);
  const double base = config.number("links.l2.I_mm4");
  EXPECT_NEAR(values[0].number, 0.01 * base, 1e-5 * base);
  EXPECT_NEAR(values[1].number, 0.1 * base, 1e-5 * base);
  EXPECT_EQ(values[2].number, base);
  EXPECT_EQ(values[2].multiplier, 1.0);
  auto o = small_study(dir, "links.l2.I_mm4", values);
  o.scaled = true;
  run_study(config, o);
  const CsvTable t = parse_csv(read_file((dir / "study.csv").string()));
  ASSERT_EQ(t.rows.size(), 3u);
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    EXPECT_EQ(t.rows[r][t.column("value")], values[r].text);
    const auto folder = dir / t.rows[r][t.column("folder")];
    const auto map = nlohmann::json::parse(read_file((folder / "summary.json").string()));
    // The map ran with the swept value.
    Config c;
    c.load_string(map["configuration_toml"].get<std::string>());
    EXPECT_EQ(c.number("links.l2.I_mm4"), values[r].number);
    for (const char* q : {"f1", "f2", "deflection"}) {
      const std::string col = std::string("err_passive_") + q + "_rel";
      EXPECT_EQ(t.number(r, t.column(std::string("err_passive_") + q + "_max_abs_rel")),
                map["errors"][col]["max_abs"].get<double>())
          << col;
    }
    EXPECT_EQ(t.number(r, t.column("fe_passive_us_median")),
              map["timing_us"]["fe_passive_us_median"].get<double>());
  }
  // Slender enough links 2 and 4 bend below the first global mode.
  EXPECT_LT(t.number(0, t.column("fe_passive_min_local_over_f1_ratio")), 1.0);
  EXPECT_GT(t.number(0, t.column("fe_passive_local_first_frac")), 0.0);
  EXPECT_GT(t.number(2, t.column("fe_passive_min_local_over_f1_ratio")), 1.0);
  EXPECT_EQ(t.number(2, t.column("fe_passive_local_first_frac")), 0.0);
}

TEST(Study, UnknownKeyNamesTheNearestValidOne) {
  const Config config = Config::defaults();
  try {
    study_values(config, "material.E_Gpa", "60,70", "");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("material.E_Gpa"), std::string::npos) << m;
    EXPECT_NE(m.find("did you mean \"material.E_GPa\""), std::string::npos) << m;
  }
}

TEST(Study, StoppedRunKeepsTheFinishedValuesMarkedIncomplete) {
  const auto dir = scratch("stop");
  const Config config = Config::defaults();
  auto o = small_study(dir, "material.E_GPa", study_values(config, "material.E_GPa", "60,70", ""));
  o.stop = [](std::size_t values_done) { return values_done >= 1; };
  const auto out = run_study(config, o);
  EXPECT_FALSE(out.complete);
  EXPECT_EQ(out.values_done, 1u);
  EXPECT_EQ(parse_csv(read_file((dir / "study.csv").string())).rows.size(), 1u);
  EXPECT_FALSE(
      nlohmann::json::parse(read_file((dir / "summary.json").string()))["complete"].get<bool>());
}

TEST(Study, BadValuesOrScaleExitTwoWithAMessageAndWriteNothing) {
  const auto dir = scratch("cli");
  const auto err = scratch("cli_err");
  fs::create_directories(err);
  const std::string out = " --out " + (dir / "out").string();
  const std::pair<const char*, const char*> cases[] = {
      {"--param material.E_GPa --values 60,,70", "--values"},
      {"--param material.E_GPa --values 60,abc", "material.E_GPa"},
      {"--param material.E_GPa --values -5", "material.E_GPa"},
      {"--param material.E_GPa --scale 0.1:10", "--scale"},
      {"--param material.E_GPa --scale 0:10:3", "--scale"},
      {"--param material.E_GPa --scale 0.1:10:2.5", "--scale"},
      {"--param material.E_GPa --scale 0.1:10:3 --values 60", "exactly one"},
      {"--param material.E_GPa", "exactly one"},
      {"--param fe.mass --scale 0.1:10:3", "--values"},
      {"--param material.E_Gpa --values 60", "material.E_GPa"},
      {"--param material.E_GPa --values 60 --grid 0x3", "--grid"},
  };
  for (const auto& [args, expect] : cases) {
    const auto [status, text] = shell(std::string("study ") + args + out, err / "stderr.txt");
    EXPECT_EQ(status, 2) << args << ": " << text;
    EXPECT_NE(text.find(expect), std::string::npos) << args << ": " << text;
    EXPECT_FALSE(fs::exists(dir / "out")) << args;
  }
  const auto [status, text] = shell("converge --elements 1,x,4" + out, err / "stderr.txt");
  EXPECT_EQ(status, 2) << text;
  EXPECT_NE(text.find("--elements"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(Study, LocalModeMetricsFollowTheirDefinitions) {
  // Passive variant only; FE frequencies, the FE mode paired with lumped modes 1..3 (1-based,
  // 0 = unpaired) and the lumped f1 of each pose.
  struct Pose {
    std::vector<double> fe;
    std::vector<int> match;
    double lumped_f1;
  };
  const Pose poses[] = {
      {{10, 20, 30, 40, 50, 60}, {1, 2, 3}, 9},
      {{5, 12, 30, 40, 50, 60}, {2, 3, 4}, 11},  // local mode first
      {{7, 20, 30, 40, 50, 60}, {0, 2, 3}, 8},   // f1 unpaired
      {{10, 11, 30, 40, 50, 60}, {2, 1, 3}, 8},  // f1, f2 swap order
  };
  MapResult map;
  map.settings = settings(Config::defaults());
  for (std::size_t k = 0; k < 5; ++k) {
    PoseRecord p;
    p.x_mm = static_cast<double>(k);
    if (k == 4) {
      p.reason = mechanism::Reason::RightLimbOpen;
      map.poses.push_back(p);
      continue;
    }
    auto& fe = p.at(ModelKind::Fe, Variant::Passive);
    auto& lu = p.at(ModelKind::Lumped, Variant::Passive);
    fe.computed = lu.computed = true;
    fe.frequencies_hz = poses[k].fe;
    for (int m : poses[k].match) {
      fe.matched_to_lumped.push_back(m - 1);
      fe.mac.push_back(m > 0 ? 1.0 : 0.0);
    }
    lu.frequencies_hz = {poses[k].lumped_f1};  // no f2: its error metrics stay null
    map.poses.push_back(p);
  }
  const nlohmann::json m = study_metrics(map, nlohmann::json::object());
  EXPECT_EQ(m["poses"], 5);
  EXPECT_EQ(m["reachable"], 4);
  EXPECT_EQ(m["fe_passive_local_first_frac"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(m["fe_passive_f1_not_lowest_frac"].get<double>(), 2.0 / 3.0);
  EXPECT_EQ(m["fe_passive_f1_unpaired_poses"], 1);
  EXPECT_DOUBLE_EQ(m["fe_passive_min_local_over_f1_ratio"].get<double>(), 5.0 / 12.0);
  EXPECT_EQ(m["fe_passive_local_ratio_poses"], 3);
  EXPECT_DOUBLE_EQ(m["fe_passive_f1_median_hz"].get<double>(), 11.0);
  EXPECT_DOUBLE_EQ(m["lumped_passive_f1_median_hz"].get<double>(), 8.5);
  // f1 errors against the paired FE mode: 1/10, 1/12, none (unpaired), 3/11.
  const double e[3] = {0.1, 1.0 / 12, 3.0 / 11};
  EXPECT_DOUBLE_EQ(m["err_passive_f1_max_abs_rel"].get<double>(), 3.0 / 11);
  EXPECT_DOUBLE_EQ(m["err_passive_f1_mean_abs_rel"].get<double>(), (e[0] + e[1] + e[2]) / 3);
  EXPECT_DOUBLE_EQ(m["err_passive_f1_rms_rel"].get<double>(),
                   std::sqrt((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / 3));
  EXPECT_TRUE(m["err_passive_f2_max_abs_rel"].is_null());
  EXPECT_TRUE(m["fe_no_passive_local_first_frac"].is_null());
}

TEST(Converge, ARegionOutsideTheWorkspaceIsRefusedBeforeWriting) {
  const auto dir = scratch("outside");
  ConvergeOptions o = small_converge(dir);
  o.grid = make_grid("1000:1100,0:100", 0, "2x2");
  const Config config = Config::defaults();
  EXPECT_THROW(run_converge(config, settings(config), o), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir));
}
