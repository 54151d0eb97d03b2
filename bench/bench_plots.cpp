// The default map's figure set as `stiffmap map` draws it: plots::write_map_figures on the records
// of a map folder, with the centre pose's FE shape the map keeps. Run one-core, one set a process
// (the first set in a process pays the glyph cache and first touches of its buffers, as the map's):
//   build/app/stiffmap map --out /tmp/m --threads 1
//   for i in 1 2 3 4 5; do STIFFMAP_BENCH_MAP=/tmp/m taskset -c 1 build/bench/bench_plots; done
// Argument 0: the CPU rasteriser (the default renderer), 1: GL (STIFFMAP_RENDERER=gl).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "compare/evaluate.hpp"
#include "io/map_folder.hpp"
#include "plots/map_figures.hpp"

namespace {

namespace fs = std::filesystem;
using namespace stiffmap;

void BM_MapFigures(benchmark::State& state) {
  const char* env = std::getenv("STIFFMAP_BENCH_MAP");
  if (env == nullptr || *env == '\0') {
    state.SkipWithError("set STIFFMAP_BENCH_MAP to a map folder (stiffmap map --out DIR)");
    return;
  }
  io::MapFolder folder = io::read_map_folder(env);
  compare::MapResult& map = folder.map;
  const std::size_t centre = map.centre();
  compare::Evaluator ev(map.settings, compare::Selection{});
  map.poses[centre] = ev.record(map.grid.x(centre), map.grid.y(centre));
  map.centre_shape = ev.fe_shape(compare::Variant::Passive);
  const fs::path dir = fs::temp_directory_path() / "stiffmap_bench_plots";
  fs::create_directories(dir);
  const bool gl = state.range(0) == 1;
  setenv("STIFFMAP_RENDERER", gl ? "gl" : "cpu", 1);
  state.SetLabel(gl ? "gl" : "cpu");
  for (auto _ : state) benchmark::DoNotOptimize(plots::write_map_figures(dir.string(), map, {}));
}
BENCHMARK(BM_MapFigures)
    ->Arg(0)
    ->Arg(1)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
