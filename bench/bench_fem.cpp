// Cost of the FE core against model size: assembly (System::update), CHOLMOD factorization
// with and without symbolic reuse (simplicial / supernodal), static solve of 3 load cases,
// 6-mode eigen solve cold and warm-started, the dense alternatives, and the full per-pose
// pipeline of the map issue. Model: a ladder frame (two chords, two-element rungs, every
// fourth rung attached by pins, a slider and a rigid arm at the free end): 9 (n + 1) + 3 DOF.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <cmath>

#include "fem/eigen_solver.hpp"
#include "fem/static_solver.hpp"

namespace {

using namespace stiffmap::fem;

struct Ladder {
  Model model;
  std::vector<Node> base;  // reference coordinates, perturbed per "pose"
  int load_node = 0;
};

Ladder make_ladder(int bays) {
  Ladder l;
  Model& m = l.model;
  Section s;
  s.E = 70e9;
  s.A = 4e-4;
  s.I = 5e-9;
  s.rho = 2700;
  const int sec = m.add_section(s);
  const double w = 0.1, h = 0.08;
  std::vector<int> bottom, top;
  for (int i = 0; i <= bays; ++i) {
    bottom.push_back(m.add_node(w * i, 0));
    top.push_back(m.add_node(w * i, h));
  }
  for (int i = 0; i < bays; ++i) {
    m.add_beam(bottom[i], bottom[i + 1], sec);
    m.add_beam(top[i], top[i + 1], sec);
  }
  for (int i = 0; i <= bays; ++i) {
    const int mid = m.add_node(w * i, h / 2);
    m.add_beam(bottom[i], mid, sec);
    if (i % 4 == 2 && i != bays) {
      const int end = m.add_node(w * i, h);  // pinned rung end
      m.add_beam(mid, end, sec);
      m.add_pin(top[i], end);
    } else {
      m.add_beam(mid, top[i], sec);
    }
  }
  m.fix_node(bottom[0]);
  m.fix_node(top[0]);
  const int arm = m.add_node(w * bays + 0.05, h + 0.05);
  m.add_rigid_body(top[bays], {arm});
  m.add_point_mass(arm, 0.5, 1e-4);
  l.load_node = arm;
  l.base = m.nodes();
  return l;
}

int bays_for(int dofs) { return std::max(2, dofs / 9 - 1); }

void perturb(Ladder& l, int pose) {
  const double e = 1e-3 * std::sin(0.1 * pose);
  for (int i = 0; i < l.model.num_nodes(); ++i)
    l.model.set_node_position(i, l.base[i].x + e * l.base[i].y, l.base[i].y - e * l.base[i].x);
}

Eigen::MatrixXd unit_loads(const Ladder& l) {
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(l.model.num_dofs(), 3);
  for (int k = 0; k < 3; ++k) F(l.model.dof(l.load_node, static_cast<Dof>(k)), k) = 1.0;
  return F;
}

void report(benchmark::State& st, const System& sys) {
  st.counters["dofs"] = sys.num_reduced();
  st.counters["nnz_Kr"] = static_cast<double>(sys.Kr().nonZeros());
}

void require(const Status& s, benchmark::State& st) {
  if (!s.ok()) st.SkipWithError(s.message.c_str());
}

void BM_Update(benchmark::State& st) {
  Ladder l = make_ladder(bays_for(static_cast<int>(st.range(0))));
  System sys(l.model);
  int pose = 0;
  for (auto _ : st) {
    perturb(l, ++pose);
    sys.update(l.model);
    benchmark::DoNotOptimize(sys.Kr().valuePtr());
  }
  report(st, sys);
}

void BM_Factorize(benchmark::State& st) {
  Ladder l = make_ladder(bays_for(static_cast<int>(st.range(0))));
  System sys(l.model);
  const auto mode = static_cast<CholmodMode>(st.range(1));
  const bool reuse = st.range(2) != 0;
  Cholesky chol(CholeskyOptions{mode});
  require(chol.factorize(sys.Kr()), st);
  for (auto _ : st) {
    if (reuse) {
      require(chol.factorize(sys.Kr()), st);
    } else {
      Cholesky fresh(CholeskyOptions{mode});
      require(fresh.factorize(sys.Kr()), st);
    }
  }
  report(st, sys);
}

void BM_StaticSolve3(benchmark::State& st) {
  Ladder l = make_ladder(bays_for(static_cast<int>(st.range(0))));
  System sys(l.model);
  StaticSolver solver;
  require(solver.factorize(sys), st);
  const Eigen::MatrixXd F = unit_loads(l);
  Eigen::MatrixXd U(F.rows(), F.cols());
  for (auto _ : st) require(solver.solve(sys, F, U), st);
  report(st, sys);
}

void BM_DenseStatic3(benchmark::State& st) {
  Ladder l = make_ladder(bays_for(static_cast<int>(st.range(0))));
  System sys(l.model);
  const Eigen::MatrixXd F = unit_loads(l);
  Eigen::MatrixXd Fr(sys.num_reduced(), 3);
  sys.reduce(F, Fr);
  for (auto _ : st) {
    const Eigen::MatrixXd K = Eigen::MatrixXd(sys.Kr());
    Eigen::LLT<Eigen::MatrixXd> llt(K);
    if (llt.info() != Eigen::Success) st.SkipWithError("dense LLT failed");
    benchmark::DoNotOptimize(llt.solve(Fr).eval());
  }
  report(st, sys);
}

// range(1): 0 cold (random start), 1 warm (previous pose's modes); the pose changes every call.
void BM_Eigen6(benchmark::State& st) {
  Ladder l = make_ladder(bays_for(static_cast<int>(st.range(0))));
  System sys(l.model);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 6;
  if (st.range(2) > 0) opt.ncv = static_cast<int>(st.range(2));
  if (st.range(3) > 0)
    opt.method = st.range(3) == 1 ? EigenMethod::StandardShiftInvert : EigenMethod::StandardLanczos;
  Modes modes, prev;
  require(solver.solve(sys, opt, prev), st);
  if (st.range(1)) opt.start = &prev.shapes;
  int pose = 0;
  double ops = 0;
  for (auto _ : st) {
    st.PauseTiming();
    perturb(l, ++pose);
    sys.update(l.model);
    st.ResumeTiming();
    require(solver.solve(sys, opt, modes), st);
    ops += static_cast<double>(modes.operations);
    std::swap(prev, modes);
  }
  st.counters["op_calls"] = benchmark::Counter(ops, benchmark::Counter::kAvgIterations);
  report(st, sys);
}

void BM_DenseEigen6(benchmark::State& st) {
  Ladder l = make_ladder(bays_for(static_cast<int>(st.range(0))));
  System sys(l.model);
  Modes modes;
  for (auto _ : st) require(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, modes), st);
  report(st, sys);
}

// The map issue's hot path: new pose -> update -> factorize -> 3 unit loads -> 6 warm modes.
void BM_Pose(benchmark::State& st) {
  Ladder l = make_ladder(bays_for(static_cast<int>(st.range(0))));
  System sys(l.model);
  StaticSolver stat;
  EigenSolver eig;
  EigenOptions opt;
  opt.num_modes = 6;
  Modes modes, prev;
  require(eig.solve(sys, opt, prev), st);
  opt.start = &prev.shapes;
  opt.stiffness_factor = &stat.cholesky();  // shift 0: the eigen solve reuses the static factor
  if (st.range(1) > 0)
    opt.method = st.range(1) == 1 ? EigenMethod::StandardShiftInvert : EigenMethod::StandardLanczos;
  const Eigen::MatrixXd F = unit_loads(l);
  Eigen::MatrixXd U(F.rows(), F.cols());
  int pose = 0;
  for (auto _ : st) {
    perturb(l, ++pose);
    sys.update(l.model);
    require(stat.factorize(sys), st);
    require(stat.solve(sys, F, U), st);
    require(eig.solve(sys, opt, modes), st);
    std::swap(prev, modes);
  }
  report(st, sys);
}

void sizes(benchmark::internal::Benchmark* b) {
  for (int n : {100, 250, 1000, 5000, 20000}) b->Arg(n);
}

}  // namespace

BENCHMARK(BM_Update)->Apply(sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Factorize)
    ->ArgsProduct({{100, 250, 1000, 5000, 20000}, {0, 1}, {0, 1}})
    ->ArgNames({"dofs", "supernodal", "reuse"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StaticSolve3)->Apply(sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DenseStatic3)->Arg(100)->Arg(250)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Eigen6)
    ->ArgsProduct({{100, 250, 1000, 5000, 20000}, {0, 1}, {0}, {0, 1, 2}})
    ->ArgNames({"dofs", "warm", "ncv", "standard"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Eigen6)
    ->ArgsProduct({{250}, {0, 1}, {10, 14, 20, 30}, {0}})
    ->ArgNames({"dofs", "warm", "ncv", "standard"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DenseEigen6)->Arg(100)->Arg(250)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Pose)
    ->ArgsProduct({{100, 250, 1000, 5000, 20000}, {0, 1, 2}})
    ->ArgNames({"dofs", "standard"})
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
