// `mpirun -n N stiffmap map|study` against one process: the same files, bad input refused on
// every rank with nothing written, a failing rank failing the run with its message, an interrupt
// resumed. Runs the executable under Debian's OpenMPI (mpirun), as a cluster user would.
#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>
#include <thread>

#include "../app/cli_run.hpp"
#include "io/bytes.hpp"

namespace {

namespace fs = std::filesystem;
using cli::files_in;

using cli::scratch;
using cli::slurp;

// Containers often forbid the cross-memory attach OpenMPI's shared-memory transport tries
// first; copying through the shared segment works everywhere.
std::string mpirun(int ranks) {
  return std::string(STIFFMAP_MPIEXEC) +
         " --allow-run-as-root --oversubscribe --mca btl_vader_single_copy_mechanism none -n " +
         std::to_string(ranks) + " ";
}

// As cli::stiffmap, the executable started by mpirun with `ranks` ranks.
cli::Run ranks_run(int ranks, const std::string& args, const fs::path& dir,
                   const std::string& env = "") {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = env + " timeout -k 5 120 " + mpirun(ranks) + STIFFMAP_BINARY + " " +
                          args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const auto t0 = std::chrono::steady_clock::now();
  const int raw = std::system(cmd.c_str());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err), s};
}

// stiffmap's own lines of stderr (mpirun adds its own about a non-zero exit).
std::vector<std::string> own_lines(const std::string& err) {
  std::vector<std::string> lines;
  std::istringstream in(err);
  for (std::string l; std::getline(in, l);)
    if (l.rfind("stiffmap", 0) == 0) lines.push_back(l);
  return lines;
}

// summary.json without what differs between any two runs (times, the machine).
nlohmann::json steady_summary(const fs::path& file) {
  nlohmann::json s = nlohmann::json::parse(slurp(file));
  for (const char* k : {"run", "timing_us", "environment"}) s.erase(k);
  if (s.contains("checkpoint")) s["checkpoint"].erase("timings_csv_bytes");
  return s;
}

// study.csv without the timing columns.
std::string steady_study_csv(const fs::path& file) {
  std::istringstream in(slurp(file));
  std::string header, out;
  std::getline(in, header);
  std::vector<bool> keep;
  std::istringstream h(header);
  for (std::string c; std::getline(h, c, ',');)
    keep.push_back(c.find("_us_median") == std::string::npos);
  for (std::string line = header; !line.empty() || std::getline(in, line); line.clear()) {
    std::istringstream cells(line);
    std::size_t i = 0;
    for (std::string c; std::getline(cells, c, ','); ++i)
      if (i < keep.size() && keep[i]) out += c + ",";
    out += "\n";
  }
  return out;
}

const std::string kMap = "map --grid 9x7";

TEST(Ranks, MapOnOneTwoAndThreeRanksWritesTheFilesOfOneProcess) {
  const fs::path dir = scratch();
  const cli::Run one = cli::stiffmap(kMap + " --threads 1 --out " + (dir / "one").string(), dir);
  ASSERT_EQ(one.status, 0) << one.err;
  for (int n : {1, 2, 3}) {
    const fs::path out = dir / ("n" + std::to_string(n));
    const std::string threads = n == 3 ? " --threads 2" : " --threads 1";
    const cli::Run r = ranks_run(n, kMap + threads + " --out " + out.string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(slurp(out / "map.csv"), slurp(dir / "one" / "map.csv")) << n << " ranks";
    EXPECT_EQ(steady_summary(out / "summary.json"), steady_summary(dir / "one" / "summary.json"));
    for (const auto& [name, bytes] : files_in(dir / "one"))
      if (name.ends_with(".png")) {
        EXPECT_EQ(slurp(out / name), bytes) << name << ", " << n;
      }
    // One progress and one result line from rank 0 only.
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
}

TEST(Ranks, StudyOnOneTwoAndThreeRanksWritesTheFilesOfOneProcess) {
  const fs::path dir = scratch();
  const std::string study =
      "study --param material.E_GPa --values 60,69,80 --param links.l2.I_mm4 --values "
      "10000,14700 --grid 5x4 --threads 1 --out ";
  const cli::Run one = cli::stiffmap(study + (dir / "one").string(), dir);
  ASSERT_EQ(one.status, 0) << one.err;
  for (int n : {1, 2, 3}) {
    const fs::path out = dir / ("n" + std::to_string(n));
    const cli::Run r = ranks_run(n, study + out.string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(steady_study_csv(out / "study.csv"), steady_study_csv(dir / "one" / "study.csv"));
    for (int k = 1; k <= 6; ++k) {
      const std::string folder = "point_000" + std::to_string(k);
      EXPECT_EQ(slurp(out / folder / "map.csv"), slurp(dir / "one" / folder / "map.csv"))
          << folder << ", " << n << " ranks";
      EXPECT_EQ(steady_summary(out / folder / "summary.json"),
                steady_summary(dir / "one" / folder / "summary.json"));
    }
  }
}

TEST(Ranks, BadInputIsRefusedOnRankZeroAndNothingIsWritten) {
  const fs::path dir = scratch();
  const fs::path out = dir / "out";
  const struct {
    std::string args, named;
  } cases[] = {
      {"map --grid 5x4 --set fe.bogus=1 --out " + out.string(), "fe.bogus"},
      {"map --grid 5x4 --set material.E_GPa=-1 --out " + out.string(), "material.E_GPa"},
      {"map --grid 1x4 --out " + out.string(), "--grid"},
      {"study --param links.bogus --values 1,2 --grid 5x4 --out " + out.string(), "links.bogus"},
      {"study --param material.E_GPa --values 60,-1 --grid 5x4 --out " + out.string(),
       "material.E_GPa"},
      {"study --param material.E_GPa --range 60:80 --samples 0 --grid 5x4 --out " + out.string(),
       "--samples"},
  };
  for (const auto& c : cases) {
    const cli::Run r = ranks_run(2, c.args, dir);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.err;
    const auto lines = own_lines(r.err);
    ASSERT_EQ(lines.size(), 1u) << c.args << "\n" << r.err;
    EXPECT_NE(lines[0].find(c.named), std::string::npos) << lines[0];
    EXPECT_FALSE(fs::exists(out)) << c.args;
    EXPECT_LT(r.seconds, 30);
  }
}

TEST(Ranks, AFailingRankFailsTheRunWithItsMessageAndTheMapResumes) {
  const fs::path dir = scratch();
  const fs::path out = dir / "out";
  const std::string map = "map --step 10 --threads 1 --no-figures --out " + out.string();
  const cli::Run r = ranks_run(2, map, dir, "STIFFMAP_TEST_FAIL_RANK=1");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("rank 1: failure injected by STIFFMAP_TEST_FAIL_RANK"), std::string::npos)
      << r.err;
  EXPECT_LT(r.seconds, 60);
  EXPECT_FALSE(nlohmann::json::parse(slurp(out / "summary.json"))["complete"].get<bool>());
  const cli::Run resumed = ranks_run(2, map + " --resume", dir);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  const cli::Run one =
      cli::stiffmap(map.substr(0, map.find("--out")) + "--out " + (dir / "one").string(), dir);
  ASSERT_EQ(one.status, 0) << one.err;
  EXPECT_EQ(slurp(out / "map.csv"), slurp(dir / "one" / "map.csv"));

  const cli::Run s =
      ranks_run(2,
                "study --param material.E_GPa --values 60,69,80,90 --grid 5x4 --out " +
                    (dir / "study").string(),
                dir, "STIFFMAP_TEST_FAIL_RANK=1");
  EXPECT_EQ(s.status, 1) << s.err;
  EXPECT_NE(s.err.find("rank 1: failure injected"), std::string::npos) << s.err;
}

TEST(Ranks, InterruptedOnTwoRanksThenResumedEqualsOneProcess) {
  const fs::path dir = scratch();
  const fs::path out = dir / "out";
  const std::string map = "map --step 2.5 --threads 1 --no-figures --checkpoint 0.05 --out ";
  const std::string cmd = mpirun(2) + STIFFMAP_BINARY + " " + map + out.string() + " >" +
                          (dir / "o.txt").string() + " 2>" + (dir / "e.txt").string();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(900));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(fs::exists(out / "summary.json")) << slurp(dir / "e.txt");
  // Interrupted, not finished: else this test proves nothing.
  ASSERT_FALSE(nlohmann::json::parse(slurp(out / "summary.json"))["complete"].get<bool>())
      << slurp(dir / "e.txt");
  const cli::Run resumed = ranks_run(2, map + out.string() + " --resume", dir);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  const cli::Run one = cli::stiffmap(map + (dir / "one").string(), dir);
  ASSERT_EQ(one.status, 0) << one.err;
  EXPECT_EQ(slurp(out / "map.csv"), slurp(dir / "one" / "map.csv"));
}

TEST(Bytes, RoundTripAndACutMessageIsRefused) {
  stiffmap::io::ByteWriter w;
  w.u64(42);
  w.f64(-0.1);
  w.text("map.csv rows\n");
  const std::string bytes = w.bytes();
  stiffmap::io::ByteReader r(bytes);
  EXPECT_EQ(r.u64(), 42u);
  EXPECT_EQ(r.f64(), -0.1);
  EXPECT_EQ(r.text(), "map.csv rows\n");
  const std::string cut = bytes.substr(0, bytes.size() - 3);
  stiffmap::io::ByteReader c(cut);
  c.u64();
  c.f64();
  EXPECT_THROW(c.text(), std::runtime_error);
}

}  // namespace
