// A map killed with SIGKILL (or SIGINT) through the executable, then resumed: the final map.csv
// is byte-identical to an uninterrupted run's, and the resume computed only what was lost.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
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
