// Runs the stiffmap executable as a user would and checks exit statuses and messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using cli::scratch;
using cli::stiffmap;

TEST(Cli, NegativeLengthExitsTwoNamingTheKey) {
  const auto dir = scratch();
  const auto r = stiffmap("--set links.l1.length_mm=-5 config", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("links.l1.length_mm"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("-5"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "") << "nothing is printed for a rejected configuration";
}

TEST(Cli, MisspeltKeyInFileExitsTwoNamingTheKey) {
  const auto dir = scratch();
  std::ofstream(dir / "bad.toml") << "[material]\nE_Gpa = 69\n";
  const auto r = stiffmap("config --config " + (dir / "bad.toml").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("material.E_Gpa"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("material.E_GPa"), std::string::npos) << "nearest key suggested: " << r.err;
}

TEST(Cli, ConfigOutputLoadsBackUnchanged) {
  const auto dir = scratch();
  const auto first = stiffmap("config --set material.E_GPa=70.25 --set fe.cursor=beam", dir);
  ASSERT_EQ(first.status, 0) << first.err;
  EXPECT_NE(first.out.find("E_GPa = 70.25"), std::string::npos) << "--set after the command";
  std::ofstream(dir / "full.toml") << first.out;
  const auto again = stiffmap("--config " + (dir / "full.toml").string() + " config", dir);
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_EQ(again.out, first.out);
}

TEST(Cli, SetAcceptedBeforeAndAfterTheCommand) {
  const auto dir = scratch();
  const auto before = stiffmap("--set links.l2.length_mm=430 config", dir);
  const auto after = stiffmap("config --set links.l2.length_mm=430", dir);
  ASSERT_EQ(before.status, 0) << before.err;
  EXPECT_EQ(before.out, after.out);
  EXPECT_NE(before.out.find("length_mm = 430.0"), std::string::npos);
}

TEST(Cli, PoseInBadFormExitsTwo) {
  const auto dir = scratch();
  for (const char* pose : {"nan 550", "abc 550", "0 1e999", "0"}) {
    const auto r = stiffmap(std::string("point ") + pose, dir);
    EXPECT_EQ(r.status, 2) << pose << ": " << r.err;
  }
}

TEST(Cli, RejectedConfigurationWritesNothing) {
  const auto dir = scratch();
  const auto out = dir / "results";
  const auto r = stiffmap("map --out " + out.string() + " --set material.E_GPa=0", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, HelpDescribesCommandsWithUnits) {
  const auto dir = scratch();
  const auto top = stiffmap("--help", dir);
  EXPECT_EQ(top.status, 0);
  for (const char* cmd : {"config", "point", "map", "converge", "study", "render"})
    EXPECT_NE(top.out.find(cmd), std::string::npos) << cmd;
  const auto point = stiffmap("point --help", dir);
  EXPECT_EQ(point.status, 0);
  EXPECT_NE(point.out.find("in mm"), std::string::npos) << point.out;
}

TEST(Cli, PointJsonHasTheDocumentedKeys) {
  const auto dir = scratch();
  const auto r = stiffmap("point 0 550 --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* key : {"\"pose\"",
                          "\"x_m\"",
                          "\"theta_rad\"",
                          "\"reachable\": true",
                          "\"q1_rad\"",
                          "\"phi_rad\"",
                          "\"cursor_length_m\"",
                          "\"lumped\"",
                          "\"passive\"",
                          "\"no_passive\"",
                          "\"deflection\"",
                          "\"compliance\"",
                          "\"stiffness\"",
                          "\"frequencies_hz\"",
                          "\"k7_Nm_per_rad\"",
                          "\"fe\"",
                          "\"matched_to_lumped\"",
                          "\"mac\"",
                          "\"certified\": true",
                          "\"certificate\"",
                          "\"modes_below\": 7",
                          "\"sturm_count\": 7",
                          "\"dofs\"",
                          "\"elements\"",
                          "\"seconds\"",
                          "\"assemble\"",
                          "\"eigen\""})
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
}

// A mesh too fine for double precision: the numbers are printed, marked, and the exit is 1. With
// 6 modes the variant without the chain fails on its static residual (with "auto" its 3 modes fail
// the Sturm count first).
TEST(Cli, PointWithAnUncertifiedFeVariantExitsOneWithTheReason) {
  const auto dir = scratch();
  const auto json =
      stiffmap("point 0 550 --json --set fe.elements_per_link=1000 --set fe.modes=6", dir);
  EXPECT_EQ(json.status, 1) << json.err;
  EXPECT_NE(json.out.find("\"certified\": false"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("static residual"), std::string::npos) << json.out;
  EXPECT_NE(json.err.find("not certified"), std::string::npos) << json.err;
  const auto text = stiffmap("point 0 550 --set fe.elements_per_link=1000", dir);
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.out.find("FE NOT CERTIFIED"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("deflection y_B"), std::string::npos) << text.out;
}

// A singular FE (actuators of 1e-12 N m/rad: a mechanism) is listed with its error, not left out.
TEST(Cli, PointListsAFailedFeVariantWithItsError) {
  const auto dir = scratch();
  const auto r = stiffmap("point 0 550 --json --set actuators.stiffness_Nm_per_rad=1e-12", dir);
  EXPECT_EQ(r.status, 1) << r.err;
  const auto fe = r.out.find("\"fe\"");
  ASSERT_NE(fe, std::string::npos) << r.out;
  std::size_t errors = 0;
  for (auto at = r.out.find("\"error\"", fe); at != std::string::npos;
       at = r.out.find("\"error\"", at + 1))
    ++errors;
  EXPECT_EQ(errors, 2u) << r.out;
  EXPECT_NE(r.out.find("mechanism", fe), std::string::npos) << r.out;
}

TEST(Cli, UnreachablePoseExitsThreeWithItsReason) {
  const auto dir = scratch();
  const auto text = stiffmap("point 0 900", dir);
  EXPECT_EQ(text.status, 3);
  EXPECT_NE(text.out.find("outside the workspace"), std::string::npos) << text.out;
  const auto json = stiffmap("point 0 900 --json", dir);
  EXPECT_EQ(json.status, 3);
  EXPECT_NE(json.out.find("\"reachable\": false"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"reason\""), std::string::npos) << json.out;
}

// Every reachable row of map.csv against `stiffmap point` at the same pose, parsed from its JSON.
TEST(Cli, MapRowsAgreeWithPoint) {
  const auto dir = scratch();
  const auto out = dir / "map";
  const auto r = stiffmap("map --region -200:200,450:650 --grid 3x3 --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream csv(out / "map.csv");
  std::string header, line;
  std::getline(csv, header);
  auto split = [](const std::string& s) {
    std::vector<std::string> cells;
    std::stringstream in(s);
    std::string c;
    while (std::getline(in, c, ',')) cells.push_back(c);
    return cells;
  };
  const auto cols = split(header);
  auto col = [&](const std::string& name) {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return std::size_t{0};
  };
  // The value after "key": in the JSON text, searched from the object `scope` starts at.
  auto json_number = [](const std::string& text, const std::string& scope, const std::string& key) {
    const auto s = text.find(scope);
    const auto k = text.find("\"" + key + "\"", s == std::string::npos ? 0 : s);
    return std::stod(text.substr(text.find(':', k) + 1));
  };
  int rows = 0;
  while (std::getline(csv, line)) {
    const auto cells = split(line + ",");
    if (cells[col("reachable")] != "1") continue;
    ++rows;
    const auto p =
        stiffmap("point " + cells[col("x_mm")] + " " + cells[col("y_mm")] + " --json", dir);
    ASSERT_EQ(p.status, 0) << p.err;
    const auto lumped = p.out.find("\"lumped\""), fe = p.out.find("\"fe\"");
    ASSERT_NE(fe, std::string::npos);
    const double ly = json_number(p.out.substr(lumped, fe - lumped), "\"passive\"", "y_m");
    const double fy = json_number(p.out.substr(fe), "\"passive\"", "y_m");
    const double lf =
        std::stod(p.out.substr(p.out.find('[', p.out.find("\"frequencies_hz\"", lumped)) + 1));
    EXPECT_NEAR(std::stod(cells[col("lumped_passive_dy_m")]), ly, 1e-12 * std::abs(ly));
    EXPECT_NEAR(std::stod(cells[col("fe_passive_dy_m")]), fy, 1e-9 * std::abs(fy));
    EXPECT_NEAR(std::stod(cells[col("lumped_passive_f1_hz")]), lf, 1e-12 * lf);
  }
  EXPECT_EQ(rows, 9);
}

// A map whose FE results the solver cannot vouch for keeps its files, marks those poses and
// exits 1: at 1000 elements a link the static residual is beyond its bound (docs/fem.md).
TEST(Cli, MapWithUncertifiedFeResultsExitsOneAndMarksThem) {
  const auto dir = scratch();
  const auto r = stiffmap(
      "--set fe.elements_per_link=1000 map --grid 2x1 --region 0:10,550:550 "
      "--model fe --variant no_passive --no-figures --no-fe-error --out " +
          (dir / "m").string(),
      dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("not certified"), std::string::npos) << r.err;
  const std::string csv = cli::slurp(dir / "m" / "map.csv");
  const auto header = csv.substr(0, csv.find('\n'));
  EXPECT_NE(header.find("fe_no_passive_certified"), std::string::npos);
  EXPECT_NE(cli::slurp(dir / "m" / "summary.json").find("\"not_certified\": 2"), std::string::npos);

  const auto ok = stiffmap(
      "map --grid 2x1 --region 0:10,550:550 --model fe --variant no_passive "
      "--no-figures --out " +
          (dir / "ok").string(),
      dir);
  EXPECT_EQ(ok.status, 0) << "the default mesh is certified: " << ok.err;
}

// converge and study exit 1 like map when an FE solve is not certified, files kept and marked:
// at 256 elements a link the chain variant's mode residual is beyond its bound at (0, 550) mm.
TEST(Cli, ConvergeWithAnUncertifiedMeshExitsOneAndMarksIt) {
  const auto dir = scratch();
  const auto r =
      stiffmap("converge --region 0:0,550:550 --grid 1x1 --elements 8,256 --repeats 1 --out " +
                   (dir / "c").string(),
               dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("not certified"), std::string::npos) << r.err;
  const std::string csv = cli::slurp(dir / "c" / "convergence.csv");
  const auto header = csv.substr(0, csv.find('\n'));
  EXPECT_NE(header.find("fe_passive_certified"), std::string::npos) << header;
  EXPECT_NE(header.find("fe_no_passive_certified"), std::string::npos) << header;
  const auto s = nlohmann::json::parse(cli::slurp(dir / "c" / "summary.json"));
  EXPECT_EQ(s["fe_certificate"]["fe_passive"]["certified"], 1) << s["fe_certificate"];
  EXPECT_EQ(s["fe_certificate"]["fe_passive"]["not_certified"], 1) << s["fe_certificate"];
  EXPECT_EQ(s["meshes"][1]["fe_certificate"]["fe_passive"]["not_certified"], 1);
  EXPECT_EQ(s["meshes"][0]["fe_certificate"]["fe_passive"]["not_certified"], 0);

  const auto ok =
      stiffmap("converge --region 0:0,550:550 --grid 1x1 --elements 4,8 --repeats 1 --out " +
                   (dir / "ok").string(),
               dir);
  EXPECT_EQ(ok.status, 0) << ok.err;
}

TEST(Cli, StudyWithAnUncertifiedPointExitsOneAndCountsItPerPoint) {
  const auto dir = scratch();
  const auto r = stiffmap(
      "study --param fe.elements_per_link --values 8,256 --region 0:0,550:550 --grid 1x1 --out " +
          (dir / "s").string(),
      dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("1 of 2 values"), std::string::npos) << r.err;
  const auto s = nlohmann::json::parse(cli::slurp(dir / "s" / "summary.json"));
  EXPECT_EQ(s["fe_certificate"]["points_with_uncertified"], 1) << s["fe_certificate"];
  EXPECT_EQ(s["results"][0]["fe_passive_not_certified_poses"], 0);
  EXPECT_EQ(s["results"][1]["fe_passive_not_certified_poses"], 1);
  EXPECT_EQ(s["results"][1]["fe_passive_failed_poses"], 0);
  const std::string csv = cli::slurp(dir / "s" / "study.csv");
  EXPECT_NE(csv.substr(0, csv.find('\n')).find("fe_passive_not_certified_poses"),
            std::string::npos);
}

// Each FE mode is named local (no lumped counterpart: the bending part) or global (docs/mesh.md).
TEST(Cli, PointNamesEachFeModeLocalOrGlobal) {
  const auto dir = scratch();
  const auto r = stiffmap("point 100 550", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("FE mode 1:    34.57 Hz, global (most energy in platform, 0.52)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("Hz, global (most energy in platform, "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Hz, link 4 bending (local; share 0.91), share at B 0.06, no lumped "
                       "counterpart"),
            std::string::npos)
      << r.out;
}

TEST(Cli, PointBudgetJsonListsTheLadderInOrderWithTheLumpedKeys) {
  const auto dir = scratch();
  const auto r = stiffmap("point 0 550 --budget --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("budget"));
  const std::vector<std::string> want = {"lumped_paper", "lumped_consistent", "guyan",   "fe",
                                         "fe_cursor",    "fe_platform",       "fe_shear"};
  ASSERT_EQ(j["budget"].size(), want.size());
  for (std::size_t k = 0; k < want.size(); ++k) {
    const auto& rung = j["budget"][k];
    EXPECT_EQ(rung["rung"], want[k]);
    for (const char* v : {"passive", "no_passive"})
      for (const char* key : {"deflection", "compliance", "frequencies_hz"})
        EXPECT_TRUE(rung[v].contains(key)) << want[k] << " " << v << " " << key;
    EXPECT_EQ(rung["passive"]["frequencies_hz"].size(), 3u);
    EXPECT_EQ(rung["no_passive"]["frequencies_hz"].size(), 2u);
  }
  // The first rung is the lumped model of `point` itself.
  EXPECT_EQ(j["budget"][0]["passive"]["frequencies_hz"][0],
            j["lumped"]["passive"]["frequencies_hz"][0]);
}

// `point` solves its pose as the map does (a batch of one; a pose's numbers do not depend on its
// batch): the FE frequencies and deflection equal the map's row to the last bit.
TEST(Cli, PointEqualsItsMapRowToTheLastBit) {
  const auto dir = scratch();
  const auto m =
      stiffmap("map --region -100:100,500:600 --grid 3x3 --no-figures --no-fe-error --out " +
                   (dir / "m").string(),
               dir);
  ASSERT_EQ(m.status, 0) << m.err;
  const auto p = stiffmap("point 0 550 --json", dir);
  ASSERT_EQ(p.status, 0) << p.err;
  const auto j = nlohmann::json::parse(p.out);
  std::istringstream csv(cli::slurp(dir / "m" / "map.csv"));
  std::string header, line, cell;
  std::getline(csv, header);
  std::vector<std::string> names;
  for (std::istringstream h(header); std::getline(h, cell, ',');) names.push_back(cell);
  bool found = false;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    for (std::istringstream l(line); std::getline(l, cell, ',');) cells.push_back(cell);
    const auto at = [&](const std::string& name) {
      const auto it = std::find(names.begin(), names.end(), name);
      return std::stod(cells.at(static_cast<std::size_t>(it - names.begin())));
    };
    if (at("x_mm") != 0 || at("y_mm") != 550) continue;
    found = true;
    for (const std::string v : {"passive", "no_passive"}) {
      const auto& fe = j["fe"][v];
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(at("fe_" + v + "_f" + std::to_string(k + 1) + "_hz"),
                  fe["frequencies_hz"][k].get<double>())
            << v << " f" << k + 1;
      EXPECT_EQ(at("fe_" + v + "_dy_m"), fe["deflection"]["y_m"].get<double>()) << v;
    }
  }
  EXPECT_TRUE(found);
}
