#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "compare/converge.hpp"
#include "compare/evaluate.hpp"
#include "compare/files.hpp"
#include "compare/table.hpp"

namespace fs = std::filesystem;
using namespace stiffmap;
using namespace stiffmap::compare;

namespace {

fs::path scratch(const std::string& name) {
  fs::path d =
      fs::temp_directory_path() / ("stiffmap_studies_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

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
