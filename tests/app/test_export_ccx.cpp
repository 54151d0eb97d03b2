// `stiffmap export-ccx` through the executable: a deck written whole, bad input refused with
// exit 2 and one message naming the option and the value, nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_run.hpp"

namespace fs = std::filesystem;

namespace {

TEST(ExportCcx, WritesTheDeckOfEachVariant) {
  const fs::path dir = cli::scratch();
  for (const std::string v : {"passive", "no_passive"}) {
    const fs::path deck = dir / (v + ".inp");
    const cli::Run r =
        cli::stiffmap("export-ccx -250 650 --variant " + v + " --out " + deck.string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const std::string text = cli::slurp(deck);
    EXPECT_EQ(text.rfind("*HEADING\n", 0), 0u);
    EXPECT_NE(text.find("*FREQUENCY\n6\n"), std::string::npos);
    EXPECT_NE(text.find("variant " + v), std::string::npos);
    EXPECT_EQ(text.find("E_STUB") != std::string::npos, v == "passive");
  }
  fs::remove_all(dir);
}

TEST(ExportCcx, BadInputIsRefusedAndNothingIsWritten) {
  const fs::path dir = cli::scratch();
  const std::string out = (dir / "pose.inp").string();
  const auto before = cli::files_in(dir);
  cli::expect_refused(cli::stiffmap("export-ccx 0 550 --variant both --out " + out, dir),
                      {"--variant", "both", "passive"});
  cli::expect_refused(
      cli::stiffmap("export-ccx 0 550 --out " + (dir / "no/pose.inp").string(), dir),
      {"--out", "does not exist"});
  cli::expect_refused(cli::stiffmap("export-ccx 0 550 --out " + (dir / "pose.txt").string(), dir),
                      {"--out", ".inp"});
  cli::expect_refused(cli::stiffmap("export-ccx 0 550 --modes 0 --out " + out, dir),
                      {"--modes", "0"});
  cli::expect_refused(cli::stiffmap("export-ccx 0 550 --set fe.mass=lumped --out " + out, dir),
                      {"fe.mass", "consistent"});
  cli::expect_refused(cli::stiffmap("export-ccx 0 x550 --out " + out, dir), {"Y_MM=x550"});
  cli::expect_refused(cli::stiffmap("export-ccx 0 550 --out /proc/stiffmap_x.inp", dir),
                      {"--out /proc/stiffmap_x.inp", "cannot create a file"});
  cli::expect_refused(cli::stiffmap("export-ccx 0 550 --out ''", dir), {"--out"});
  const cli::Run far = cli::stiffmap("export-ccx 0 2000 --out " + out, dir);
  EXPECT_EQ(far.status, 3) << far.err;
  // Only the runs' own stdout/stderr captures are new.
  auto after = cli::files_in(dir);
  after.erase("stdout.txt");
  after.erase("stderr.txt");
  EXPECT_EQ(after, before);
  fs::remove_all(dir);
}

}  // namespace
