// The figure set follows what the map holds: a figure for every model and variant computed,
// none for what was not, every file among those a stale run would remove.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "compare/evaluate.hpp"
#include "compare/map_result.hpp"
#include "plots/map_figures.hpp"

namespace fs = std::filesystem;
using namespace stiffmap;
using namespace stiffmap::compare;

namespace {

MapResult small_map(const Selection& s) {
  MapResult m;
  m.settings.mech = mechanism::table1();
  m.selection = s;
  m.grid.x_mm = {-100, 0, 100};
  m.grid.y_mm = {500, 600};
  Evaluator ev(m.settings, s);
  for (std::size_t k = 0; k < m.grid.size(); ++k)
    m.poses.push_back(ev.record(m.grid.x(k), m.grid.y(k)));
  m.timing.resize(m.grid.size());
  m.line_done.assign(m.grid.y_mm.size(), 1);
  return m;
}

std::vector<std::string> names(const std::vector<std::string>& files) {
  std::vector<std::string> n;
  for (const auto& f : files) n.push_back(fs::path(f).filename().string());
  std::sort(n.begin(), n.end());
  return n;
}

fs::path scratch(const std::string& name) {
  auto d =
      fs::temp_directory_path() / ("stiffmap_plots_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(MapFigures, TheSetFollowsTheSelection) {
  plots::FigureOptions o;
  o.width = 800;
  o.height = 600;
  const auto all = plots::map_figure_files();

  const auto d1 = scratch("both");
  Selection everything;
  everything.fe_error = true;
  const auto full = names(plots::write_map_figures(d1.string(), small_map(everything), o));
  auto expected = all;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(full, expected);
  for (const auto& f : full) EXPECT_GT(fs::file_size(d1 / f), 1000u) << f;

  Selection lumped;
  lumped.fe = false;
  lumped.no_passive = false;
  const auto d2 = scratch("lumped");
  EXPECT_EQ(
      names(plots::write_map_figures(d2.string(), small_map(lumped), o)),
      (std::vector<std::string>{"deflection_lumped.png", "frequency_lumped.png", "workspace.png"}));
  fs::remove_all(d1);
  fs::remove_all(d2);
}
