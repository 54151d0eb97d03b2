// Runs the stiffmap executable as a user would and checks exit statuses and messages.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Run {
  int status;
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::temp_directory_path() /
                 ("stiffmap_cli_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Run stiffmap(const std::string& args, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string(STIFFMAP_BINARY) + " " + args + " >" + out.string() + " 2>" +
                          err.string() + " </dev/null";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
}

}  // namespace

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
