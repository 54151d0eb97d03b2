// Every class of bad input of issue 16 through the executable: exit 2, one message naming the
// cause, nothing written, and no hang (each run is killed after 60 s and must end within 20).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using cli::expect_refused;
using cli::files_in;
using cli::scratch;
using cli::slurp;
using cli::stiffmap;

namespace {

const std::string kSmallMap = "map --grid 4x3 --region -100:100,500:600 --no-figures";
constexpr std::size_t kNx = 4;

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::string shell_arg(const fs::path& p) {
  std::string s(1, '\'');
  s += p.string();
  s += '\'';
  return s;
}

// A complete map folder, computed once for the suite, and copies of it to damage.
class RenderAndResume : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = new fs::path(fs::temp_directory_path() /
                         ("stiffmap_cli_folder_" + std::to_string(::getpid())));
    fs::remove_all(*base_);
    fs::create_directories(*base_);
    const auto r = stiffmap(kSmallMap + " --out " + shell_arg(*base_ / "map"), *base_);
    ASSERT_EQ(r.status, 0) << r.err;
    fs::remove(*base_ / "stdout.txt");
    fs::remove(*base_ / "stderr.txt");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*base_);
    delete base_;
  }
  // A copy of the map folder under this test's scratch folder.
  fs::path copy() {
    const fs::path to = dir_ / "map";
    fs::copy(*base_ / "map", to, fs::copy_options::recursive);
    return to;
  }
  fs::path dir_ = scratch();
  static fs::path* base_;
};
fs::path* RenderAndResume::base_ = nullptr;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  for (std::size_t a = 0, b; (b = text.find('\n', a)) != std::string::npos; a = b + 1)
    lines.push_back(text.substr(a, b - a + 1));
  return lines;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l;
  return s;
}

}  // namespace

TEST(BadInput, IntegerKeysBeyondTheirTypeOrTheMeshLimitAreRefused) {
  const auto dir = scratch();
  const auto out = dir / "out";
  for (const std::string set :
       {"fe.elements_per_link=4294967297", "fe.modes=4294967302", "fe.modes=-1",
        "fe.elements_per_link=99999999999999999999", "fe.modes=2147483648"}) {
    SCOPED_TRACE(set);
    const auto r = stiffmap("--set " + set + " map --grid 2x2 --out " + shell_arg(out), dir);
    expect_refused(r, {set.substr(0, set.find('='))});
    EXPECT_FALSE(fs::exists(out));
  }
  for (const std::string set : {"fe.elements_per_link=10001", "fe.element_length_mm=1e-300"}) {
    SCOPED_TRACE(set);
    const auto r = stiffmap("--set " + set + " point 0 550", dir);
    expect_refused(r, {set.substr(0, set.find('=')), "bytes"});
  }
  const auto converge = stiffmap("converge --elements 1,100000 --out " + shell_arg(out), dir);
  expect_refused(converge, {"--elements", "MB"});
  EXPECT_FALSE(fs::exists(out));
  write(dir / "big.toml", "[fe]\nmodes = 9223372036854775808\n");
  const auto r =
      stiffmap("--config " + shell_arg(dir / "big.toml") + " map --out " + shell_arg(out), dir);
  expect_refused(r, {"big.toml"});
  EXPECT_FALSE(fs::exists(out));
}

TEST(BadInput, ThreadCountsAreBoundedInEveryCommand) {
  const auto dir = scratch();
  const auto out = dir / "out";
  const std::vector<std::string> commands = {
      "map --grid 5x3", "converge --grid 2x2 --elements 1,2",
      "study --param material.E_GPa --values 60,70 --grid 2x2"};
  for (const auto& command : commands)
    for (const std::string threads : {"100000", "-1", "2147483648"}) {
      SCOPED_TRACE(command + " --threads " + threads);
      const auto r = stiffmap(command + " --threads " + threads + " --out " + shell_arg(out), dir);
      expect_refused(r, {"--threads"});
      EXPECT_FALSE(fs::exists(out));
    }
}

TEST_F(RenderAndResume, RenderRangesMustBeFiniteAndOrdered) {
  const auto map = copy();
  const auto before = files_in(map);
  for (const std::string option : {"--deflection-range", "--frequency-range"})
    for (const std::string range :
         {"0:inf", "nan:1", "5:1", "1:1", "-1e308:1e308", "a:b", "0:1e-50", "0:1e-320",
          "1e-40:1e-39", "1e-45:2e-45", "1e6:1.0000000001e6", "1e31:2e31", ""}) {
      SCOPED_TRACE(option + " " + range);
      expect_refused(stiffmap("render " + shell_arg(map) + " " + option + " '" + range + "'", dir_),
                     {option});
    }
  for (const std::string half : {"inf", "-1", "1e300", "1e-40"}) {
    SCOPED_TRACE(half);
    expect_refused(stiffmap("render " + shell_arg(map) + " --error-range " + half, dir_),
                   {"--error-range"});
  }
  EXPECT_EQ(files_in(map), before) << "nothing written";
}

TEST_F(RenderAndResume, RenderSizesOutsideTheLimitsAreRefusedAtOnce) {
  const auto map = copy();
  const auto before = files_in(map);
  struct Case {
    std::string args, named;
  };
  for (const Case& c : std::vector<Case>{{"--width 2147483647 --height 2147483647", "--width"},
                                         {"--width 10 --height 10", "--width 10"},
                                         {"--width 499", "--width 499"},
                                         {"--height 399", "--height 399"},
                                         {"--width 10001", "--width 10001"},
                                         {"--height 2147483647", "--height 2147483647"},
                                         {"--width 0", "--width 0"},
                                         {"--width -1", "--width -1"},
                                         {"--width 99999999999", "--width"}}) {
    SCOPED_TRACE(c.args);
    expect_refused(stiffmap("render " + shell_arg(map) + " " + c.args, dir_), {c.named});
  }
  EXPECT_EQ(files_in(map), before) << "nothing written";
}

// The smallest size accepted is one the figures' layout fits in.
TEST_F(RenderAndResume, RenderDrawsEveryFigureAtTheSmallestSize) {
  const auto map = copy();
  const auto r = stiffmap("render " + shell_arg(map) + " --width 500 --height 400", dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(map / "modes.png")) << r.out;
  EXPECT_TRUE(fs::exists(map / "error_frequency.png")) << r.out;
}

TEST_F(RenderAndResume, RenderTooSmallNamesTheOptionTheValueAndTheMinimum) {
  const auto map = copy();
  const auto before = files_in(map);
  const auto w = stiffmap("render " + shell_arg(map) + " --width 10 --height 10", dir_);
  expect_refused(w, {"--width 10", "500"});
  const auto h = stiffmap("render " + shell_arg(map) + " --width 800 --height 10", dir_);
  expect_refused(h, {"--height 10", "400"});
  EXPECT_EQ(files_in(map), before) << "nothing written";
}

TEST(BadInput, ConfigMustBeARegularReadableFile) {
  const auto dir = scratch();
  const auto out = dir / "out";
  fs::create_directories(dir / "folder");
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  write(dir / "unreadable.toml", "[material]\nE_GPa = 70\n");
  fs::permissions(dir / "unreadable.toml", fs::perms::none);
  struct Case {
    std::string path, named;
  };
  std::vector<Case> cases = {{(dir / "folder").string(), "folder"},
                             {(dir / "fifo").string(), "not a regular file"},
                             {"/proc/self/mem", "cannot read"},
                             {"", "no file named"},
                             {(dir / "missing.toml").string(), "no such file"}};
  if (::geteuid() != 0) cases.push_back({(dir / "unreadable.toml").string(), "ermission denied"});
  for (const auto& c : cases) {
    SCOPED_TRACE(c.path);
    const auto r = stiffmap("--config " + shell_arg(c.path) + " map --out " + shell_arg(out), dir);
    expect_refused(r, {"--config", c.named});
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(BadInput, OutMustBeACreatableFolderInEveryCommand) {
  const auto dir = scratch();
  write(dir / "file", "x");
  const std::vector<std::string> commands = {
      "map --grid 2x2", "converge --grid 2x2 --elements 1,2",
      "study --param material.E_GPa --values 60,70 --grid 2x2"};
  for (const auto& command : commands)
    for (const fs::path& out : {dir / "file", fs::path(), dir / "file" / "sub",
                                fs::path("/proc/stiffmap_cannot_be_made")}) {
      SCOPED_TRACE(command + " --out " + out.string());
      expect_refused(stiffmap(command + " --out " + shell_arg(out), dir), {"--out"});
    }
  EXPECT_EQ(slurp(dir / "file"), "x");
  EXPECT_FALSE(fs::exists("/proc/stiffmap_cannot_be_made"));
}

TEST(BadInput, ConvergeOutsideTheWorkspaceIsRefusedBeforeWriting) {
  const auto dir = scratch();
  const auto out = dir / "out";
  const auto r = stiffmap(
      "converge --region 2000:2100,2000:2100 --grid 2x2 --elements 1,2 --out " + shell_arg(out),
      dir);
  expect_refused(r, {"--region"});
  EXPECT_FALSE(fs::exists(out));
}

TEST(BadInput, AStepGivingTooManyPointsOrNoneIsRefused) {
  const auto dir = scratch();
  const auto out = dir / "out";
  for (const std::string command : {"map", "study --param material.E_GPa --values 60,70"})
    for (const std::string step : {"1e-300", "1e-3", "0", "nan"}) {
      SCOPED_TRACE(command + " --step " + step);
      expect_refused(stiffmap(command + " --step " + step + " --out " + shell_arg(out), dir),
                     {"--step"});
      EXPECT_FALSE(fs::exists(out));
    }
}

TEST(BadInput, AGridOneWideIsRefusedBeforeWritingUnlessNoFigures) {
  const auto dir = scratch();
  const auto out = dir / "out";
  fs::create_directories(out);
  write(out / "workspace.png", "an earlier map's figure");
  const auto before = files_in(out);
  for (const std::string grid :
       {"--grid 1x5 --region 0:0,450:650", "--grid 5x1 --region -100:100,550:550",
        "--grid 1x1 --region 0:0,550:550"}) {
    SCOPED_TRACE(grid);
    expect_refused(stiffmap("map " + grid + " --out " + shell_arg(out), dir), {"--no-figures"});
    EXPECT_EQ(files_in(out), before);
  }
  const auto r = stiffmap("map --grid 1x3 --region 0:0,450:650 --model lumped --no-figures --out " +
                              shell_arg(dir / "line"),
                          dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "line" / "map.csv"));
}

// Damage a crash or an edit could leave: `render` and `--resume` refuse it naming the file, and
// leave the folder as it was.
TEST_F(RenderAndResume, DamagedFoldersAreRefusedByRenderAndResume) {
  const fs::path base = copy();
  const std::string map_csv = slurp(base / "map.csv");
  const std::string summary = slurp(base / "summary.json");
  const auto lines = lines_of(map_csv);
  ASSERT_EQ(lines.size(), 1 + 3 * kNx);
  struct Damage {
    std::string what, file, text, named;
  };
  std::vector<Damage> damages;
  damages.push_back({"cut row", "map.csv", map_csv.substr(0, map_csv.size() - 9), "map.csv"});
  auto dup = lines;
  for (std::size_t k = 0; k < kNx; ++k) dup[1 + kNx + k] = dup[1 + k];
  damages.push_back({"duplicated block", "map.csv", joined(dup), "map.csv line"});
  auto rotated = lines;
  std::rotate(rotated.begin() + 1, rotated.begin() + 2, rotated.begin() + 1 + kNx);
  damages.push_back({"rotated rows", "map.csv", joined(rotated), "map.csv line"});
  auto renamed = lines;
  renamed[0].replace(0, 4, "X_mm");
  damages.push_back({"renamed header", "map.csv", joined(renamed), "map.csv"});
  damages.push_back({"corrupt summary.json", "summary.json", summary.substr(0, summary.size() / 2),
                     "summary.json"});
  std::string empty_grid = summary;
  const auto xs = empty_grid.find("\"x_mm\"");
  ASSERT_NE(xs, std::string::npos);
  const auto open = empty_grid.find('[', xs), close = empty_grid.find(']', xs);
  empty_grid.erase(open + 1, close - open - 1);
  damages.push_back({"empty grid", "summary.json", empty_grid, "summary.json"});
  for (const std::string nx : {"1000000000000", "3"}) {
    std::string edited = summary;
    const auto at = edited.find("\"nx\": 4");
    ASSERT_NE(at, std::string::npos);
    edited.replace(at, 8, "\"nx\": " + nx);
    damages.push_back({"grid.nx " + nx, "summary.json", edited, "summary.json"});
  }
  const std::string timings = slurp(base / "timings.csv");
  damages.push_back(
      {"timings.csv cut", "timings.csv", timings.substr(0, timings.size() - 3), "timings.csv"});

  int n = 0;
  for (const auto& d : damages) {
    SCOPED_TRACE(d.what);
    const fs::path folder = dir_ / ("damaged" + std::to_string(n++));
    fs::copy(base, folder, fs::copy_options::recursive);
    write(folder / d.file, d.text);
    const auto before = files_in(folder);
    expect_refused(stiffmap("render " + shell_arg(folder), dir_), {d.named});
    EXPECT_EQ(files_in(folder), before) << "render wrote nothing";
    expect_refused(stiffmap(kSmallMap + " --resume --out " + shell_arg(folder), dir_), {d.named});
    EXPECT_EQ(files_in(folder), before) << "--resume wrote nothing";
  }
}

TEST_F(RenderAndResume, ResumeOfACompleteUndamagedFolderSucceeds) {
  const fs::path map = copy();
  const std::string map_csv = slurp(map / "map.csv");
  const auto r = stiffmap(kSmallMap + " --resume --out " + shell_arg(map), dir_);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(map / "map.csv"), map_csv);
}

namespace {

// An --out holding an earlier run's files, which a refused run must leave as they were.
fs::path prefilled(const fs::path& out) {
  fs::create_directories(out);
  write(out / "summary.json", "{\"an earlier\": \"summary\"}\n");
  write(out / "map.csv", "x_mm,y_mm\n");
  write(out / "workspace.png", "an earlier map's figure");
  return out;
}

// `command` refused naming `named`, into a new --out (not created) and a pre-filled one (left
// as it was).
void expect_refused_before_writing(const std::string& command,
                                   std::initializer_list<std::string> named, const fs::path& dir) {
  const fs::path fresh = dir / "new", old = prefilled(dir / "old");
  const auto before = files_in(old);
  expect_refused(stiffmap(command + " --out " + shell_arg(fresh), dir), named);
  EXPECT_FALSE(fs::exists(fresh));
  expect_refused(stiffmap(command + " --out " + shell_arg(old), dir), named);
  EXPECT_EQ(files_in(old), before) << "the pre-filled --out is left as it was";
}

}  // namespace

TEST(BadInput, RegionsWhoseGridOverflowsOrRepeatsAreRefusedInEveryCommand) {
  const auto dir = scratch();
  const std::vector<std::string> commands = {
      "map --grid 5x3", "budget --grid 5x3", "converge --grid 5x3 --elements 1,2",
      "study --param material.E_GPa --values 60,70 --grid 5x3"};
  for (const auto& command : commands)
    for (const std::string region : {"-1e308:1e308,450:650", "100:100.00000000000003,450:650",
                                     "-250:250,550:550.0000000000001", "-250:250,-1e308:1e308"}) {
      SCOPED_TRACE(command + " --region " + region);
      expect_refused_before_writing(command + " --region " + region, {"--region"}, dir);
    }
  for (const std::string command : {"map", "study --param material.E_GPa --values 60,70"}) {
    SCOPED_TRACE(command);
    expect_refused_before_writing(command + " --region -1e308:1e308,450:650 --step 5", {"--region"},
                                  dir);
  }
}

TEST(BadInput, StudyAndBudgetOutsideTheWorkspaceAreRefusedBeforeWriting) {
  const auto dir = scratch();
  for (const std::string command :
       {"budget --grid 2x2", "study --param material.E_GPa --values 60,70 --grid 2x2",
        "study --param links.l1.length_mm --values 300,350 --grid 2x2",
        "converge --grid 2x2 --elements 1,2"}) {
    SCOPED_TRACE(command);
    expect_refused_before_writing(command + " --region 2000:2100,2000:2100", {"--region", "none"},
                                  dir);
  }
}

TEST(BadInput, ConvergeRepeatsAreBounded) {
  const auto dir = scratch();
  for (const std::string repeats : {"1001", "1000000000", "0", "-1"}) {
    SCOPED_TRACE(repeats);
    expect_refused_before_writing("converge --grid 2x2 --elements 1,2 --repeats " + repeats,
                                  {"--repeats", "1000"}, dir);
  }
}

// Files of a map folder that are no regular file, or cannot be read: `render` and `--resume`
// refuse them naming the file, without blocking on a FIFO, and change nothing.
TEST_F(RenderAndResume, MapFolderFilesAreReadOnlyWhenRegularAndReadable) {
  const fs::path base = copy();
  struct Case {
    std::string what, file, named;
  };
  const std::vector<Case> cases = {{"fifo", "summary.json", "summary.json: is not a regular file"},
                                   {"fifo", "map.csv", "map.csv: is not a regular file"},
                                   {"fifo", "timings.csv", "timings.csv: is not a regular file"},
                                   {"folder", "summary.json", "summary.json: is a folder"},
                                   {"folder", "map.csv", "map.csv: is a folder"},
                                   {"mem", "summary.json", "summary.json: cannot read it"}};
  int n = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what + " as " + c.file);
    const fs::path folder = dir_ / ("odd" + std::to_string(n++));
    fs::copy(base, folder, fs::copy_options::recursive);
    fs::remove(folder / c.file);
    if (c.what == "fifo")
      ASSERT_EQ(::mkfifo((folder / c.file).c_str(), 0600), 0);
    else if (c.what == "folder")
      fs::create_directories(folder / c.file / "inside");
    else
      fs::create_symlink("/proc/self/mem", folder / c.file);
    const auto before = files_in(folder);
    expect_refused(stiffmap("render " + shell_arg(folder), dir_), {c.named});
    EXPECT_EQ(files_in(folder), before) << "render wrote nothing";
    expect_refused(stiffmap(kSmallMap + " --resume --out " + shell_arg(folder), dir_), {c.named});
    EXPECT_EQ(files_in(folder), before) << "--resume wrote nothing";
  }
}

TEST(BadInput, EmptyValuesAreRefusedNotTakenForOptionsLeftOut) {
  const auto dir = scratch();
  struct Case {
    std::string command, option;
  };
  for (const Case& c :
       std::vector<Case>{{"map --grid ''", "--grid"},
                         {"map --grid 5x3 --model ''", "--model"},
                         {"map --grid 5x3 --region ''", "--region"},
                         {"budget --steps ''", "--steps"},
                         {"budget --grid ''", "--grid"},
                         {"converge --grid '' --elements 1,2", "--grid"},
                         {"converge --grid 2x2 --elements ''", "--elements"},
                         {"study --param material.E_GPa --values 60,70 --grid ''", "--grid"},
                         {"study --param material.E_GPa --values ''", "--values"}}) {
    SCOPED_TRACE(c.command);
    expect_refused_before_writing(c.command, {c.option + " ''"}, dir);
  }
  const auto before = files_in(dir);
  for (const std::string command : {"point 0 550 --vtu ''", "point '' 550"}) {
    SCOPED_TRACE(command);
    const auto r = stiffmap(command, dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("''"), std::string::npos) << r.err;
  }
  auto strip = [](std::map<std::string, std::string> files) {
    files.erase("stdout.txt");
    files.erase("stderr.txt");
    return files;
  };
  EXPECT_EQ(strip(files_in(dir)), strip(before)) << "point wrote nothing";
}

TEST(BadInput, MessagesShowTheValueGiven) {
  const auto dir = scratch();
  expect_refused_before_writing("map --grid 5x3 --checkpoint nan", {"--checkpoint nan"}, dir);
  expect_refused_before_writing("budget --grid 5x3 --checkpoint nan", {"--checkpoint nan"}, dir);
  expect_refused_before_writing(
      "study --param material.E_GPa --range 60:80 --samples -1 --grid 2x2", {"--samples -1"}, dir);
  expect_refused_before_writing("study --param material.E_GPa --range 60:80 --samples 0 --grid 2x2",
                                {"--samples 0"}, dir);
}

// A grid whose figure fields or kept records would exceed the memory limit is refused at once,
// with the bytes it would need.
TEST(BadInput, GridsNeedingTooMuchMemoryAreRefusedWithTheBytes) {
  const auto dir = scratch();
  for (const std::string command :
       {"map --grid 10000x10000", "map --grid 10000x10000 --model lumped",
        "study --param material.E_GPa --values 60,70 --grid 10000x10000",
        "budget --grid 10000x10000"}) {
    SCOPED_TRACE(command);
    expect_refused_before_writing(command, {"--grid 10000x10000", "bytes", "limit"}, dir);
  }
}

TEST_F(RenderAndResume, RenderSizeRefusalsNameTheBytes) {
  const auto map = copy();
  const auto before = files_in(map);
  expect_refused(
      stiffmap("render " + shell_arg(map) + " --width 2147483647 --height 2147483647", dir_),
      {"--width 2147483647", "bytes"});
  EXPECT_EQ(files_in(map), before) << "nothing written";
}

// A file a job appends to that is a FIFO or a folder in --out: refused before the folder is
// changed (a FIFO once blocked the map for ever, after its older figures were removed).
TEST(BadInput, OutputFilesThatAreNoRegularFileAreRefusedBeforeWriting) {
  const auto dir = scratch();
  struct Case {
    std::string command, file;
  };
  int n = 0;
  for (const Case& c : std::vector<Case>{{"map --grid 5x3", "map.csv"},
                                         {"map --grid 5x3", "timings.csv"},
                                         {"budget --grid 2x2", "budget.csv"}})
    for (const bool fifo : {true, false}) {
      SCOPED_TRACE(c.command + ", " + c.file + (fifo ? " a FIFO" : " a folder"));
      const fs::path out = prefilled(dir / ("out" + std::to_string(n++)));
      fs::remove(out / c.file);
      if (fifo) {
        ASSERT_EQ(::mkfifo((out / c.file).c_str(), 0600), 0);
      } else {
        fs::create_directories(out / c.file);
        write(out / c.file / "inside", "x");
      }
      const auto before = files_in(out);
      expect_refused(stiffmap(c.command + " --out " + shell_arg(out), dir), {c.file, "--out"});
      EXPECT_EQ(files_in(out), before);
    }
}
