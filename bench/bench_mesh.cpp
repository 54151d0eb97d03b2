// Cost of the FE model at one pose (docs/mesh.md, "Benchmarks"): default mesh (8 elements a
// link), static unit load cases and 6 modes, per variant; cold (a fresh workspace each pose)
// and remeshed with reuse (the map's case: the next pose on a 5 mm row, same topology).
#include <benchmark/benchmark.h>

#include <bit>
#include <vector>

#include "compare/evaluate.hpp"
#include "mechanism/kinematics.hpp"
#include "mesh/batch.hpp"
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

// Stage means over n poses (default: one a benchmark iteration).
void report(benchmark::State& state, const mesh::Seconds& sum, const mesh::Result& r,
            double n = 0) {
  if (n <= 0) n = static_cast<double>(state.iterations());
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

// The terms of BM_VariantBatch and BM_VariantOne: variant (arg 0), elements a link (arg 1), the
// mode bound (arg 2), the model and the row's poses with their inverse kinematics solved.
struct RowCase {
  mesh::Variant variant;
  double below;
  mesh::Model model;
  std::vector<mechanism::Data> prepared;
  static mesh::Options options_of(const benchmark::State& state) {
    mesh::Options o;
    o.elements_per_link = static_cast<int>(state.range(1));
    return o;
  }
  explicit RowCase(const benchmark::State& state)
      : variant(state.range(0) == 0 ? mesh::Variant::Passive : mesh::Variant::NoPassive),
        below(state.range(2) ? 260.0 : 0.0),
        model(mechanism::table1(), options_of(state)) {
    for (const auto& p : row_poses(model.mech)) {
      prepared.emplace_back();
      mechanism::workspace_check(model.mech, prepared.back(), p);
    }
  }
};

// The same poses in batches of fem::kLanes consecutive ones (mesh::evaluate_batch, cold by
// construction), per pose: against BM_Variant/reuse:0 (cold) and reuse:1 (the one-pose map's
// warm start). Arg 1: elements a link; arg 2: the modes below 1.3 x 200 Hz by Sturm count (the
// map's fe.modes = "auto" gives 7 with the chain) instead of 6.
void BM_VariantBatch(benchmark::State& state) {
  const RowCase c(state);
  const auto variant = c.variant;
  const auto& poses = c.prepared;
  constexpr int W = fem::kLanes;
  const std::vector<double> bounds(W, c.below);
  mesh::BatchData data;
  mesh::Seconds sum;
  std::size_t i = 0;
  long solved = 0, one_pose = 0;
  for (auto _ : state) {
    const mechanism::Data* p[W];
    for (int l = 0; l < W; ++l) p[l] = &poses[(i + l) % poses.size()];
    mesh::evaluate_batch(c.model, data, p, W, variant, bounds.data());
    for (int l = 0; l < W; ++l) add(sum, data.lanes[l].result(variant).seconds);
    solved += W;
    one_pose += std::popcount(data.one_pose);
    i = (i + W) % poses.size();
  }
  const double n = static_cast<double>(state.iterations()) * W;
  state.counters["us_per_pose"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  report(state, sum, data.lanes[0].result(variant), n);
  state.counters["one_pose_share"] = static_cast<double>(one_pose) / static_cast<double>(solved);
  state.SetLabel(variant == mesh::Variant::Passive ? "passive" : "no_passive");
}
BENCHMARK(BM_VariantBatch)
    ->ArgsProduct({{0, 1}, {2, 4, 8, 16}, {0, 1}})
    ->ArgNames({"variant", "elements", "auto"})
    ->Unit(benchmark::kMicrosecond);

// BM_Variant's one-pose path on the same terms as BM_VariantBatch (elements, auto modes), warm as
// the --no-fe-batch map.
void BM_VariantOne(benchmark::State& state) {
  const RowCase c(state);
  const auto variant = c.variant;
  const auto& poses = c.prepared;
  mesh::Data data;
  mesh::Seconds sum;
  std::size_t i = 0;
  for (auto _ : state) {
    (void)mesh::evaluate(c.model, data, poses[i], variant, c.below);
    add(sum, data.result(variant).seconds);
    i = (i + 1) % poses.size();
  }
  report(state, sum, data.result(variant));
  state.SetLabel(variant == mesh::Variant::Passive ? "passive" : "no_passive");
}
BENCHMARK(BM_VariantOne)
    ->ArgsProduct({{0, 1}, {2, 4, 8, 16}, {0, 1}})
    ->ArgNames({"variant", "elements", "auto"})
    ->Unit(benchmark::kMicrosecond);

// The whole pose as the map calls it (compare::Evaluator, warm): the inverse kinematics once, the
// lumped model (both variants, and the consistent reading for the pairing), both FE variants and
// their pairing with the lumped modes.
void BM_Pose(benchmark::State& state) {
  compare::Settings settings;
  settings.mech = mechanism::table1();
  compare::Evaluator ev(settings, {});
  const auto poses = row_poses(mechanism::Model(settings.mech));
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ev.record(poses[i].x * 1e3, poses[i].y * 1e3, true));
    i = (i + 1) % poses.size();
  }
}
BENCHMARK(BM_Pose)->Unit(benchmark::kMicrosecond);

// The same in the map's batches (Evaluator::record_batch), per pose.
void BM_PoseBatch(benchmark::State& state) {
  compare::Settings settings;
  settings.mech = mechanism::table1();
  compare::Evaluator ev(settings, {});
  const auto poses = row_poses(mechanism::Model(settings.mech));
  constexpr int B = compare::Evaluator::kBatch;
  std::vector<double> x;
  for (const auto& p : poses) x.push_back(p.x * 1e3);
  const std::size_t blocks = x.size() / B;
  std::vector<compare::PoseRecord> out(B);
  std::size_t i = 0;
  for (auto _ : state) {
    ev.record_batch(&x[i * B], 550.0, B, out.data());
    benchmark::DoNotOptimize(out.data());
    i = (i + 1) % blocks;
  }
  state.counters["us_per_pose"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * B,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PoseBatch)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
