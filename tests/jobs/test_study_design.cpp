// `stiffmap study` over several keys (issue 14, items 1, 3 and 5): the design generators, the
// design built from the options (factorial order, ties, validation up front), a two-key study
// against single maps, and resume.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "io/csv.hpp"
#include "io/files.hpp"
#include "jobs/design.hpp"
#include "jobs/map.hpp"
#include "jobs/study.hpp"
#include "scratch.hpp"

namespace fs = std::filesystem;
using namespace stiffmap;
using namespace stiffmap::compare;
using namespace stiffmap::io;
using namespace stiffmap::jobs;

namespace {

fs::path scratch(const std::string& name) { return scratch_dir("study_design", name); }

StudyParamSpec values(const std::string& key, const std::string& v) { return {key, v, "", ""}; }
StudyParamSpec range(const std::string& key, const std::string& r) { return {key, "", "", r}; }

StudyOptions tiny(const fs::path& dir, const StudyDesign& d) {
  StudyOptions o;
  o.design = d;
  o.grid = make_grid("-250:250,450:650", 0, "3x3");
  o.grid_spec = "test";
  o.threads = 1;
  o.out_dir = dir.string();
  o.progress = false;
  o.figures = false;
  return o;
}

bool is_timing(const std::string& column) {
  return column.size() > 10 && column.compare(column.size() - 10, 10, "_us_median") == 0;
}

}  // namespace

TEST(Design, LatinHypercubeHasOnePointInEachStratumOfEachKey) {
  for (const std::size_t n : {1u, 2u, 7u, 64u})
    for (const std::uint64_t seed : {1u, 2u, 12345u}) {
      const auto p = latin_hypercube(n, 5, seed);
      ASSERT_EQ(p.size(), n);
      for (std::size_t d = 0; d < 5; ++d) {
        std::vector<int> hits(n, 0);
        for (const auto& x : p) {
          ASSERT_GE(x[d], 0.0);
          ASSERT_LT(x[d], 1.0);
          ++hits[static_cast<std::size_t>(std::floor(x[d] * static_cast<double>(n)))];
        }
        for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(hits[k], 1) << "n " << n << " dim " << d;
      }
    }
}

TEST(Design, LatinHypercubeIsReproducibleAndTheSeedMatters) {
  EXPECT_EQ(latin_hypercube(16, 3, 7), latin_hypercube(16, 3, 7));
  EXPECT_NE(latin_hypercube(16, 3, 7), latin_hypercube(16, 3, 8));
}

TEST(Design, FirstSobolPointsEqualThePublishedSequence) {
  // Joe & Kuo's sequence (new-joe-kuo-6.21201), dimensions 1-3, points 1-7 (point 0 = 0 left out).
  const double published[7][3] = {
      {0.5, 0.5, 0.5},       {0.75, 0.25, 0.25},    {0.25, 0.75, 0.75},   {0.375, 0.375, 0.625},
      {0.875, 0.875, 0.125}, {0.625, 0.125, 0.875}, {0.125, 0.625, 0.375}};
  const auto p = sobol_points(7, 3);
  ASSERT_EQ(p.size(), 7u);
  for (int i = 0; i < 7; ++i)
    for (int d = 0; d < 3; ++d) EXPECT_EQ(p[i][d], published[i][d]) << i << ", " << d;
}

TEST(Design, SobolPointsAreElementaryIntervalsInEveryTabulatedDimension) {
  // With point 0, the first 2^k points of each coordinate fill each of the 2^k intervals once
  // (a (0, k, 1)-net): true of any valid direction numbers (odd m_i < 2^i).
  const std::size_t dims = sobol_max_dims();
  EXPECT_GE(dims, 6u);
  const auto p = sobol_points(255, dims);
  for (std::size_t d = 0; d < dims; ++d)
    for (int k = 1; k <= 8; ++k) {
      const std::size_t n = std::size_t{1} << k;
      std::vector<int> hits(n, 0);
      hits[0] = 1;  // point 0
      for (std::size_t i = 0; i + 1 < n; ++i)
        ++hits[static_cast<std::size_t>(p[i][d] * static_cast<double>(n))];
      for (std::size_t j = 0; j < n; ++j) EXPECT_EQ(hits[j], 1) << "dim " << d + 1 << " 2^" << k;
    }
  EXPECT_THROW(sobol_points(4, dims + 1), std::invalid_argument);
}

TEST(Design, FactorialCountAndOrderFirstKeySlowest) {
  const auto idx = factorial_indices({2, 3, 2});
  ASSERT_EQ(idx.size(), 12u);
  EXPECT_EQ(idx[0], (std::vector<std::size_t>{0, 0, 0}));
  EXPECT_EQ(idx[1], (std::vector<std::size_t>{0, 0, 1}));
  EXPECT_EQ(idx[2], (std::vector<std::size_t>{0, 1, 0}));
  EXPECT_EQ(idx[11], (std::vector<std::size_t>{1, 2, 1}));
  EXPECT_EQ(std::set<std::vector<std::size_t>>(idx.begin(), idx.end()).size(), 12u);

  const Config config = Config::defaults();
  StudyDesignSpec spec;
  spec.params = {values("material.E_GPa", "60,70"), values("links.l2.I_mm4", "1000,2050,3000")};
  const StudyDesign d = study_design(config, spec);
  EXPECT_EQ(d.kind, "factorial");
  ASSERT_EQ(d.points.size(), 6u);
  EXPECT_EQ(d.points[0].text, (std::vector<std::string>{"60", "1000"}));
  EXPECT_EQ(d.points[1].text, (std::vector<std::string>{"60", "2050"}));
  EXPECT_EQ(d.points[5].text, (std::vector<std::string>{"70", "3000"}));
}

TEST(Design, SampledDesignValuesLieInTheirRangesOnePerStratum) {
  const Config config = Config::defaults();
  StudyDesignSpec spec;
  spec.params = {range("links.l2.I_mm4", "1000:3000"), range("material.E_GPa", "60:80")};
  spec.samples = 10;
  spec.seed = 3;
  spec.seed_given = true;
  const StudyDesign d = study_design(config, spec);
  EXPECT_EQ(d.kind, "lhs");
  ASSERT_EQ(d.points.size(), 10u);
  const double lo[2] = {1000, 60}, hi[2] = {3000, 80};
  for (int k = 0; k < 2; ++k) {
    std::vector<int> hits(10, 0);
    for (const auto& p : d.points) {
      const double u = (p.number[k] - lo[k]) / (hi[k] - lo[k]);
      ++hits[static_cast<std::size_t>(std::floor(u * 10))];
      EXPECT_EQ(parse_double(p.text[k]), p.number[k]);  // the text is the value run
    }
    for (int h : hits) EXPECT_EQ(h, 1);
  }
  spec.design = "sobol";
  spec.seed_given = false;
  const StudyDesign s = study_design(config, spec);
  EXPECT_EQ(s.points[0].number, (std::vector<double>{2000, 70}));
  EXPECT_EQ(s.points[1].number, (std::vector<double>{2500, 65}));
}

TEST(Design, TiedKeysFollowTheirSourceAtEveryPoint) {
  const Config config = Config::defaults();
  StudyDesignSpec spec;
  spec.params = {range("links.l2.I_mm4", "500:3000"), range("material.E_GPa", "60:80")};
  spec.samples = 6;
  spec.ties = {"links.l4.I_mm4=links.l2.I_mm4", "links.l4.area_mm2=0.5*links.l2.area_mm2"};
  const StudyDesign d = study_design(config, spec);
  ASSERT_EQ(d.keys.size(), 4u);
  EXPECT_EQ(d.keys[2], "links.l4.I_mm4");
  EXPECT_EQ(d.keys[3], "links.l4.area_mm2");
  for (const auto& p : d.points) {
    EXPECT_EQ(p.number[2], p.number[0]);
    EXPECT_EQ(p.number[3], 0.5 * config.number("links.l2.area_mm2"));
  }
  // And in the maps that ran: the study's configuration at each point.
  const auto dir = scratch("ties");
  StudyDesignSpec small = spec;
  small.params = {values("links.l2.I_mm4", "1000,3000")};
  small.samples = -1;
  auto o = tiny(dir, study_design(config, small));
  o.grid = make_grid("-250:250,450:650", 0, "2x2");
  run_study(config, o);
  const CsvTable t = parse_csv(read_file((dir / "study.csv").string()));
  ASSERT_EQ(t.rows.size(), 2u);
  for (std::size_t r = 0; r < 2; ++r) {
    EXPECT_EQ(t.rows[r][t.column("links.l4.I_mm4")], t.rows[r][t.column("links.l2.I_mm4")]);
    const auto map = nlohmann::json::parse(
        read_file((dir / t.rows[r][t.column("folder")] / "summary.json").string()));
    Config c;
    c.load_string(map["configuration_toml"].get<std::string>());
    EXPECT_EQ(c.number("links.l4.I_mm4"), c.number("links.l2.I_mm4"));
    EXPECT_EQ(c.number("links.l4.area_mm2"), 0.5 * config.number("links.l2.area_mm2"));
  }
}

TEST(Design, BadDesignsAreRefusedNamingTheOption) {
  const Config config = Config::defaults();
  struct Case {
    StudyDesignSpec spec;
    std::string named;
  };
  std::vector<Case> cases;
  auto add = [&](std::vector<StudyParamSpec> p, std::vector<std::string> ties, long long samples,
                 std::string design, std::string named) {
    StudyDesignSpec s;
    s.params = std::move(p);
    s.ties = std::move(ties);
    s.samples = samples;
    s.design = std::move(design);
    cases.push_back({s, named});
  };
  add({}, {}, -1, "", "--param");
  add({values("material.E_Gpa", "60"), values("links.l2.I_mm4", "1")}, {}, -1, "",
      "material.E_GPa");
  add({values("material.E_GPa", "60"), values("links.l2.I_mm4", "1,-4")}, {}, -1, "",
      "links.l2.I_mm4");
  add({range("links.l2.I_mm4", "-100:100")}, {}, 8, "", "--range -100:100");
  add({range("links.l2.I_mm4", "100:10")}, {}, 8, "", "--range 100:10");
  add({range("links.l2.I_mm4", "10:100")}, {}, 0, "", "--samples 0");
  add({range("links.l2.I_mm4", "10:100")}, {}, -1, "", "--samples");
  add({range("links.l2.I_mm4", "10:100")}, {}, 4, "halton", "--design halton");
  add({range("links.l2.I_mm4", "10:100"), values("material.E_GPa", "60")}, {}, 4, "", "--range");
  add({values("material.E_GPa", "60")}, {"links.l4.I_mm4=links.l2.I_mm5"}, -1, "",
      "links.l2.I_mm5");
  add({values("material.E_GPa", "60")}, {"links.l4.I_mm4=-1*links.l2.I_mm4"}, -1, "",
      "--tie links.l4.I_mm4=-1*links.l2.I_mm4");
  add({values("material.E_GPa", "60")}, {"material.E_GPa=links.l2.I_mm4"}, -1, "",
      "material.E_GPa");
  add({values("material.E_GPa", "60")}, {"links.l4.I_mm4"}, -1, "", "--tie");
  add({values("material.E_GPa", "60"), values("material.E_GPa", "70")}, {}, -1, "",
      "material.E_GPa");
  add({values("material.E_GPa", "60"), {"links.l2.I_mm4", "", "", ""}}, {}, -1, "",
      "links.l2.I_mm4");
  for (const auto& c : cases) {
    try {
      study_design(config, c.spec);
      ADD_FAILURE() << "no error for " << c.named;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(c.named), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
}

TEST(Study, TwoKeyRowsEqualSingleMapsRunAtThoseValues) {
  const auto dir = scratch("two_keys");
  const Config config = Config::defaults();
  StudyDesignSpec spec;
  spec.params = {values("material.E_GPa", "60,80"), values("links.l2.I_mm4", "300,2050")};
  const StudyDesign d = study_design(config, spec);
  const auto out = run_study(config, tiny(dir, d));
  ASSERT_TRUE(out.complete);
  const CsvTable t = parse_csv(read_file((dir / "study.csv").string()));
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.columns[0], "index");
  EXPECT_EQ(t.columns[1], "folder");
  EXPECT_EQ(t.columns[2], "material.E_GPa");
  EXPECT_EQ(t.columns[3], "links.l2.I_mm4");
  for (std::size_t r = 0; r < 4; ++r) {
    Config c = config;
    c.set("material.E_GPa", t.rows[r][2]);
    c.set("links.l2.I_mm4", t.rows[r][3]);
    EXPECT_EQ(t.rows[r][2], d.points[r].text[0]);
    MapOptions mo;
    mo.grid = make_grid("-250:250,450:650", 0, "3x3");
    mo.grid_spec = "test";
    mo.threads = 1;
    mo.out_dir = (scratch("two_keys_single") / std::to_string(r)).string();
    mo.progress = false;
    mo.figures = false;
    mo.keep_records = true;
    const MapOutcome m = run_map(c, settings(c), mo);
    const auto metrics = study_metrics(m.map, m.summary["timing_us"]);
    int compared = 0;
    for (std::size_t k = 4; k < t.columns.size(); ++k) {
      const std::string& col = t.columns[k];
      if (is_timing(col)) continue;
      ASSERT_TRUE(metrics.contains(col)) << col;
      const std::string single =
          metrics[col].is_number() ? format_double(metrics[col].get<double>()) : "";
      EXPECT_EQ(t.rows[r][k], single) << "row " << r << " " << col;
      ++compared;
    }
    EXPECT_GT(compared, 30);
  }
  // The 2 x 2 factorial draws study.png (metrics over key 1, a line per level of key 2).
  auto o = tiny(scratch("two_keys_fig"), d);
  o.grid = make_grid("-250:250,450:650", 0, "2x2");
  o.figures = true;
  run_study(config, o);
  EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / "study.png"));
}

TEST(Study, ThreeKeySampledStudyDrawsThePairwiseFigure) {
  const auto dir = scratch("pairs");
  const Config config = Config::defaults();
  StudyDesignSpec spec;
  spec.params = {range("material.E_GPa", "60:80"), range("links.l2.I_mm4", "1000:3000"),
                 range("links.l4.I_mm4", "1000:3000")};
  spec.samples = 3;
  spec.design = "sobol";
  auto o = tiny(dir, study_design(config, spec));
  o.grid = make_grid("-250:250,450:650", 0, "2x2");
  o.figures = true;
  const auto out = run_study(config, o);
  ASSERT_TRUE(out.complete);
  EXPECT_EQ(read_file((dir / "study_pairs.png").string()).substr(1, 3), "PNG");
  EXPECT_FALSE(fs::exists(dir / "study.png"));
  const auto s = nlohmann::json::parse(read_file((dir / "summary.json").string()));
  EXPECT_EQ(s["design"]["kind"], "sobol");
  EXPECT_EQ(s["design"]["points"].size(), 3u);
  EXPECT_EQ(s["results"][0]["point"]["material.E_GPa"], "70");
}

TEST(Study, ResumeAfterAnInterruptionGivesTheSameStudy) {
  const Config config = Config::defaults();
  StudyDesignSpec spec;
  spec.params = {values("material.E_GPa", "60,80"), values("links.l2.I_mm4", "1000,2050")};
  spec.ties = {"links.l4.I_mm4=links.l2.I_mm4"};
  const StudyDesign d = study_design(config, spec);

  const auto whole_dir = scratch("resume_whole");
  run_study(config, tiny(whole_dir, d));
  const std::string whole = read_file((whole_dir / "study.csv").string());

  // Interrupted inside the third point's map, after two points.
  const auto dir = scratch("resume_cut");
  auto o = tiny(dir, d);
  int calls = 0;
  o.stop = [&](std::size_t done) { return done >= 2 && ++calls > 3; };
  const auto cut = run_study(config, o);
  ASSERT_FALSE(cut.complete);
  EXPECT_EQ(cut.values_done, 2u);
  const std::string before = read_file((dir / "study.csv").string());
  EXPECT_TRUE(fs::exists(dir / "point_0003" / "summary.json"));

  o.stop = nullptr;
  o.resume = true;
  const auto resumed = run_study(config, o);
  ASSERT_TRUE(resumed.complete);
  const std::string after = read_file((dir / "study.csv").string());
  // The finished points are kept, byte for byte (timings included).
  EXPECT_EQ(after.substr(0, before.size()), before);
  // Everything but the timing columns equals an uninterrupted run's.
  const CsvTable a = parse_csv(after), w = parse_csv(whole);
  ASSERT_EQ(a.columns, w.columns);
  ASSERT_EQ(a.rows.size(), 4u);
  ASSERT_EQ(w.rows.size(), 4u);
  for (std::size_t r = 0; r < 4; ++r)
    for (std::size_t k = 0; k < a.columns.size(); ++k)
      if (!is_timing(a.columns[k])) {
        EXPECT_EQ(a.rows[r][k], w.rows[r][k]) << a.columns[k];
      }
  // A second resume keeps every point: the same bytes, timings included.
  run_study(config, o);
  EXPECT_EQ(read_file((dir / "study.csv").string()), after);

  // Another study in the folder is refused before anything is touched.
  StudyDesignSpec other = spec;
  other.params[0].values = "60,90";
  auto o2 = tiny(dir, study_design(config, other));
  o2.resume = true;
  EXPECT_THROW(run_study(config, o2), std::invalid_argument);
  EXPECT_EQ(read_file((dir / "study.csv").string()), after);
}
