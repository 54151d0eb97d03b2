// Cost of the FE model at one pose (docs/mesh.md, "Benchmarks"): default mesh (8 elements a
// link), static unit load cases and 6 modes, per variant; cold (a fresh workspace each pose)
// and remeshed with reuse (the map's case: the next pose on a 5 mm row, same topology).
#include <benchmark/benchmark.h>

#include <vector>

#include "compare/evaluate.hpp"
#include "mechanism/kinematics.hpp"
#include "mesh/model.hpp"

namespace {

using namespace stiffmap;

std::vector<mechanism::Pose> row_poses(const mechanism::Model& m) {
  std::vector<mechanism::Pose> out;
  mechanism::Data d;
  for (int x = -250; x <= 250; x += 5)
    if (mechanism::workspace_check(m, d, {x * 1e-3, 0.55, 0}) == mechanism::Reason::Reachable)
      out.push_back({x * 1e-3, 0.55, 0});
  return out;
}

void report(benchmark::State& state, const mesh::Seconds& sum, const mesh::Result& r) {
  const double n = static_cast<double>(state.iterations());
  state.counters["mesh_us"] = 1e6 * sum.mesh / n;
  state.counters["assemble_us"] = 1e6 * sum.assemble / n;
  state.counters["factor_us"] = 1e6 * sum.factor / n;
  state.counters["static_us"] = 1e6 * sum.statics / n;
  state.counters["eigen_us"] = 1e6 * sum.eigen / n;
  state.counters["dofs"] = r.dofs;
  state.counters["elements"] = r.elements;
}

void add(mesh::Seconds& a, const mesh::Seconds& b) {
  a.mesh += b.mesh;
  a.assemble += b.assemble;
  a.factor += b.factor;
  a.statics += b.statics;
  a.eigen += b.eigen;
}

// One variant (0 passive, 1 no passive), the FE part only (the inverse kinematics solved outside
// the timed region).
void BM_Variant(benchmark::State& state) {
  const auto variant = state.range(0) == 0 ? mesh::Variant::Passive : mesh::Variant::NoPassive;
  const bool reuse = state.range(1) != 0;
  mesh::Options options;
  options.certify = state.range(2) != 0;
  options.refine = state.range(3) != 0;
  const mesh::Model model(mechanism::table1(), options);
  const auto poses = row_poses(model.mech);
  std::vector<mechanism::Data> prepared(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i)
    mechanism::workspace_check(model.mech, prepared[i], poses[i]);
  mesh::Data data;
  mesh::Seconds sum;
  std::size_t i = 0;
  for (auto _ : state) {
    if (!reuse) {
      state.PauseTiming();
      data = mesh::Data{};
      state.ResumeTiming();
    }
    const fem::Status s = mesh::evaluate(model, data, prepared[i], variant);
    if (!s.ok()) state.SkipWithError(s.message.c_str());
    add(sum, data.result(variant).seconds);
    i = (i + 1) % poses.size();
  }
  report(state, sum, data.result(variant));
  static const char* const labels[2][2] = {{"passive, cold", "passive, reuse"},
                                           {"no_passive, cold", "no_passive, reuse"}};
  state.SetLabel(labels[variant == mesh::Variant::Passive ? 0 : 1][reuse ? 1 : 0]);
}
BENCHMARK(BM_Variant)
    ->ArgsProduct({{0, 1}, {0, 1}, {1, 0}, {1, 0}})
    ->ArgNames({"variant", "reuse", "certify", "refine"})
    ->Unit(benchmark::kMicrosecond);

// The whole pose as the map calls it (compare::Evaluator, warm): the inverse kinematics once, the
// lumped model (both variants, and the consistent reading for the pairing), both FE variants and
// their pairing with the lumped modes.
void BM_Pose(benchmark::State& state) {
  const compare::Settings settings{mechanism::table1(), {}, {}, false, {}};
  compare::Evaluator ev(settings, {});
  const auto poses = row_poses(mechanism::Model(settings.mech));
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ev.record(poses[i].x * 1e3, poses[i].y * 1e3, true));
    i = (i + 1) % poses.size();
  }
}
BENCHMARK(BM_Pose)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
