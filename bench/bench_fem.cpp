// Cost of the FE core against model size: assembly (System::update), CHOLMOD factorization
// with and without symbolic reuse (simplicial / supernodal), static solve of 3 load cases,
// 6-mode eigen solve cold and warm-started, the dense alternatives, and the full per-pose
// pipeline of the map issue. Model: a ladder frame (two chords, two-element rungs, every
// fourth rung attached by pins, a slider and a rigid arm at the free end): 9 (n + 1) + 3 DOF.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "fem/batch.hpp"
#include "fem/eigen_solver.hpp"
#include "fem/static_solver.hpp"
#include "fem/sturm.hpp"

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

// Batched evaluation (fem/batch.hpp, docs/fem.md "Batched evaluation"): kLanes poses of one
// ladder, each stage by the one-pose classes (one system after the other) and batched (all
// lanes at once). range(1): 0 one-pose, 1 batched. The counter per_system [s] is the time of an
// iteration divided by kLanes, for both paths.
struct Poses {
  std::vector<std::unique_ptr<System>> systems;
  SparseMatrix pattern;
  std::vector<double> k, m;
  int n = 0;

  explicit Poses(int dofs) {
    Ladder l = make_ladder(bays_for(dofs));
    for (int p = 0; p < kLanes; ++p) {
      perturb(l, 3 * p + 1);
      systems.push_back(std::make_unique<System>(l.model));
    }
    pattern = systems[0]->Kr();
    n = static_cast<int>(pattern.rows());
    const Eigen::Index nnz = pattern.nonZeros();
    k.resize(nnz * kLanes);
    m.resize(nnz * kLanes);
    for (int p = 0; p < kLanes; ++p)
      for (Eigen::Index q = 0; q < nnz; ++q) {
        k[q * kLanes + p] = systems[p]->Kr().valuePtr()[q];
        m[q * kLanes + p] = systems[p]->Mr().valuePtr()[q];
      }
  }
  const SparseMatrix& K(int l) const { return systems[l]->Kr(); }
  const SparseMatrix& M(int l) const { return systems[l]->Mr(); }
};

void per_system(benchmark::State& st, const Poses& poses) {
  st.counters["per_system"] =
      benchmark::Counter(kLanes * static_cast<double>(st.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  st.counters["dofs"] = poses.n;
  st.SetLabel(st.range(1) ? std::string("batched ") + batch_isa() : "one-pose");
}

std::vector<Eigen::VectorXd> lane_loads(int n) {
  std::vector<Eigen::VectorXd> b;
  for (int l = 0; l < kLanes; ++l) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = std::sin(0.37 * i + l);
    b.push_back(v);
  }
  return b;
}

std::vector<double> to_soa(const std::vector<Eigen::VectorXd>& v) {
  const int n = static_cast<int>(v[0].size());
  std::vector<double> out(static_cast<std::size_t>(n) * kLanes);
  for (int l = 0; l < kLanes; ++l)
    for (int i = 0; i < n; ++i) out[i * kLanes + l] = v[l][i];
  return out;
}

EigenOptions lanczos_options(int k) {
  EigenOptions opt;
  opt.num_modes = k;
  opt.method = EigenMethod::StandardLanczos;
  opt.shift = 0.0;
  return opt;
}

void BM_BatchFactorize(benchmark::State& st) {
  const Poses poses(static_cast<int>(st.range(0)));
  if (st.range(1)) {
    BatchLdlt f;
    if (!f.analyze(poses.pattern)) st.SkipWithError("analyze failed");
    for (auto _ : st) {
      f.factorize(poses.k.data(), nullptr, nullptr);
      benchmark::DoNotOptimize(f.min_pivot_ratio());
    }
  } else {
    Cholesky chol;
    require(chol.factorize(poses.K(0)), st);
    for (auto _ : st)
      for (int l = 0; l < kLanes; ++l) require(chol.factorize(poses.K(l)), st);
  }
  per_system(st, poses);
}

void BM_BatchSolve(benchmark::State& st) {
  const Poses poses(static_cast<int>(st.range(0)));
  const std::vector<Eigen::VectorXd> b = lane_loads(poses.n);
  if (st.range(1)) {
    BatchLdlt f;
    if (!f.analyze(poses.pattern)) st.SkipWithError("analyze failed");
    f.factorize(poses.k.data(), nullptr, nullptr);
    const std::vector<double> bs = to_soa(b);
    std::vector<double> x(bs.size());
    for (auto _ : st) {
      f.solve(bs.data(), x.data());
      benchmark::DoNotOptimize(x.data());
    }
  } else {
    std::vector<Cholesky> chol(kLanes);
    for (int l = 0; l < kLanes; ++l) require(chol[l].factorize(poses.K(l)), st);
    Eigen::VectorXd x(poses.n);
    for (auto _ : st)
      for (int l = 0; l < kLanes; ++l) {
        chol[l].solve(b[l].data(), x.data());
        benchmark::DoNotOptimize(x.data());
      }
  }
  per_system(st, poses);
}

// The Sturm count's L D L^T of K - s M (s between the 7th and 8th eigenvalue).
void BM_BatchSturm(benchmark::State& st) {
  const Poses poses(static_cast<int>(st.range(0)));
  PerLane<double> s{};
  for (int l = 0; l < kLanes; ++l) {
    Modes dense;
    require(solve_dense_eigen(poses.K(l), poses.M(l), 8, dense), st);
    s[l] = 0.5 * (dense.eigenvalues[6] + dense.eigenvalues[7]);
  }
  if (st.range(1)) {
    BatchLdlt f;
    if (!f.analyze(poses.pattern)) st.SkipWithError("analyze failed");
    for (auto _ : st) {
      f.factorize(poses.k.data(), poses.m.data(), s.data());
      benchmark::DoNotOptimize(f.negative_pivots());
    }
  } else {
    SturmCount sturm;
    for (auto _ : st)
      for (int l = 0; l < kLanes; ++l)
        benchmark::DoNotOptimize(sturm.below(poses.K(l), poses.M(l), s[l]));
  }
  per_system(st, poses);
}

// 7 modes, StandardLanczos at shift 0 with the stiffness factor given (no factorization timed);
// range(2): 0 cold, 1 warm (from the modes of the same poses).
void BM_BatchLanczos(benchmark::State& st) {
  const Poses poses(static_cast<int>(st.range(0)));
  const bool warm = st.range(2) != 0;
  std::vector<Cholesky> chol(kLanes);
  std::vector<Modes> prev(kLanes);
  EigenSolver solver;
  for (int l = 0; l < kLanes; ++l) {
    require(chol[l].factorize(poses.K(l)), st);
    EigenOptions opt = lanczos_options(7);
    opt.stiffness_factor = &chol[l];
    require(solver.solve(poses.K(l), poses.M(l), opt, prev[l]), st);
  }
  double ops = 0;
  if (st.range(1)) {
    BatchLdlt f;
    if (!f.analyze(poses.pattern)) st.SkipWithError("analyze failed");
    f.factorize(poses.k.data(), nullptr, nullptr);
    std::vector<Eigen::VectorXd> sums;
    for (const Modes& p : prev) sums.push_back(p.shapes.rowwise().sum());
    const std::vector<double> start = to_soa(sums);
    BatchEigenOptions opt;
    opt.num_modes.fill(7);
    if (warm) opt.start = start.data();
    BatchModes modes;
    for (auto _ : st) {
      batch_lanczos(f, poses.pattern, poses.m.data(), opt, modes);
      if (modes.converged != kAllLanes) st.SkipWithError("a lane did not converge");
      for (long o : modes.operations) ops += static_cast<double>(o);
    }
  } else {
    std::vector<EigenOptions> opt(kLanes, lanczos_options(7));
    for (int l = 0; l < kLanes; ++l) {
      opt[l].stiffness_factor = &chol[l];
      if (warm) opt[l].start = &prev[l].shapes;
    }
    Modes modes;
    for (auto _ : st)
      for (int l = 0; l < kLanes; ++l) {
        require(solver.solve(poses.K(l), poses.M(l), opt[l], modes), st);
        ops += static_cast<double>(modes.operations);
      }
  }
  st.counters["op_calls"] = benchmark::Counter(ops / kLanes, benchmark::Counter::kAvgIterations);
  per_system(st, poses);
}

// The certificate of 7 modes: residuals ||K x - lambda M x|| / ||K x|| and the Sturm count at
// lambda_7 (1 + 1e-6); one-pose as EigenSolver::certify's first attempt, with its classes.
void BM_BatchCertify(benchmark::State& st) {
  const Poses poses(static_cast<int>(st.range(0)));
  BatchLdlt f, sturm;
  if (!f.analyze(poses.pattern)) st.SkipWithError("analyze failed");
  f.factorize(poses.k.data(), nullptr, nullptr);
  BatchEigenOptions opt;
  opt.num_modes.fill(7);
  BatchModes modes;
  batch_lanczos(f, poses.pattern, poses.m.data(), opt, modes);
  if (modes.converged != kAllLanes) st.SkipWithError("a lane did not converge");
  if (st.range(1)) {
    PerLane<Certificate> cert;
    for (auto _ : st) {
      batch_certify(poses.pattern, poses.k.data(), poses.m.data(), modes, kAllLanes, 1e-6, sturm,
                    cert);
      benchmark::DoNotOptimize(cert.data());
    }
  } else {
    SturmCount count;
    Eigen::MatrixXd kx, mx;
    for (auto _ : st)
      for (int l = 0; l < kLanes; ++l) {
        const Eigen::MatrixXd& x = modes.shapes[l];
        const Eigen::VectorXd& lambda = modes.eigenvalues[l];
        kx.noalias() = poses.K(l) * x;
        mx.noalias() = poses.M(l) * x;
        double residual = 0;
        for (int j = 0; j < 7; ++j)
          residual =
              std::max(residual, (kx.col(j) - lambda[j] * mx.col(j)).norm() / kx.col(j).norm());
        benchmark::DoNotOptimize(residual);
        benchmark::DoNotOptimize(count.below(poses.K(l), poses.M(l), lambda[6] * (1 + 1e-6)));
      }
  }
  per_system(st, poses);
}

}  // namespace

BENCHMARK(BM_BatchFactorize)
    ->ArgsProduct({{200, 1000, 5000, 20000}, {0, 1}})
    ->ArgNames({"dofs", "batched"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BatchSolve)
    ->ArgsProduct({{200, 1000, 5000, 20000}, {0, 1}})
    ->ArgNames({"dofs", "batched"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BatchSturm)
    ->ArgsProduct({{200, 1000}, {0, 1}})
    ->ArgNames({"dofs", "batched"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BatchLanczos)
    ->ArgsProduct({{200, 1000, 5000, 20000}, {0, 1}, {0, 1}})
    ->ArgNames({"dofs", "batched", "warm"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BatchCertify)
    ->ArgsProduct({{200, 1000}, {0, 1}})
    ->ArgNames({"dofs", "batched"})
    ->Unit(benchmark::kMicrosecond);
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
