#include <benchmark/benchmark.h>

#include "lumped/model.hpp"

namespace {

using namespace stiffmap;

// One pose, both variants, every output: IK + workspace test, J_x, J_qext, K_x, J, C_xi, M_x,
// deflection, frequencies and modes.
void BM_PoseBothVariants(benchmark::State& state) {
  const lumped::Model model(mechanism::table1());
  lumped::Data data;
  double x = 0.0;
  for (auto _ : state) {
    x = x > 0.1 ? -0.1 : x + 1e-4;  // a different pose every time, all reachable
    const auto r = lumped::evaluate(model, data, {x, 0.55, 0});
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(data.passive.frequencies_hz.data());
    benchmark::DoNotOptimize(data.no_passive.frequencies_hz.data());
  }
}
BENCHMARK(BM_PoseBothVariants);

// One pose solved once (IK outside the loop), both variants through the shared path.
void BM_BothVariantsShared(benchmark::State& state) {
  const lumped::Model model(mechanism::table1());
  lumped::Data data;
  lumped::evaluate(model, data, {0.05, 0.55, 0});
  for (auto _ : state) {
    lumped::evaluate(model, data);
    benchmark::DoNotOptimize(data.passive.frequencies_hz.data());
    benchmark::DoNotOptimize(data.no_passive.frequencies_hz.data());
  }
}
BENCHMARK(BM_BothVariantsShared);

void BM_WorkspaceCheckOnly(benchmark::State& state) {
  const mechanism::Model model(mechanism::table1());
  mechanism::Data data;
  double x = 0.0;
  for (auto _ : state) {
    x = x > 0.1 ? -0.1 : x + 1e-4;
    benchmark::DoNotOptimize(mechanism::workspace_check(model, data, {x, 0.55, 0}));
  }
}
BENCHMARK(BM_WorkspaceCheckOnly);

void BM_Variant(benchmark::State& state) {
  const lumped::Model model(mechanism::table1());
  lumped::Data data;
  lumped::evaluate(model, data, {0.05, 0.55, 0});
  const auto v = state.range(0) == 0 ? lumped::Variant::Passive : lumped::Variant::NoPassive;
  for (auto _ : state) {
    lumped::evaluate(model, data, v);
    benchmark::DoNotOptimize(data.passive.frequencies_hz.data());
    benchmark::DoNotOptimize(data.no_passive.frequencies_hz.data());
  }
  state.SetLabel(state.range(0) == 0 ? "passive" : "no_passive");
}
BENCHMARK(BM_Variant)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
