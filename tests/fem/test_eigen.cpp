#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

#include "fem/eigen_solver.hpp"
#include "fem/static_solver.hpp"
#include "fixtures.hpp"

namespace stiffmap::fem {
namespace {

using test::beam_root;
using test::steel;
using test::straight_beam;
using test::Support;

// Every returned mode: x^T M x = 1, x_i^T M x_j = 0 and a small residual. Spectra's tolerance
// is 1e-10 on the Ritz values, so orthonormality holds to ~1e-9 and the residual relative to
// |lambda| ||M x|| to ~1e-7 (the residual of shift-invert Ritz pairs is amplified by
// ||K|| / |lambda|); tighter bounds would test rounding, not the method.
void expect_valid_modes(const SparseMatrix& K, const SparseMatrix& M, const Modes& modes,
                        double lambda_floor) {
  const Eigen::MatrixXd& X = modes.shapes;
  const Eigen::MatrixXd G = X.transpose() * (M * X);
  EXPECT_LE((G - Eigen::MatrixXd::Identity(X.cols(), X.cols())).cwiseAbs().maxCoeff(), 1e-9);
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    const Eigen::VectorXd Mx = M * X.col(j);
    const double lam = modes.eigenvalues[j];
    const double res = (K * X.col(j) - lam * Mx).norm();
    EXPECT_LE(res, 1e-7 * std::max(std::abs(lam), lambda_floor) * Mx.norm()) << "mode " << j;
    if (j > 0) {
      EXPECT_LE(modes.eigenvalues[j - 1], lam);
    }
  }
}

double lambda_unit(const Section& s, double L) {
  return s.E * s.I / (s.rho * s.A * std::pow(L, 4));
}

TEST(BeamRoots, SolvedToFullPrecision) {
  // Residual of the characteristic equation at machine precision and the textbook digits.
  for (int k = 1; k <= 6; ++k) {
    for (double sign : {-1.0, 1.0}) {
      const double b = beam_root(k, sign);
      // f(b) = cos b - sign / cosh b has |f'| ~ 1: |f| within a few ulp of b.
      EXPECT_LE(std::abs(std::cos(b) - sign / std::cosh(b)), 4e-16 * b);
    }
  }
  EXPECT_NEAR(beam_root(1, -1), 1.8751040687, 1e-10);
  EXPECT_NEAR(beam_root(1, +1), 4.7300407449, 1e-10);
}

// 32 elements, consistent mass. The relative frequency error of the cubic element is, to
// leading order, (beta h)^4 / 1440 (Fourier analysis of the uniform Hermite mesh; measured
// here to within 3 % for all six modes and all three supports). It is below the 1e-6
// only while beta h < 0.19 at 32 elements: cantilever modes 1-2, pinned-pinned mode 1,
// free-free elastic mode 1 ("strict"). Those are held to 1e-6; all six elastic modes are held
// to the leading error term itself, a sharper statement than any fixed tolerance.
struct FrequencyCase {
  const char* name;
  Support left, right;
  double sign;  // for beam_root; 0: pinned-pinned (beta L = k pi)
  int rigid;    // rigid-body modes before the first elastic one
  int strict;   // elastic modes with error below 1e-6
};

class BeamFrequencies : public ::testing::TestWithParam<FrequencyCase> {};

TEST_P(BeamFrequencies, MatchClosedFormWith32Elements) {
  const FrequencyCase c = GetParam();
  const Section s = steel();
  const double L = 1.0;
  const int n = 32, elastic = 6;
  Model m = straight_beam(n, L, 0.0, s, c.left, c.right);
  System sys(m);
  for (EigenMethod method :
       {EigenMethod::GeneralizedShiftInvert, EigenMethod::StandardShiftInvert}) {
    EigenSolver solver;
    EigenOptions opt;
    opt.num_modes = c.rigid + elastic;
    opt.method = method;
    Modes modes;
    const Status st = solver.solve(sys, opt, modes);
    ASSERT_TRUE(st.ok()) << st.message;
    const double lu = lambda_unit(s, L);
    // A zero eigenvalue is resolved only to ~ eps lambda_max; 100 eps max_j K_jj / M_jj bounds it.
    double lambda_max = 0.0;
    for (int j = 0; j < sys.num_reduced(); ++j)
      lambda_max = std::max(lambda_max, sys.Kr().coeff(j, j) / sys.Mr().coeff(j, j));
    for (int j = 0; j < c.rigid; ++j)
      EXPECT_NEAR(modes.eigenvalues[j], 0.0, 100 * 2.2e-16 * lambda_max)
          << c.name << " rigid " << j;
    for (int k = 1; k <= elastic; ++k) {
      const double beta = c.sign == 0.0 ? k * std::numbers::pi : beam_root(k, c.sign);
      const double omega = beta * beta * std::sqrt(lu);
      const double err = std::sqrt(modes.eigenvalues[c.rigid + k - 1]) / omega - 1.0;
      const double leading = std::pow(beta * L / n, 4) / 1440.0;
      if (k <= c.strict) {
        EXPECT_LE(std::abs(err), 1e-6) << c.name << " mode " << k;
      }
      EXPECT_GE(err / leading, 0.97) << c.name << " mode " << k;
      EXPECT_LE(err / leading, 1.001) << c.name << " mode " << k;
    }
    expect_valid_modes(sys.Kr(), sys.Mr(), modes, lu);
  }
}

INSTANTIATE_TEST_SUITE_P(
    All, BeamFrequencies,
    ::testing::Values(FrequencyCase{"cantilever", Support::Clamped, Support::Free, -1.0, 0, 2},
                      FrequencyCase{"pinned_pinned", Support::Pinned, Support::Roller, 0.0, 0, 1},
                      FrequencyCase{"free_free", Support::Free, Support::Free, 1.0, 3, 1}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(BeamFrequencies, ConvergenceOrderUnderMeshHalving) {
  // Cubic consistent-mass element: eigenvalue (and frequency) error O(h^4). Ratios of
  // successive errors of the first two cantilever modes for n = 2, 4, 8, 16 give orders within
  // 0.3 of 4 once in the asymptotic range (the first halving is still pre-asymptotic for mode
  // 2, hence checked from n = 4 on).
  const Section s = steel();
  const double L = 1.0, lu = lambda_unit(s, L);
  std::vector<std::array<double, 2>> err;
  for (int n : {2, 4, 8, 16}) {
    Model m = straight_beam(n, L, 0.0, s, Support::Clamped, Support::Free);
    System sys(m);
    Modes modes;
    const Status st = solve_dense_eigen(sys.Kr(), sys.Mr(), 2, modes);
    ASSERT_TRUE(st.ok()) << st.message;
    std::array<double, 2> e{};
    for (int k = 0; k < 2; ++k) {
      const double b = beam_root(k + 1, -1.0);
      e[k] = std::sqrt(modes.eigenvalues[k]) / (b * b * std::sqrt(lu)) - 1.0;
    }
    err.push_back(e);
  }
  for (std::size_t i = 1; i < err.size(); ++i)
    for (int k = 0; k < 2; ++k) {
      if (k == 1 && i == 1) continue;
      const double order = std::log2(err[i - 1][k] / err[i][k]);
      EXPECT_NEAR(order, 4.0, 0.3) << "mode " << k + 1 << " halving " << i;
    }
}

TEST(Eigen, SparseMatchesDenseOnInclinedFrameWithEverything) {
  // Inclined beams, Timoshenko element, lumped and consistent mass, point masses, springs,
  // a slider and a rigid body: the sparse shift-invert path must agree with the dense solver.
  for (MassKind kind : {MassKind::Consistent, MassKind::Lumped}) {
    Section s = steel(0.02);
    s.rotary_inertia = true;
    Model m =
        straight_beam(10, 1.0, 0.7, s, Support::Clamped, Support::Free, BeamTheory::Timoshenko);
    m.mass_kind = kind;
    const int sec = m.add_section(steel());
    const int a = m.add_node(0.2, 1.0), b = m.add_node(0.2, 1.0), c = m.add_node(0.5, 1.3);
    m.add_beam(5, a, sec);
    m.add_slider(a, b, {1.0, 1.0});
    m.add_beam(b, 10, sec);
    m.add_rigid_body(10, {c});
    m.add_point_mass(c, 0.2, 1e-4);
    m.add_ground_spring(a, 1e3, 0.0, 10.0);
    System sys(m);
    EigenSolver solver;
    EigenOptions opt;
    opt.num_modes = 6;
    Modes sparse, dense, standard;
    Status st = solver.solve(sys, opt, sparse);
    ASSERT_TRUE(st.ok()) << st.message;
    opt.method = EigenMethod::StandardShiftInvert;
    st = solver.solve(sys, opt, standard);
    ASSERT_TRUE(st.ok()) << st.message;
    expect_valid_modes(sys.Kr(), sys.Mr(), standard, sparse.eigenvalues[0]);
    st = solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense);
    ASSERT_TRUE(st.ok()) << st.message;
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(sparse.eigenvalues[j], dense.eigenvalues[j], 1e-9 * dense.eigenvalues[j]);
      EXPECT_NEAR(standard.eigenvalues[j], dense.eigenvalues[j], 1e-9 * dense.eigenvalues[j]);
      // Same mode up to sign (finish() fixes the sign by the largest component).
      EXPECT_LE((sparse.shapes.col(j) - dense.shapes.col(j)).cwiseAbs().maxCoeff(),
                1e-6 * dense.shapes.col(j).cwiseAbs().maxCoeff());
    }
    expect_valid_modes(sys.Kr(), sys.Mr(), sparse, dense.eigenvalues[0]);
    expect_valid_modes(sys.Kr(), sys.Mr(), dense, dense.eigenvalues[0]);
  }
}

TEST(Eigen, InclinedBeamHasTheSameSpectrum) {
  const Section s = steel();
  Modes flat, tilted;
  for (double alpha : {0.0, 1.1}) {
    Model m = straight_beam(16, 1.0, alpha, s, Support::Clamped, Support::Free);
    System sys(m);
    EigenSolver solver;
    EigenOptions opt;
    const Status st = solver.solve(sys, opt, alpha == 0.0 ? flat : tilted);
    ASSERT_TRUE(st.ok()) << st.message;
  }
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(tilted.eigenvalues[j], flat.eigenvalues[j], 1e-9 * flat.eigenvalues[j]);
}

TEST(Eigen, SpringMassOscillator) {
  // One node, no element: springs to ground and a point mass give lambda = k / m per DOF.
  Model m;
  const int n = m.add_node(0.0, 0.0);
  m.add_ground_spring(n, 400.0, 900.0, 2.0);
  m.add_point_mass(n, 4.0, 0.5);
  System sys(m);
  Modes modes;
  const Status st = solve_dense_eigen(sys.Kr(), sys.Mr(), 3, modes);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_NEAR(modes.eigenvalues[0], 4.0, 1e-12);
  EXPECT_NEAR(modes.eigenvalues[1], 100.0, 1e-12);
  EXPECT_NEAR(modes.eigenvalues[2], 225.0, 1e-12);
  EXPECT_NEAR(modes.frequencies_hz()[0], 2.0 / (2 * std::numbers::pi), 1e-14);
}

TEST(Eigen, WarmStartReproducesColdResultAtNeighbouringConfiguration) {
  // A frame at two neighbouring poses (one node moved): the warm start from the first pose's
  // modes must give the cold-start eigenpairs of the second pose.
  const Section s = steel();
  Model m = straight_beam(20, 1.0, 0.3, s, Support::Clamped, Support::Pinned);
  System sys(m);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 6;
  Modes first, cold, warm;
  ASSERT_TRUE(solver.solve(sys, opt, first).ok());
  m.set_node_position(10, m.nodes()[10].x + 0.01, m.nodes()[10].y - 0.005);
  sys.update(m);
  ASSERT_TRUE(solver.solve(sys, opt, cold).ok());
  opt.start = &first.shapes;
  const Status st = solver.solve(sys, opt, warm);
  ASSERT_TRUE(st.ok()) << st.message;
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(warm.eigenvalues[j], cold.eigenvalues[j], 1e-9 * cold.eigenvalues[j]);
  EXPECT_GT((cold.eigenvalues - first.eigenvalues).cwiseAbs().maxCoeff(),
            1e-6 * first.eigenvalues[0])
      << "the pose change must matter";
  expect_valid_modes(sys.Kr(), sys.Mr(), warm, warm.eigenvalues[0]);
  EXPECT_EQ(solver.cholesky().analyses(), 1) << "symbolic analysis reused across solves";
  // Reusing the static factorization of K_r (shift 0) gives the same pairs, no factorization.
  StaticSolver stat;
  ASSERT_TRUE(stat.factorize(sys).ok());
  const long before = solver.cholesky().factorizations();
  opt.stiffness_factor = &stat.cholesky();
  Modes shared;
  ASSERT_TRUE(solver.solve(sys, opt, shared).ok());
  EXPECT_EQ(solver.cholesky().factorizations(), before);
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(shared.eigenvalues[j], cold.eigenvalues[j], 1e-9 * cold.eigenvalues[j]);
  // Standard-form variant, warm-started and on the shared factor: same pairs.
  opt.method = EigenMethod::StandardShiftInvert;
  Modes standard;
  ASSERT_TRUE(solver.solve(sys, opt, standard).ok());
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(standard.eigenvalues[j], cold.eigenvalues[j], 1e-9 * cold.eigenvalues[j]);
  expect_valid_modes(sys.Kr(), sys.Mr(), standard, standard.eigenvalues[0]);
}

// The library's own Lanczos (StandardLanczos) against the dense solver and Spectra's standard
// form, cold and warm-started, on the frame with everything.
TEST(Eigen, OwnLanczosMatchesDenseAndSpectra) {
  Section s = steel(0.02);
  s.rotary_inertia = true;
  Model m = straight_beam(10, 1.0, 0.7, s, Support::Clamped, Support::Free, BeamTheory::Timoshenko);
  const int sec = m.add_section(steel());
  const int a = m.add_node(0.2, 1.0), b = m.add_node(0.2, 1.0), c = m.add_node(0.5, 1.3);
  m.add_beam(5, a, sec);
  m.add_slider(a, b, {1.0, 1.0});
  m.add_beam(b, 10, sec);
  m.add_rigid_body(10, {c});
  m.add_point_mass(c, 0.2, 1e-4);
  m.add_ground_spring(a, 1e3, 0.0, 10.0);
  System sys(m);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 6;
  Modes dense, spectra, cold, warm;
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense).ok());
  opt.method = EigenMethod::StandardShiftInvert;
  ASSERT_TRUE(solver.solve(sys, opt, spectra).ok());
  opt.method = EigenMethod::StandardLanczos;
  Status st = solver.solve(sys, opt, cold);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_FALSE(cold.fallback);
  m.set_node_position(c, 0.51, 1.29);
  sys.update(m);
  Modes dense2, spectra2;
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense2).ok());
  opt.method = EigenMethod::StandardShiftInvert;
  ASSERT_TRUE(solver.solve(sys, opt, spectra2).ok());
  opt.method = EigenMethod::StandardLanczos;
  opt.start = &cold.shapes;
  st = solver.solve(sys, opt, warm);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_FALSE(warm.fallback);
  for (const auto& [mine, ref, sp] :
       {std::tuple<const Modes*, const Modes*, const Modes*>{&cold, &dense, &spectra},
        {&warm, &dense2, &spectra2}}) {
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(mine->eigenvalues[j], ref->eigenvalues[j], 1e-9 * ref->eigenvalues[j]);
      EXPECT_NEAR(mine->eigenvalues[j], sp->eigenvalues[j], 1e-10 * sp->eigenvalues[j]);
      const double scale = ref->shapes.col(j).cwiseAbs().maxCoeff();
      EXPECT_LE((mine->shapes.col(j) - ref->shapes.col(j)).cwiseAbs().maxCoeff(), 1e-6 * scale);
      EXPECT_LE((mine->shapes.col(j) - sp->shapes.col(j)).cwiseAbs().maxCoeff(), 1e-6 * scale);
    }
  }
  expect_valid_modes(sys.Kr(), sys.Mr(), warm, dense2.eigenvalues[0]);
}

// A cantilever and a separate spring-mass oscillator: uncoupled, so the first configuration's
// six modes have exactly no component on the oscillator. Its stiffness then drops so that it
// becomes the lowest mode (crossing six beam modes); the warm-started solve must find it (it
// does through the generic component added to the start vector, and fails without it).
TEST(Eigen, OwnLanczosFindsAModeCrossingInFromAbove) {
  const Section s = steel();
  Model m = straight_beam(16, 1.0, 0.0, s, Support::Clamped, Support::Free);
  const int osc = m.add_node(2.0, 0.0);
  const double mass = 1.0;
  m.add_point_mass(osc, mass, 1.0);
  m.add_ground_spring(osc, 1e12, 1e12, 1e12);
  System sys(m);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 6;
  opt.method = EigenMethod::StandardLanczos;
  Modes first, dense_first;
  ASSERT_TRUE(solver.solve(sys, opt, first).ok());
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense_first).ok());
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(first.eigenvalues[j], dense_first.eigenvalues[j],
                1e-9 * dense_first.eigenvalues[j]);
  // The oscillator's rows are rounding-level (cold random start); zero them exactly.
  Eigen::MatrixXd start = first.shapes;
  EXPECT_LE(start.bottomRows(3).cwiseAbs().maxCoeff(), 1e-12 * start.cwiseAbs().maxCoeff());
  start.bottomRows(3).setZero();
  // Oscillator u_x at half the lowest beam eigenvalue.
  m.set_ground_spring(0, 0.5 * dense_first.eigenvalues[0] * mass, 1e12, 1e12);
  sys.update(m);
  Modes crossed, dense;
  opt.start = &start;
  const Status st = solver.solve(sys, opt, crossed);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense).ok());
  EXPECT_NEAR(dense.eigenvalues[0], 0.5 * dense_first.eigenvalues[0],
              1e-9 * dense_first.eigenvalues[0]);
  EXPECT_EQ(dense.shapes.col(0).head(sys.num_reduced() - 3).cwiseAbs().maxCoeff(), 0.0)
      << "the lowest mode is the oscillator's, on the last three reduced DOFs";
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(crossed.eigenvalues[j], dense.eigenvalues[j], 1e-9 * dense.eigenvalues[j]);
  expect_valid_modes(sys.Kr(), sys.Mr(), crossed, dense.eigenvalues[0]);
}

// With a basis too small to converge (ncv = k + 1, at most 2 ncv Lanczos steps) the own Lanczos
// hands over to Spectra, which restarts; the result is still the dense one.
TEST(Eigen, OwnLanczosFallsBackToSpectra) {
  const Section s = steel();
  Model m = straight_beam(40, 1.0, 0.3, s, Support::Clamped, Support::Pinned);
  System sys(m);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 6;
  opt.ncv = 7;
  opt.method = EigenMethod::StandardLanczos;
  Modes modes, dense;
  const Status st = solver.solve(sys, opt, modes);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_TRUE(modes.fallback);
  EXPECT_GT(modes.restarts, 0);
  ASSERT_TRUE(solve_dense_eigen(sys.Kr(), sys.Mr(), 6, dense).ok());
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(modes.eigenvalues[j], dense.eigenvalues[j], 1e-9 * dense.eigenvalues[j]);
  expect_valid_modes(sys.Kr(), sys.Mr(), modes, dense.eigenvalues[0]);
}

TEST(Eigen, ExplicitShiftAndBadInputs) {
  const Section s = steel();
  Model m = straight_beam(16, 1.0, 0.0, s, Support::Clamped, Support::Free);
  System sys(m);
  EigenSolver solver;
  EigenOptions opt;
  opt.num_modes = 3;
  Modes ref, shifted;
  ASSERT_TRUE(solver.solve(sys, opt, ref).ok());
  // Any shift below the lowest eigenvalue gives the same pairs.
  opt.shift = -0.5 * ref.eigenvalues[0];
  ASSERT_TRUE(solver.solve(sys, opt, shifted).ok());
  for (int j = 0; j < 3; ++j)
    EXPECT_NEAR(shifted.eigenvalues[j], ref.eigenvalues[j], 1e-9 * ref.eigenvalues[j]);
  // Above it K - sigma M is indefinite: reported, with the shift tried.
  opt.shift = 0.5 * (ref.eigenvalues[0] + ref.eigenvalues[1]);
  Status st = solver.solve(sys, opt, shifted);
  EXPECT_EQ(st.code, StatusCode::NotPositiveDefinite) << st.message;
  EXPECT_NE(st.message.find("below the lowest eigenvalue"), std::string::npos) << st.message;
  opt.shift = std::numeric_limits<double>::quiet_NaN();
  opt.num_modes = sys.num_reduced() + 1;
  EXPECT_EQ(solver.solve(sys, opt, shifted).code, StatusCode::InvalidArgument);
  opt.num_modes = 3;
  opt.max_iterations = 1;
  opt.ncv = 4;
  st = solver.solve(sys, opt, shifted);
  EXPECT_EQ(st.code, StatusCode::NoConvergence) << st.message;
  EXPECT_NE(st.message.find("ncv=4"), std::string::npos) << st.message;
}

}  // namespace
}  // namespace stiffmap::fem
