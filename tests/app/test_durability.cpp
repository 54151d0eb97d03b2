// A map killed with SIGKILL (or SIGINT) through the executable, then resumed: the final map.csv
// is byte-identical to an uninterrupted run's, and the resume computed only what was lost.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path scratch(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("stiffmap_kill_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::string bin = STIFFMAP_BINARY;
  argv.push_back(bin.data());
  std::vector<std::string> a = args;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

int wait_status(pid_t pid) {
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  return raw;
}

std::vector<std::string> map_args(const fs::path& out, const std::string& threads) {
  return {"map",   "--region", "-300:300,420:680", "--grid",       "40x30",        "--threads",
          threads, "--out",    out.string(),       "--no-figures", "--checkpoint", "0.05"};
}

// Counts the data rows of a CSV text.
std::size_t rows(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n ? n - 1 : 0;
}

// Sends `sig` once the manifest names a checkpoint of `min_lines` grid lines or more.
void kill_after_checkpoint(pid_t pid, const fs::path& dir, int sig, std::size_t min_lines) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    const std::string text = slurp(dir / "summary.json");
    const auto j = nlohmann::json::parse(text, nullptr, false);
    if (!j.is_discarded() && j.contains("checkpoint") &&
        j["checkpoint"]["lines"].get<std::size_t>() >= min_lines)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, sig);
}

}  // namespace

TEST(Durability, KilledMapResumesToTheSameBytes) {
  const auto whole = scratch("whole"), killed = scratch("killed");
  ASSERT_EQ(WEXITSTATUS(wait_status(spawn(map_args(whole, "2")))), 0);
  const std::string want = slurp(whole / "map.csv");
  ASSERT_EQ(rows(want), 1200u);

  for (const int sig : {SIGKILL, SIGINT}) {
    fs::remove_all(killed);
    const pid_t pid = spawn(map_args(killed, "1"));
    ASSERT_GT(pid, 0);
    kill_after_checkpoint(pid, killed, sig, 3);
    const int raw = wait_status(pid);
    if (sig == SIGKILL) {
      ASSERT_TRUE(WIFSIGNALED(raw)) << "the map finished before the kill: make the grid larger";
    } else {
      ASSERT_TRUE(WIFEXITED(raw));
      ASSERT_EQ(WEXITSTATUS(raw), 130) << "an interrupted map exits 130";
    }
    const auto manifest = nlohmann::json::parse(slurp(killed / "summary.json"));
    EXPECT_FALSE(manifest["complete"].get<bool>());
    const std::size_t saved = manifest["checkpoint"]["lines"].get<std::size_t>();
    EXPECT_GT(saved, 0u) << "a checkpoint was made before the kill";

    std::vector<std::string> resume = map_args(killed, "2");
    resume.push_back("--resume");
    ASSERT_EQ(WEXITSTATUS(wait_status(spawn(resume))), 0) << strsignal(sig);
    EXPECT_EQ(slurp(killed / "map.csv"), want) << strsignal(sig);
    EXPECT_EQ(rows(slurp(killed / "timings.csv")), 1200u);
    const auto s = nlohmann::json::parse(slurp(killed / "summary.json"));
    EXPECT_TRUE(s["complete"].get<bool>());
    EXPECT_LE(s["run"]["poses_computed"].get<std::size_t>(), 1200u - saved * 40)
        << "the resumed run computes only the lines after the checkpoint";
  }
  fs::remove_all(whole);
  fs::remove_all(killed);
}

// SIGINT during converge's timing repeats (1000 a pose and mesh here, tens of seconds) stops it
// within a second or two, exit 130.
TEST(Durability, ConvergeStopsOnSigintInsideItsRepeats) {
  const auto out = scratch("converge");
  for (const int sig : {SIGINT, SIGTERM}) {
    fs::remove_all(out);
    const pid_t pid = spawn({"converge", "--grid", "2x2", "--elements", "1,64", "--repeats", "1000",
                             "--threads", "1", "--out", out.string()});
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const auto t0 = std::chrono::steady_clock::now();
    ::kill(pid, sig);
    const int raw = wait_status(pid);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(WIFEXITED(raw)) << strsignal(sig);
    EXPECT_EQ(WEXITSTATUS(raw), 130) << strsignal(sig);
    EXPECT_LT(s, 5) << "seconds from the signal to the exit";
  }
  fs::remove_all(out);
}

// Each figure is written to a temporary file that is fsynced before its rename, and the folder
// is fsynced after it (seen with strace, skipped without it).
TEST(Durability, FiguresAreSyncedBeforeAndAfterTheirRename) {
  if (std::system("command -v strace >/dev/null 2>&1") != 0) GTEST_SKIP() << "no strace";
  const auto dir = scratch("figures");
  fs::create_directories(dir);
  const fs::path map = dir / "map", log = dir / "trace.txt";
  ASSERT_EQ(WEXITSTATUS(wait_status(spawn({"map", "--grid", "4x3", "--region", "-100:100,500:600",
                                           "--model", "lumped", "--out", map.string()}))),
            0);
  // LeakSanitizer cannot run under ptrace (the sanitizer build): leaks are checked elsewhere.
  const std::string cmd =
      "ASAN_OPTIONS=detect_leaks=0 strace -f -qq -e "
      "trace=fsync,rename,renameat,renameat2 -o " +
      log.string() + " " + STIFFMAP_BINARY + " render " + map.string() + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::istringstream trace(slurp(log));
  // Between two renames of figures: the folder's fsync after the first, the file's before the
  // second.
  std::size_t pngs = 0, fsyncs = 0;
  for (std::string line; std::getline(trace, line);) {
    if (line.find("fsync(") != std::string::npos) {
      ++fsyncs;
    } else if (line.find("rename") != std::string::npos &&
               line.find(".png\"") != std::string::npos) {
      EXPECT_GE(fsyncs, pngs == 0 ? 1u : 2u) << line;
      ++pngs;
      fsyncs = 0;
    }
  }
  EXPECT_GE(fsyncs, 1u) << "the folder is fsynced after the last rename";
  EXPECT_GE(pngs, 3u);
  fs::remove_all(dir);
}
