// What users see does not change under refactoring: map, converge, study and point outputs of
// small runs, with every timing and machine field removed, equal the bytes stored in golden/.
// STIFFMAP_UPDATE_GOLDEN=1 rewrites golden/ (only when an output is meant to change).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kGolden = fs::path(STIFFMAP_SOURCE_DIR) / "tests/app/golden";

bool ends_with(const std::string& s, const std::string& t) {
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

bool is_timing(const std::string& name) {
  return name == "environment" || name == "run" || name == "timing_us" || name == "seconds" ||
         name == "repeats" || ends_with(name, "_us") || ends_with(name, "_us_median") ||
         ends_with(name, "_repeats") || ends_with(name, "_ns") || name == "timings_csv_bytes";
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void strip(nlohmann::ordered_json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      if (is_timing(it.key())) {
        it = j.erase(it);
      } else {
        strip(it.value());
        ++it;
      }
    }
  } else if (j.is_array()) {
    for (auto& e : j) strip(e);
  }
}

std::string normal_json(const std::string& text) {
  auto j = nlohmann::ordered_json::parse(text);
  strip(j);
  return j.dump(1) + "\n";
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> c;
  std::size_t a = 0;
  while (true) {
    const auto b = line.find(',', a);
    c.push_back(line.substr(a, b == std::string::npos ? b : b - a));
    if (b == std::string::npos) return c;
    a = b + 1;
  }
}

std::string normal_csv(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  std::vector<bool> keep;
  bool header = true;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    if (header) {
      for (const auto& c : cells) keep.push_back(!is_timing(c));
      header = false;
    }
    std::string row;
    bool first = true;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i < keep.size() && !keep[i]) continue;
      if (!first) row += ',';
      row += cells[i];
      first = false;
    }
    out += row + "\n";
  }
  return out;
}

int run(const std::string& args, const fs::path& stdout_file = "/dev/null") {
  const std::string cmd =
      std::string(STIFFMAP_BINARY) + " " + args + " >" + stdout_file.string() + " 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

void check(const fs::path& produced, const std::string& golden_name, bool json) {
  ASSERT_TRUE(fs::exists(produced)) << produced;
  const std::string got = json ? normal_json(slurp(produced)) : normal_csv(slurp(produced));
  const fs::path g = kGolden / golden_name;
  if (std::getenv("STIFFMAP_UPDATE_GOLDEN")) {
    std::ofstream(g, std::ios::binary) << got;
    return;
  }
  ASSERT_TRUE(fs::exists(g)) << g << " missing: run with STIFFMAP_UPDATE_GOLDEN=1 once";
  EXPECT_EQ(got, slurp(g)) << produced << " differs from " << g;
}

fs::path scratch(const std::string& name) {
  auto d =
      fs::temp_directory_path() / ("stiffmap_golden_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(Golden, MapWithUnreachablePoses) {
  const auto d = scratch("map");
  ASSERT_EQ(run("map --region -450:450,300:800 --grid 7x5 --out " + d.string()), 0);
  check(d / "map.csv", "map.csv", false);
  check(d / "summary.json", "map_summary.json", true);
  fs::remove_all(d);
}

TEST(Golden, MapOneModelOneVariant) {
  const auto d = scratch("map_lumped");
  ASSERT_EQ(run("map --region -200:200,450:650 --grid 5x3 --model lumped --variant passive --out " +
                d.string()),
            0);
  check(d / "map.csv", "map_lumped_passive.csv", false);
  check(d / "summary.json", "map_lumped_passive_summary.json", true);
  fs::remove_all(d);
}

TEST(Golden, Converge) {
  const auto d = scratch("converge");
  ASSERT_EQ(run("converge --grid 2x2 --elements 1,2,4 --repeats 1 --out " + d.string()), 0);
  check(d / "convergence.csv", "convergence.csv", false);
  check(d / "summary.json", "converge_summary.json", true);
  fs::remove_all(d);
}

TEST(Golden, Study) {
  const auto d = scratch("study");
  ASSERT_EQ(run("study --param material.E_GPa --values 60,69 --grid 3x3 --out " + d.string()), 0);
  check(d / "study.csv", "study.csv", false);
  check(d / "summary.json", "study_summary.json", true);
  check(d / "value_01" / "map.csv", "study_value_01_map.csv", false);
  fs::remove_all(d);
}

TEST(Golden, PointJson) {
  const auto d = scratch("point");
  fs::create_directories(d);
  ASSERT_EQ(run("point 0 550 --json", d / "point.json"), 0);
  check(d / "point.json", "point_0_550.json", true);
  ASSERT_EQ(run("point -380 460 --json", d / "point2.json"), 0);
  check(d / "point2.json", "point_m380_460.json", true);
  fs::remove_all(d);
}
