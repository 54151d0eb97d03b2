#pragma once
// Runs the stiffmap executable as a user would: its exit status, stdout, stderr and wall time.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <sstream>
#include <string>

namespace cli {

namespace fs = std::filesystem;

struct Run {
  int status;  // 124: killed after the time limit (a hang)
  std::string out;
  std::string err;
  double seconds;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh empty folder named after the running test.
inline fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::temp_directory_path() /
                 ("stiffmap_cli_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// `args` is shell text; the run is killed after 60 s so that a hang fails instead of blocking.
inline Run stiffmap(const std::string& args, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = "timeout -k 5 60 " + std::string(STIFFMAP_BINARY) + " " + args + " >" +
                          out.string() + " 2>" + err.string() + " </dev/null";
  const auto t0 = std::chrono::steady_clock::now();
  const int raw = std::system(cmd.c_str());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err), s};
}

// Every file under `dir` (relative name -> content): equal snapshots mean nothing was written.
inline std::map<std::string, std::string> files_in(const fs::path& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return files;
}

// Bad input: exit 2, one line on stderr naming each of `named`, nothing on stdout, and well
// within the time limit.
inline void expect_refused(const Run& r, std::initializer_list<std::string> named) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one message:\n" << r.err;
  for (const auto& n : named) EXPECT_NE(r.err.find(n), std::string::npos) << n << ": " << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_LT(r.seconds, 20);
}

}  // namespace cli
