// `stiffmap study` over several keys through the executable: a factorial with a tie, a sampled
// design, --resume after a kill, and every bad design refused with exit 2 before anything is
// written.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <string>
#include <thread>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using cli::expect_refused;
using cli::files_in;
using cli::scratch;
using cli::slurp;
using cli::stiffmap;

namespace {

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

}  // namespace

TEST(StudyCli, FactorialWithATieWritesOneRowPerPointAndEveryKeysColumn) {
  const auto dir = scratch();
  const auto out = dir / "out";
  const auto r = stiffmap(
      "study --param material.E_GPa --values 60,80 --param links.l2.I_mm4 --values 1000,2050 "
      "--tie links.l4.I_mm4=links.l2.I_mm4 --tie links.l4.area_mm2=2*links.l2.area_mm2 "
      "--grid 2x2 --threads 1 --out " +
          out.string(),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string csv = slurp(out / "study.csv");
  EXPECT_EQ(
      first_line(csv).substr(0, 85),
      "index,folder,material.E_GPa,links.l2.I_mm4,links.l4.I_mm4,links.l4.area_mm2,poses,rea");
  EXPECT_NE(csv.find("\n1,point_0001,60,1000,1000,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n4,point_0004,80,2050,2050,"), std::string::npos) << csv;
  for (int k = 1; k <= 4; ++k) {
    char folder[16];
    std::snprintf(folder, sizeof folder, "point_%04d", k);
    EXPECT_TRUE(fs::exists(out / folder / "map.csv")) << folder;
  }
  EXPECT_TRUE(fs::exists(out / "study.png"));
}

TEST(StudyCli, LatinHypercubeIsReproducibleFromItsSeed) {
  const auto dir = scratch();
  std::string csv[2];
  for (int k = 0; k < 2; ++k) {
    const auto out = dir / ("out" + std::to_string(k));
    const auto r = stiffmap(
        "study --param links.l2.I_mm4 --range 1000:3000 --param material.E_GPa --range 60:80 "
        "--samples 3 --design lhs --seed 42 --grid 2x2 --threads 1 --out " +
            out.string(),
        dir);
    ASSERT_EQ(r.status, 0) << r.err;
    csv[k] = slurp(out / "study.csv");
    // Two sampled keys: the metrics over the plane of the two keys, not the scatter matrix.
    EXPECT_EQ(slurp(out / "study.png").substr(1, 3), "PNG");
    EXPECT_FALSE(fs::exists(out / "study_pairs.png"));
  }
  // The design columns agree (the timing columns do not need to).
  auto design = [](const std::string& text) {
    std::string d;
    std::size_t a = text.find('\n') + 1;
    while (a < text.size()) {
      const std::size_t b = text.find('\n', a);
      std::size_t c = a;
      for (int commas = 0; commas < 4; ++commas) c = text.find(',', c) + 1;
      d += text.substr(a, c - a) + "\n";
      a = b + 1;
    }
    return d;
  };
  EXPECT_EQ(design(csv[0]), design(csv[1]));
  EXPECT_EQ(std::count(csv[0].begin(), csv[0].end(), '\n'), 4);
}

TEST(StudyCli, ResumeAfterAKillKeepsTheFinishedPoints) {
  const auto dir = scratch();
  const auto out = dir / "out";
  const std::string args =
      "study --param material.E_GPa --values 60,70,80 --param links.l2.I_mm4 --values 1000,2050 "
      "--grid 9x9 --threads 1 --out " +
      out.string();
  // Killed (SIGKILL) once the second point's folder appears: the first point is finished.
  const std::string cmd = std::string(STIFFMAP_BINARY) + " " + args + " 2>/dev/null >/dev/null &" +
                          " pid=$!; while [ ! -e " + (out / "point_0002").string() +
                          " ] && kill -0 $pid 2>/dev/null; do sleep 0.02; done; kill -9 $pid; " +
                          "wait $pid 2>/dev/null; true";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  ASSERT_TRUE(fs::exists(out / "point_0001" / "map.csv"));
  const std::string map1 = slurp(out / "point_0001" / "map.csv");
  const auto r = stiffmap(args + " --resume", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string csv = slurp(out / "study.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
  EXPECT_EQ(slurp(out / "point_0001" / "map.csv"), map1) << "point 1 reused, not recomputed";
  // Resuming the finished study changes nothing in study.csv.
  ASSERT_EQ(stiffmap(args + " --resume", dir).status, 0);
  EXPECT_EQ(slurp(out / "study.csv"), csv);
}

TEST(StudyCli, ResumeWithoutAnEarlierStudyOrWithAnotherDesignIsRefused) {
  const auto dir = scratch();
  const auto out = dir / "out";
  expect_refused(stiffmap("study --param material.E_GPa --values 60 --param links.l2.I_mm4 "
                          "--values 1000 --grid 2x2 --resume --out " +
                              out.string(),
                          dir),
                 {"--resume"});
  EXPECT_FALSE(fs::exists(out));
  ASSERT_EQ(stiffmap("study --param material.E_GPa --values 60 --param links.l2.I_mm4 --values "
                     "1000 --grid 2x2 --threads 1 --out " +
                         out.string(),
                     dir)
                .status,
            0);
  const auto before = files_in(out);
  expect_refused(stiffmap("study --param material.E_GPa --values 70 --param links.l2.I_mm4 "
                          "--values 1000 --grid 2x2 --resume --out " +
                              out.string(),
                          dir),
                 {"--resume", "another study"});
  EXPECT_EQ(files_in(out), before);
}

TEST(StudyCli, BadDesignsExitTwoWithOneMessageAndWriteNothing) {
  const auto dir = scratch();
  const auto out = dir / "out";
  const std::string tail = " --grid 2x2 --out " + out.string();
  const std::pair<std::string, std::vector<std::string>> cases[] = {
      {"--param material.E_Gpa --values 60 --param links.l2.I_mm4 --values 1",
       {"material.E_Gpa", "material.E_GPa"}},
      {"--param material.E_GPa --values 60,-5 --param links.l2.I_mm4 --values 1",
       {"--values 60,-5", "material.E_GPa", "-5"}},
      {"--param links.l2.I_mm4 --range -3000:3000 --samples 4",
       {"--range -3000:3000", "links.l2.I_mm4", "design point"}},
      {"--param links.l2.I_mm4 --range 10:3000 --samples 0", {"--samples 0"}},
      {"--param links.l2.I_mm4 --range 10:3000", {"--samples"}},
      {"--param links.l2.I_mm4 --range 10:3000 --samples 4 --design grid", {"--design grid"}},
      {"--param links.l2.I_mm4 --range 10:3000 --samples 4 --design sobol --seed 3", {"--seed"}},
      {"--param links.l2.I_mm4 --values 1000 --samples 4", {"--samples"}},
      {"--param material.E_GPa --values 60 --tie links.l4.I_mm4=links.l2.I_mn4",
       {"--tie", "links.l2.I_mn4"}},
      {"--param material.E_GPa --values 60 --tie links.l4.I_mm4", {"--tie links.l4.I_mm4"}},
      {"--param material.E_GPa --values 60 --tie links.l4.I_mm4=0*links.l2.I_mm4",
       {"--tie links.l4.I_mm4=0*links.l2.I_mm4", "links.l4.I_mm4 = 0"}},
      {"--param material.E_GPa --values 60 --param links.l2.I_mm4",
       {"links.l2.I_mm4", "exactly one"}},
      {"--values 60 --param material.E_GPa --values 70 --param links.l2.I_mm4",
       {"--values 60", "before"}},
      {"--param material.E_GPa --values 60 --values 70 --param links.l2.I_mm4 --values 1",
       {"--values 70", "second"}},
      {"--param material.E_GPa --values 60 --param links.l2.I_mm4 --range 1:2 --samples 2",
       {"--range", "mixed"}},
  };
  for (const auto& [args, named] : cases) {
    SCOPED_TRACE(args);
    const auto r = stiffmap("study " + args + tail, dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const auto& n : named) EXPECT_NE(r.err.find(n), std::string::npos) << n << ": " << r.err;
    EXPECT_FALSE(fs::exists(out));
    fs::remove_all(out);
  }
}
