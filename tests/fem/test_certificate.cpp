#include <gtest/gtest.h>

#include <cmath>

#include "fem/eigen_solver.hpp"
#include "fem/sturm.hpp"
#include "fixtures.hpp"

namespace stiffmap::fem {
namespace {

using test::steel;
using test::straight_beam;
using test::Support;

// Spectra's Lanczos restarts with a random vector when the residual norm falls below the absolute
// eps sqrt(n), which at eigenvalues ~1e3 (operator norm ~1e-3) happens as soon as the Krylov
// space has used up the start vector: that random vector hides a missed mode. With the density
// 1e12 times steel's (a change of the mass unit) the operator norm is ~1e9 and Spectra keeps to
// the Krylov space of its start vector, as a Lanczos without that safeguard would.
constexpr double kHeavy = 1e12;
Section heavy_steel() {
  Section s = steel();
  s.rho *= kHeavy;
  return s;
}

void expect_dense(const System& sys, const Modes& modes, double rel) {
  Modes dense;
  ASSERT_TRUE(
      solve_dense_eigen(sys.Kr(), sys.Mr(), static_cast<int>(modes.eigenvalues.size()), dense)
          .ok());
  for (Eigen::Index j = 0; j < dense.eigenvalues.size(); ++j)
    EXPECT_NEAR(modes.eigenvalues[j], dense.eigenvalues[j], rel * dense.eigenvalues[j])
        << "mode " << j;
}

// Sylvester: the negative pivots of L D L^T of K - sigma M are the eigenvalues below sigma.
TEST(SturmCount, EqualsTheDenseSpectrumBetweenEveryPair) {
  Section s = steel(0.02);
  Model m = straight_beam(12, 1.0, 0.4, s, Support::Clamped, Support::Pinned);
  const int tip = m.add_node(1.3, 0.6);
  m.add_beam(6, tip, m.add_section(steel()));
  m.add_point_mass(tip, 0.3, 1e-3);
  System sys(m);
  Modes dense;
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), sys.num_reduced(), dense).ok());
  SturmCount count;
  EXPECT_EQ(count.below(sys.Kr(), sys.Mr(), 0.5 * dense.eigenvalues[0]), 0);
  for (int j = 0; j + 1 < 12; ++j) {
    const double sigma = 0.5 * (dense.eigenvalues[j] + dense.eigenvalues[j + 1]);
    EXPECT_EQ(count.below(sys.Kr(), sys.Mr(), sigma), j + 1) << "sigma " << sigma;
  }
  EXPECT_EQ(count.analyses(), 1);
  EXPECT_EQ(count.factorizations(), 12);
}

Model two_identical_cantilevers(int n) {
  Model m = straight_beam(n, 1.0, 0.0, heavy_steel(), Support::Clamped, Support::Free);
  const int sec = m.add_section(heavy_steel());
  const int first = m.num_nodes();
  for (int i = 0; i <= n; ++i) m.add_node(1.0 * i / n, 0.5);
  for (int i = 0; i < n; ++i) m.add_beam(first + i, first + i + 1, sec);
  m.fix_node(first);
  return m;
}

// Two identical decoupled cantilevers: every eigenvalue is double. Warm-started from the first
// cantilever's modes alone (the second's rows exactly zero), Spectra's Lanczos only sees one
// vector of each two-dimensional eigenspace and returns each eigenvalue once. The own Lanczos
// (generic start component) finds both copies and is certified at once.
TEST(Certificate, DegeneratePairsAreFoundByTheDeflatedRetry) {
  const int n = 10;
  Model m = two_identical_cantilevers(n);
  System sys(m);
  Modes dense;
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense).ok());
  ASSERT_NEAR(dense.eigenvalues[1], dense.eigenvalues[0], 1e-10 * dense.eigenvalues[0]);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 6;
  opt.method = EigenMethod::StandardLanczos;
  opt.certify = true;
  Modes own;
  ASSERT_TRUE(solver.solve(sys, opt, own).ok());
  EXPECT_EQ(own.certificate.status, Certification::Certified) << own.certificate.reason();
  EXPECT_EQ(own.certificate.retries, 0);
  expect_dense(sys, own, 1e-9);

  // Reduced DOFs of the first cantilever: the free DOFs of its nodes, numbered first. Both
  // then stiffen by 5 %, so that the start is no longer an invariant subspace (on which
  // Spectra would restart with a random vector).
  const int half = sys.num_reduced() / 2;
  Eigen::MatrixXd start = own.shapes;
  start.bottomRows(half).setZero();
  ASSERT_GT(start.norm(), 0.1 * own.shapes.norm());
  Section stiffer = heavy_steel();
  stiffer.E *= 1.05;
  m.set_section(0, stiffer);
  m.set_section(1, stiffer);
  sys.update(m);
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense).ok());
  opt.method = EigenMethod::StandardShiftInvert;
  opt.start = &start;
  opt.certify = false;
  Modes naive;
  ASSERT_TRUE(solver.solve(sys, opt, naive).ok());
  EXPECT_EQ(naive.certificate.status, Certification::NotChecked);
  EXPECT_GT(naive.eigenvalues[1], 2.0 * dense.eigenvalues[1]) << "the naive solve misses a copy";

  opt.certify = true;
  Modes modes;
  ASSERT_TRUE(solver.solve(sys, opt, modes).ok());
  EXPECT_EQ(modes.certificate.status, Certification::Certified) << modes.certificate.reason();
  EXPECT_GE(modes.certificate.retries, 1);
  EXPECT_EQ(modes.certificate.found, 6);
  EXPECT_LE(modes.certificate.mode_residual, kModeResidualBound);
  expect_dense(sys, modes, 1e-9);
  const Eigen::MatrixXd G = modes.shapes.transpose() * (sys.Mr() * modes.shapes);
  EXPECT_LE((G - Eigen::MatrixXd::Identity(6, 6)).cwiseAbs().maxCoeff(), 1e-9);
}

// A cantilever and a decoupled oscillator. The first solve does not have the oscillator among
// its modes; its u_x spring then drops to `ratio` times the lowest beam eigenvalue, and the
// solve is warm-started from the previous modes with the oscillator's rows exactly zero, with
// Spectra's Lanczos, whose start vector has no generic component: the oscillator stays outside
// every Krylov space.
class CrossingIn : public ::testing::TestWithParam<double> {};

TEST_P(CrossingIn, IsCaughtByTheSturmCountAndRecovered) {
  const double ratio = GetParam();
  Model m = straight_beam(16, 1.0, 0.0, heavy_steel(), Support::Clamped, Support::Free);
  const int osc = m.add_node(2.0, 0.0);
  m.add_point_mass(osc, kHeavy, kHeavy);
  m.add_ground_spring(osc, 1e12, 1e12, 1e12);
  System sys(m);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 6;
  opt.method = EigenMethod::StandardShiftInvert;
  Modes first;
  ASSERT_TRUE(solver.solve(sys, opt, first).ok());
  Eigen::MatrixXd start = first.shapes;
  start.bottomRows(3).setZero();
  // The beam changes too (E + 5 %), so that the start is not an invariant subspace.
  Section stiffer = heavy_steel();
  stiffer.E *= 1.05;
  m.set_section(0, stiffer);
  m.set_ground_spring(0, ratio * first.eigenvalues[0] * kHeavy, 1e12, 1e12);
  sys.update(m);
  opt.start = &start;
  Modes naive, dense;
  ASSERT_TRUE(solver.solve(sys, opt, naive).ok());
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense).ok());
  const double osc_lambda = ratio * first.eigenvalues[0];
  const auto has_oscillator = [&](const Modes& x) {
    for (Eigen::Index j = 0; j < x.eigenvalues.size(); ++j)
      if (std::abs(x.eigenvalues[j] - osc_lambda) < 1e-6 * osc_lambda) return true;
    return false;
  };
  ASSERT_TRUE(has_oscillator(dense)) << "the oscillator is among the lowest six";
  EXPECT_FALSE(has_oscillator(naive)) << "the naive solve misses the oscillator";

  opt.certify = true;
  Modes modes;
  ASSERT_TRUE(solver.solve(sys, opt, modes).ok());
  EXPECT_EQ(modes.certificate.status, Certification::Certified) << modes.certificate.reason();
  EXPECT_GE(modes.certificate.retries, 1);
  expect_dense(sys, modes, 1e-9);
}

// Below the lowest beam mode, between beam modes 3 and 4 (lambda_j / lambda_1 = 1, 39, 308,
// 1183, ...), and a tiny frequency (1e-4 of the lowest eigenvalue) next to the beam's.
INSTANTIATE_TEST_SUITE_P(Ratios, CrossingIn, ::testing::Values(0.9, 500.0, 1e-4));

TEST(Certificate, AWellPosedSolveIsCertifiedWithoutRetry) {
  for (EigenMethod method : {EigenMethod::GeneralizedShiftInvert, EigenMethod::StandardShiftInvert,
                             EigenMethod::StandardLanczos}) {
    Model m = straight_beam(20, 1.0, 0.3, steel(), Support::Clamped, Support::Pinned);
    System sys(m);
    EigenSolver solver;
    EigenOptions opt;
    opt.num_modes = 6;
    opt.method = method;
    opt.certify = true;
    Modes modes;
    ASSERT_TRUE(solver.solve(sys, opt, modes).ok());
    EXPECT_EQ(modes.certificate.status, Certification::Certified) << modes.certificate.reason();
    EXPECT_EQ(modes.certificate.retries, 0);
    EXPECT_EQ(modes.certificate.found, 6);
    EXPECT_GT(modes.certificate.sigma, modes.eigenvalues[5]);
    EXPECT_LT(modes.certificate.sigma, 1.001 * modes.eigenvalues[5]);
    EXPECT_LE(modes.certificate.mode_residual, kModeResidualBound);
    expect_dense(sys, modes, 1e-9);
  }
}

}  // namespace
}  // namespace stiffmap::fem
