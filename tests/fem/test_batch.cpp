#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "fem/batch.hpp"
#include "fem/batch_kernels.hpp"
#include "fem/cholesky.hpp"
#include "fem/eigen_solver.hpp"
#include "fem/sturm.hpp"
#include "fem/system.hpp"

namespace stiffmap::fem {
namespace {

// A ladder frame (two chords, two-element rungs, some rung ends pinned, a rigid arm with a point
// mass at the free end; bench/bench_fem.cpp's model): 9 (bays + 1) + 3 unknowns. `variant`
// moves the nodes and changes the sections and the mass, never the topology: every variant has
// the pattern of every other.
Model ladder(int bays, int variant, double inertia = 5e-9) {
  Model m;
  Section s;
  s.E = 70e9 * (1.0 + 0.05 * variant);
  s.A = 4e-4 * (1.0 + 0.03 * std::sin(variant));
  s.I = inertia * (1.0 + 0.1 * std::cos(0.7 * variant));
  s.rho = 2700;
  const int sec = m.add_section(s);
  const double w = 0.1, h = 0.08 * (1.0 + 0.02 * variant);
  const double shear = 1e-3 * std::sin(0.3 + variant);
  std::vector<int> bottom, top;
  for (int i = 0; i <= bays; ++i) {
    bottom.push_back(m.add_node(w * i, 0));
    top.push_back(m.add_node(w * i + shear, h));
  }
  for (int i = 0; i < bays; ++i) {
    m.add_beam(bottom[i], bottom[i + 1], sec);
    m.add_beam(top[i], top[i + 1], sec);
  }
  for (int i = 0; i <= bays; ++i) {
    const int mid = m.add_node(w * i + shear / 2, h / 2);
    m.add_beam(bottom[i], mid, sec);
    if (i % 4 == 2 && i != bays) {
      const int end = m.add_node(w * i + shear, h);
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
  m.add_point_mass(arm, 0.5 + 0.1 * variant, 1e-4);
  return m;
}

// kLanes systems of one pattern gathered into SoA values (value q of lane l at q kLanes + l).
struct Batch {
  std::vector<System> systems;
  SparseMatrix pattern;
  std::vector<double> k, m;
  int n = 0;

  Batch(int bays, const std::vector<int>& variants) {
    for (int v : variants) systems.emplace_back(ladder(bays, v));
    pattern = systems[0].Kr();
    n = static_cast<int>(pattern.rows());
    gather();
  }
  void gather() {
    const Eigen::Index nnz = pattern.nonZeros();
    k.assign(nnz * kLanes, 0.0);
    m.assign(nnz * kLanes, 0.0);
    for (int l = 0; l < kLanes; ++l)
      for (Eigen::Index q = 0; q < nnz; ++q) {
        k[q * kLanes + l] = systems[l].Kr().valuePtr()[q];
        m[q * kLanes + l] = systems[l].Mr().valuePtr()[q];
      }
  }
  const SparseMatrix& K(int l) const { return systems[l].Kr(); }
  const SparseMatrix& M(int l) const { return systems[l].Mr(); }
};

std::vector<int> iota_lanes(int first = 0) {
  std::vector<int> v(kLanes);
  std::iota(v.begin(), v.end(), first);
  return v;
}

std::vector<double> soa(const std::vector<Eigen::VectorXd>& lanes) {
  const int n = static_cast<int>(lanes[0].size());
  std::vector<double> out(static_cast<std::size_t>(n) * kLanes);
  for (int l = 0; l < kLanes; ++l)
    for (int i = 0; i < n; ++i) out[i * kLanes + l] = lanes[l][i];
  return out;
}

Eigen::VectorXd lane(const std::vector<double>& x, int n, int l) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = x[i * kLanes + l];
  return v;
}

std::vector<Eigen::VectorXd> loads(int n) {
  std::vector<Eigen::VectorXd> b;
  for (int l = 0; l < kLanes; ++l) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = std::sin(0.37 * i + l) + 0.1 * l;
    b.push_back(v);
  }
  return b;
}

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Two backward-stable factorizations of K (CHOLMOD's LL^T, this L D L^T; or CHOLMOD's
// simplicial and supernodal) give eigenvalues that differ by up to about eps kappa_j, kappa_j =
// |x|^T |K| |x| / x^T K x: the cancellation in x^T K x of a soft mode of a frame with stiff
// members (1.7e6 for the ladder's first mode, measured CHOLMOD simplicial against supernodal at
// 2e-11). Below 1e-12 where the mode allows it, at that floor where it does not.
double sensitivity(const SparseMatrix& K, const Eigen::VectorXd& x) {
  const SparseMatrix A = K.cwiseAbs();
  const Eigen::VectorXd ax = x.cwiseAbs();
  return ax.dot(A * ax) / x.dot(K * x);
}

double eigen_tolerance(const SparseMatrix& K, const Eigen::VectorXd& x) {
  return std::max(1e-12, kEps * sensitivity(K, x));
}

// ||K^{-1}|| by power iteration on K^{-1} (the lowest mode of these frames is well separated:
// converged to several digits after 30 steps).
double inverse_norm(const SparseMatrix& K) {
  Cholesky chol;
  EXPECT_TRUE(chol.factorize(K).ok());
  Eigen::VectorXd v = Eigen::VectorXd::Ones(K.rows()), w(K.rows());
  double norm = 0;
  for (int it = 0; it < 30; ++it) {
    chol.solve(v.data(), w.data());
    norm = w.norm() / v.norm();
    v = w / w.norm();
  }
  return norm;
}

// x solves K x = b as accurately as CHOLMOD's x_ref: a residual as small, and x - x_ref =
// K^{-1} (r - r_ref) within 1e-12 relative or, for the ill-conditioned larger frames, that bound
// (twice the estimate of ||K^{-1}||).
void expect_same_solution(const SparseMatrix& K, const Eigen::VectorXd& b, const Eigen::VectorXd& x,
                          const Eigen::VectorXd& ref, const std::string& what) {
  const double r = (K * x - b).norm(), r_ref = (K * ref - b).norm();
  EXPECT_LE(r, 4 * std::max(r_ref, kEps * b.norm())) << what;
  const double diff = (x - ref).norm();
  if (diff <= 1e-12 * ref.norm()) return;
  EXPECT_LE(diff, 2 * (r + r_ref) * inverse_norm(K)) << what;
}

std::vector<std::string> isas() {
  std::vector<std::string> out;
  const std::string before = batch_isa();
  for (const char* isa : {"avx512", "avx2", "generic"})
    if (set_batch_isa(isa)) out.push_back(isa);
  set_batch_isa(before.c_str());
  return out;
}

TEST(BatchLdlt, PermutationIsCholeskys) {
  Batch b(22, iota_lanes());
  BatchLdlt f;
  ASSERT_TRUE(f.analyze(b.pattern));
  ASSERT_EQ(f.size(), b.n);
  Cholesky chol;
  ASSERT_TRUE(chol.factorize(b.K(0)).ok());
  Eigen::VectorXd id(b.n), p(b.n);
  for (int i = 0; i < b.n; ++i) id[i] = i;
  chol.solve_part(Cholesky::Part::P, id.data(), p.data());
  for (int k = 0; k < b.n; ++k) EXPECT_EQ(f.permutation()[k], static_cast<int>(p[k])) << k;
  EXPECT_GE(f.factor_nonzeros(), b.n);
}

TEST(BatchLdlt, SolveAndPivotsMatchCholesky) {
  for (int bays : {4, 22, 60}) {
    Batch b(bays, iota_lanes());
    BatchLdlt f;
    ASSERT_TRUE(f.analyze(b.pattern));
    f.factorize(b.k.data(), nullptr, nullptr);
    const std::vector<Eigen::VectorXd> rhs = loads(b.n);
    std::vector<double> x = soa(rhs);
    f.solve(x.data(), x.data());  // in place
    const PerLane<double> ratio = f.min_pivot_ratio();
    const PerLane<int> neg = f.negative_pivots();
    for (int l = 0; l < kLanes; ++l) {
      Cholesky chol;
      ASSERT_TRUE(chol.factorize(b.K(l)).ok());
      Eigen::VectorXd ref(b.n);
      chol.solve(rhs[l].data(), ref.data());
      const Eigen::VectorXd xl = lane(x, b.n, l);
      expect_same_solution(b.K(l), rhs[l], xl, ref,
                           std::to_string(bays) + " lane " + std::to_string(l));
      if (bays == 4) {
        EXPECT_LE((xl - ref).norm(), 1e-12 * ref.norm()) << " lane " << l;
      }
      EXPECT_NEAR(ratio[l], chol.min_pivot_ratio(), 1e-8 * chol.min_pivot_ratio());
      EXPECT_EQ(neg[l], 0);
    }
  }
}

TEST(BatchLdlt, HalfSolvesComposeToTheInverse) {
  Batch b(22, iota_lanes());
  BatchLdlt f;
  ASSERT_TRUE(f.analyze(b.pattern));
  f.factorize(b.k.data(), nullptr, nullptr);
  const std::vector<double> rhs = soa(loads(b.n));
  std::vector<double> y(rhs.size()), x(rhs.size()), ref(rhs.size());
  f.half_solve(rhs.data(), y.data());
  f.half_solve_t(y.data(), x.data());
  f.solve(rhs.data(), ref.data());
  for (int l = 0; l < kLanes; ++l) {
    const Eigen::VectorXd r = lane(ref, b.n, l);
    EXPECT_LE((lane(x, b.n, l) - r).norm(), 1e-13 * r.norm());
  }
  // y^T y = b^T A^{-1} b.
  for (int l = 0; l < kLanes; ++l) {
    const double yy = lane(y, b.n, l).squaredNorm();
    const double bab = lane(rhs, b.n, l).dot(lane(ref, b.n, l));
    EXPECT_NEAR(yy, bab, 1e-12 * bab);
  }
}

TEST(BatchLdlt, InertiaIsTheSturmCount) {
  Batch b(22, iota_lanes());
  BatchLdlt f;
  ASSERT_TRUE(f.analyze(b.pattern));
  PerLane<double> sigma{};
  PerLane<int> expected{};
  for (int l = 0; l < kLanes; ++l) {
    Modes dense;
    ASSERT_TRUE(solve_dense_eigen(b.K(l), b.M(l), 12, dense).ok());
    const int i = 1 + l;  // between eigenvalues i - 1 and i
    sigma[l] = std::sqrt(dense.eigenvalues[i - 1] * dense.eigenvalues[i]);
    expected[l] = i;
  }
  f.factorize(b.k.data(), b.m.data(), sigma.data());
  const PerLane<int> neg = f.negative_pivots();
  for (int l = 0; l < kLanes; ++l) {
    SturmCount sturm;
    EXPECT_EQ(neg[l], sturm.below(b.K(l), b.M(l), sigma[l])) << "lane " << l;
    EXPECT_EQ(neg[l], expected[l]) << "lane " << l;
    EXPECT_EQ(f.shifts()[l], sigma[l]);
  }
}

TEST(BatchLdlt, SingularLanesDoNotTouchTheOthers) {
  Batch b(22, iota_lanes());
  BatchLdlt ref;
  ASSERT_TRUE(ref.analyze(b.pattern));
  ref.factorize(b.k.data(), nullptr, nullptr);
  const PerLane<double> ratio_ref = ref.min_pivot_ratio();
  // Lane 2: all zero; lane 5: K - lambda_1 M (singular to round-off).
  Modes dense;
  ASSERT_TRUE(solve_dense_eigen(b.K(5), b.M(5), 1, dense).ok());
  std::vector<double> k = b.k;
  for (Eigen::Index q = 0; q < b.pattern.nonZeros(); ++q) k[q * kLanes + 2] = 0.0;
  PerLane<double> sigma{};
  sigma[5] = dense.eigenvalues[0];
  BatchLdlt f;
  ASSERT_TRUE(f.analyze(b.pattern));
  f.factorize(k.data(), b.m.data(), sigma.data());
  const PerLane<double> ratio = f.min_pivot_ratio();
  const PerLane<int> neg = f.negative_pivots();
  EXPECT_EQ(neg[2], -1);
  EXPECT_LE(ratio[2], 0.0);
  EXPECT_LE(std::abs(ratio[5]), 1e-8);
  EXPECT_LE(std::abs(ratio[5]), 1e-4 * ratio_ref[5]);
  Cholesky chol;
  SparseMatrix A = b.K(5) - sigma[5] * b.M(5);
  const Status st = chol.factorize(A);
  EXPECT_TRUE(!st.ok() || chol.min_pivot_ratio() < 1e-9);
  const std::vector<double> rhs = soa(loads(b.n));
  std::vector<double> x(rhs.size()), x_ref(rhs.size());
  f.solve(rhs.data(), x.data());
  ref.solve(rhs.data(), x_ref.data());
  for (int l = 0; l < kLanes; ++l) {
    if (l == 2 || l == 5) continue;
    EXPECT_EQ(neg[l], 0);
    EXPECT_EQ(ratio[l], ratio_ref[l]);
    const Eigen::VectorXd a = lane(x, b.n, l), c = lane(x_ref, b.n, l);
    EXPECT_EQ(std::memcmp(a.data(), c.data(), sizeof(double) * b.n), 0) << "lane " << l;
  }
}

TEST(BatchLdlt, MaskedFactorizeKeepsTheOtherLanes) {
  Batch b(12, iota_lanes());
  Batch c(12, iota_lanes(20));
  BatchLdlt f;
  ASSERT_TRUE(f.analyze(b.pattern));
  f.factorize(b.k.data(), nullptr, nullptr);
  BatchLdlt g = f;  // copy: shared symbolic analysis, own numbers
  g.factorize(c.k.data(), nullptr, nullptr, 0b10100101);
  const std::vector<double> rhs = soa(loads(b.n));
  std::vector<double> x(rhs.size());
  g.solve(rhs.data(), x.data());
  for (int l = 0; l < kLanes; ++l) {
    const SparseMatrix& K = (0b10100101 >> l & 1) ? c.K(l) : b.K(l);
    Cholesky chol;
    ASSERT_TRUE(chol.factorize(K).ok());
    const Eigen::VectorXd bl = lane(rhs, b.n, l);
    Eigen::VectorXd r(b.n);
    chol.solve(bl.data(), r.data());
    expect_same_solution(K, bl, lane(x, b.n, l), r, "lane " + std::to_string(l));
  }
}

TEST(BatchSymv, MatchesSparseProduct) {
  Batch b(22, iota_lanes());
  const std::vector<Eigen::VectorXd> xs = loads(b.n);
  std::vector<double> x = soa(xs), x2(2 * x.size()), y(2 * x.size());
  std::copy(x.begin(), x.end(), x2.begin());
  std::transform(x.begin(), x.end(), x2.begin() + x.size(), [](double v) { return 2 * v; });
  batch_symv(b.pattern, b.m.data(), x2.data(), y.data(), 2);
  for (int l = 0; l < kLanes; ++l) {
    const Eigen::VectorXd r = b.M(l) * xs[l];
    EXPECT_LE((lane(y, b.n, l) - r).norm(), 1e-14 * r.norm());
    const std::vector<double> second(y.begin() + x.size(), y.end());
    EXPECT_LE((lane(second, b.n, l) - 2 * r).norm(), 1e-14 * r.norm());
  }
}

// EigenSolver's StandardLanczos at shift 0 with the stiffness factor given, one lane at a time.
Modes one_pose(const Batch& b, int l, int k, const Eigen::MatrixXd* start, bool certify = false) {
  Cholesky chol;
  EXPECT_TRUE(chol.factorize(b.K(l)).ok());
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = k;
  opt.method = EigenMethod::StandardLanczos;
  opt.shift = 0.0;
  opt.stiffness_factor = &chol;
  opt.start = start;
  opt.certify = certify;
  Modes modes;
  const Status st = solver.solve(b.K(l), b.M(l), opt, modes);
  EXPECT_TRUE(st.ok()) << st.message;
  EXPECT_FALSE(modes.fallback);
  return modes;
}

void expect_same_modes(const SparseMatrix& K, const Modes& ref, const Eigen::VectorXd& values,
                       const Eigen::MatrixXd& shapes, int l) {
  ASSERT_EQ(values.size(), ref.eigenvalues.size()) << "lane " << l;
  for (Eigen::Index j = 0; j < values.size(); ++j) {
    const double tol = eigen_tolerance(K, ref.shapes.col(j));
    EXPECT_NEAR(values[j], ref.eigenvalues[j], tol * ref.eigenvalues[j])
        << "lane " << l << " mode " << j;
    const double scale = ref.shapes.col(j).cwiseAbs().maxCoeff();
    const double diff = std::min((shapes.col(j) - ref.shapes.col(j)).cwiseAbs().maxCoeff(),
                                 (shapes.col(j) + ref.shapes.col(j)).cwiseAbs().maxCoeff());
    EXPECT_LE(diff, 1e-9 * scale) << "lane " << l << " mode " << j;
  }
}

std::vector<double> start_soa(const std::vector<Modes>& prev, int n) {
  std::vector<Eigen::VectorXd> s;
  for (const Modes& p : prev) s.push_back(p.shapes.rowwise().sum());
  (void)n;
  return soa(s);
}

TEST(BatchLanczos, MatchesEigenSolverColdAndWarm) {
  Batch b(22, iota_lanes());
  BatchLdlt f;
  ASSERT_TRUE(f.analyze(b.pattern));
  f.factorize(b.k.data(), nullptr, nullptr);
  BatchEigenOptions opt;
  opt.num_modes.fill(7);
  opt.num_modes[3] = 4;  // lanes may ask for different numbers of modes
  BatchModes cold;
  batch_lanczos(f, b.pattern, b.m.data(), opt, cold);
  EXPECT_EQ(cold.converged, kAllLanes);
  std::vector<Modes> prev;
  for (int l = 0; l < kLanes; ++l) {
    const Modes ref = one_pose(b, l, opt.num_modes[l], nullptr);
    expect_same_modes(b.K(l), ref, cold.eigenvalues[l], cold.shapes[l], l);
    EXPECT_EQ(cold.operations[l], ref.operations) << "lane " << l;
    prev.push_back(ref);
  }
  // The next poses, warm-started from these modes.
  Batch next(22, iota_lanes());
  for (int l = 0; l < kLanes; ++l) {
    Model m = ladder(22, l);
    m.set_node_position(m.num_nodes() - 1, 2.25 + 0.001 * l, 0.135);
    next.systems[l].update(m);
  }
  next.gather();
  f.factorize(next.k.data(), nullptr, nullptr);
  const std::vector<double> start = start_soa(prev, b.n);
  opt.start = start.data();
  BatchModes warm;
  long warm_ops = 0, cold_ops = 0;
  batch_lanczos(f, next.pattern, next.m.data(), opt, warm);
  EXPECT_EQ(warm.converged, kAllLanes);
  for (int l = 0; l < kLanes; ++l) {
    const Modes ref = one_pose(next, l, opt.num_modes[l], &prev[l].shapes);
    expect_same_modes(next.K(l), ref, warm.eigenvalues[l], warm.shapes[l], l);
    EXPECT_EQ(warm.operations[l], ref.operations) << "lane " << l;
    EXPECT_LE(warm.operations[l], cold.operations[l]) << "lane " << l;
    warm_ops += warm.operations[l];
    cold_ops += cold.operations[l];
  }
  EXPECT_LT(warm_ops, cold_ops);
}

TEST(BatchCertify, AgreesWithEigenSolver) {
  Batch b(22, iota_lanes());
  BatchLdlt f, sturm;
  ASSERT_TRUE(f.analyze(b.pattern));
  f.factorize(b.k.data(), nullptr, nullptr);
  BatchEigenOptions opt;
  opt.num_modes.fill(7);
  BatchModes modes;
  batch_lanczos(f, b.pattern, b.m.data(), opt, modes);
  PerLane<Certificate> cert;
  batch_certify(b.pattern, b.k.data(), b.m.data(), modes, modes.converged, 1e-6, sturm, cert);
  for (int l = 0; l < kLanes; ++l) {
    const Modes ref = one_pose(b, l, 7, nullptr, true);
    EXPECT_EQ(cert[l].status, Certification::Certified) << cert[l].reason();
    EXPECT_EQ(cert[l].status, ref.certificate.status);
    EXPECT_EQ(cert[l].found, ref.certificate.found);
    EXPECT_EQ(cert[l].expected, 7);
    EXPECT_EQ(cert[l].retries, 0);
    EXPECT_NEAR(cert[l].sigma, ref.certificate.sigma, 1e-12 * ref.certificate.sigma);
    EXPECT_LE(cert[l].mode_residual, kModeResidualBound);
    EXPECT_NEAR(cert[l].mode_residual, ref.certificate.mode_residual, 1e-8);
  }
  // A lane missing a mode: its count exceeds the modes it returns.
  BatchModes broken = modes;
  broken.eigenvalues[4] = modes.eigenvalues[4].tail(6).eval();
  broken.shapes[4] = modes.shapes[4].rightCols(6).eval();
  batch_certify(b.pattern, b.k.data(), b.m.data(), broken, 1u << 4, 1e-6, sturm, cert);
  EXPECT_EQ(cert[4].status, Certification::CountMismatch);
  EXPECT_EQ(cert[4].found, 7);
  EXPECT_EQ(cert[4].expected, 6);
}

// The Lanczos convergence test's tridiagonal eigen solves, kLanes problems of one size at once:
// Eigen's eigenvalues, the last row of its eigenvectors and (from the logged rotations) all of
// them, bit for bit, on every instruction set, for random tridiagonals and ones with equal or
// tiny entries.
TEST(BatchLanczos, TridiagonalLanesAreEigens) {
  const std::string before = batch_isa();
  for (const std::string& isa : isas()) {
    ASSERT_TRUE(set_batch_isa(isa.c_str()));
    for (int m : {1, 2, 3, 7, 15, 30, 60}) {
      std::vector<double> diag(m * kLanes), sub(std::max(m - 1, 1) * kLanes), last(m * kLanes);
      for (int l = 0; l < kLanes; ++l) {
        for (int i = 0; i < m; ++i)
          diag[i * kLanes + l] = l == 1 ? 2.0 : std::sin(1.3 * i + m + l) + 0.1 * l;
        for (int i = 0; i + 1 < m; ++i)
          sub[i * kLanes + l] = l == 2 ? 1e-9 * std::cos(i) : std::cos(0.7 * i + m * l) + 1e-3;
      }
      const std::vector<double> diag0 = diag, sub0 = sub;
      batch_detail::TridiagonalLanes t;
      t.m = m;
      t.diag = diag.data();
      t.sub = sub.data();
      t.last = last.data();
      batch_detail::solve_tridiagonal_lanes(t, kAllLanes & ~(LaneMask{1} << 6));
      for (int l = 0; l < kLanes; ++l) {
        Eigen::VectorXd d(m), e(std::max(m - 1, 0));
        for (int i = 0; i < m; ++i) d[i] = diag0[i * kLanes + l];
        for (int i = 0; i + 1 < m; ++i) e[i] = sub0[i * kLanes + l];
        if (l == 6) {  // not asked for: untouched
          EXPECT_EQ(t.phase[l], batch_detail::TridiagonalLanes::Phase::Done);
          for (int i = 0; i < m; ++i) EXPECT_EQ(diag[i * kLanes + l], d[i]);
          continue;
        }
        ASSERT_EQ(t.phase[l], batch_detail::TridiagonalLanes::Phase::Done);
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig;
        eig.computeFromTridiagonal(d, e, Eigen::ComputeEigenvectors);
        for (int i = 0; i < m; ++i) {
          EXPECT_EQ(diag[i * kLanes + l], eig.eigenvalues()[i]) << isa << " m " << m << " " << l;
          EXPECT_EQ(last[i * kLanes + l], eig.eigenvectors()(m - 1, i))
              << isa << " m " << m << " lane " << l << " i " << i;
        }
        Eigen::MatrixXd q(m, m);
        batch_detail::tridiagonal_vectors(t, l, q.data());
        EXPECT_EQ(std::memcmp(q.data(), eig.eigenvectors().data(), sizeof(double) * m * m), 0)
            << isa << " m " << m << " lane " << l;
      }
    }
  }
  set_batch_isa(before.c_str());
}

// Every result byte for byte, per lane, so that ISAs and lane neighbours can be compared.
PerLane<std::vector<double>> fingerprint(const Batch& b, const std::vector<int>& lanes_of,
                                         LaneMask converging = kAllLanes) {
  BatchLdlt f, sturm;
  EXPECT_TRUE(f.analyze(b.pattern));
  PerLane<double> sigma{};
  for (int l = 0; l < kLanes; ++l) sigma[l] = 1e3 * (1 + lanes_of[l]);
  f.factorize(b.k.data(), b.m.data(), sigma.data());
  std::vector<double> rhs = soa(loads(b.n));
  // The loads follow the system, not the lane position.
  for (int l = 0; l < kLanes; ++l)
    for (int i = 0; i < b.n; ++i) rhs[i * kLanes + l] = std::sin(0.37 * i + lanes_of[l]);
  std::vector<double> x(rhs.size()), y(rhs.size()), z(rhs.size());
  f.solve(rhs.data(), x.data());
  const PerLane<double> ratio = f.min_pivot_ratio();
  f.factorize(b.k.data(), nullptr, nullptr);
  f.half_solve(rhs.data(), y.data());
  f.half_solve_t(rhs.data(), z.data());
  BatchEigenOptions opt;
  opt.num_modes.fill(6);
  BatchModes modes;
  batch_lanczos(f, b.pattern, b.m.data(), opt, modes);
  EXPECT_EQ(modes.converged, converging);
  PerLane<Certificate> cert;
  batch_certify(b.pattern, b.k.data(), b.m.data(), modes, modes.converged, 1e-6, sturm, cert);
  PerLane<std::vector<double>> lanes;
  for (int l = 0; l < kLanes; ++l) {
    std::vector<double>& out = lanes[l];
    for (const std::vector<double>* v : {&x, &y, &z})
      for (int i = 0; i < b.n; ++i) out.push_back((*v)[i * kLanes + l]);
    out.push_back(ratio[l]);
    out.push_back(static_cast<double>(modes.operations[l]));
    out.push_back(modes.converged >> l & 1);
    out.insert(out.end(), modes.eigenvalues[l].data(),
               modes.eigenvalues[l].data() + modes.eigenvalues[l].size());
    out.insert(out.end(), modes.shapes[l].data(), modes.shapes[l].data() + modes.shapes[l].size());
    out.push_back(cert[l].mode_residual);
    out.push_back(cert[l].found);
    out.push_back(static_cast<double>(cert[l].status));
  }
  return lanes;
}

TEST(BatchIsa, EveryInstructionSetGivesTheSameBits) {
  const std::vector<std::string> available = isas();
  ASSERT_FALSE(available.empty());
  EXPECT_EQ(available.back(), "generic");
  const std::string before = batch_isa();
  Batch b(22, iota_lanes());
  PerLane<std::vector<double>> first;
  for (const std::string& isa : available) {
    ASSERT_TRUE(set_batch_isa(isa.c_str()));
    EXPECT_EQ(batch_isa(), isa);
    const PerLane<std::vector<double>> now = fingerprint(b, iota_lanes());
    if (first[0].empty()) {
      first = now;
      continue;
    }
    for (int l = 0; l < kLanes; ++l) {
      ASSERT_EQ(now[l].size(), first[l].size()) << isa;
      EXPECT_EQ(std::memcmp(now[l].data(), first[l].data(), sizeof(double) * now[l].size()), 0)
          << isa << " lane " << l;
    }
  }
  set_batch_isa(before.c_str());
  EXPECT_FALSE(set_batch_isa("sse9"));
}

// Run by the next test in a child process with STIFFMAP_SIMD set; alone, checks the default.
TEST(BatchIsa, ChosenAtTheFirstCall) {
  const char* want = std::getenv("STIFFMAP_SIMD");
  if (want) {
    EXPECT_STREQ(batch_isa(), want);
  } else {
    EXPECT_EQ(batch_isa(), isas().front());
  }
}

TEST(BatchIsa, EnvironmentForcesALowerOne) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  for (const std::string& isa : isas()) {
    const std::string cmd = "STIFFMAP_SIMD=" + isa + " '" + self +
                            "' --gtest_filter=BatchIsa.ChosenAtTheFirstCall > /dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << isa;
  }
}

TEST(BatchLanes, ALaneDoesNotSeeItsNeighbours) {
  const std::vector<int> base = iota_lanes();
  const Batch b(22, base);
  const PerLane<std::vector<double>> ref = fingerprint(b, base);
  auto expect_same = [&](const PerLane<std::vector<double>>& now, const std::vector<int>& lanes_of,
                         LaneMask compare) {
    for (int l = 0; l < kLanes; ++l) {
      const int system = lanes_of[l];
      if (!(compare >> l & 1) || system < 0 || system >= kLanes) continue;
      // Lane l now holds system `system`, at lane `system` in the reference.
      ASSERT_EQ(now[l].size(), ref[system].size());
      EXPECT_EQ(std::memcmp(now[l].data(), ref[system].data(), sizeof(double) * now[l].size()), 0)
          << "system " << system << " at lane " << l;
    }
  };
  // Reversed lanes, and lanes 1, 3, 5 replaced by other systems (stiffer, softer, other mass).
  std::vector<int> reversed(base.rbegin(), base.rend());
  std::vector<int> replaced = base;
  replaced[1] = 40;
  replaced[3] = -3;
  replaced[5] = 17;
  for (const std::vector<int>& lanes_of : {reversed, replaced})
    expect_same(fingerprint(Batch(22, lanes_of), lanes_of), lanes_of, kAllLanes);
  // Lane 3 not a number, lane 5 negative definite: they fail, the others do not notice.
  Batch broken(22, base);
  for (Eigen::Index q = 0; q < broken.pattern.nonZeros(); ++q) {
    broken.k[q * kLanes + 3] = std::numeric_limits<double>::quiet_NaN();
    broken.k[q * kLanes + 5] *= -1.0;
  }
  const LaneMask sound = kAllLanes & ~(LaneMask{1} << 3 | LaneMask{1} << 5);
  expect_same(fingerprint(broken, base, sound), base, sound);
}

}  // namespace
}  // namespace stiffmap::fem
