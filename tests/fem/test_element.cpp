#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "fem/element.hpp"
#include "fem/status.hpp"
#include "fixtures.hpp"

namespace stiffmap::fem {
namespace {

using test::steel;

// Rigid motions of the element between (x1, y1) and (x2, y2): two translations, one rotation
// about the origin. They must be in the null space of K for any orientation.
Eigen::Matrix<double, 6, 3> rigid_modes(double x1, double y1, double x2, double y2) {
  Eigen::Matrix<double, 6, 3> r;
  r.col(0) << 1, 0, 0, 1, 0, 0;
  r.col(1) << 0, 1, 0, 0, 1, 0;
  r.col(2) << -y1, x1, 1, -y2, x2, 1;
  return r;
}

class ElementOrientation
    : public ::testing::TestWithParam<std::tuple<double, BeamTheory, MassKind>> {};

TEST_P(ElementOrientation, SymmetricRigidFreeAndMassConserving) {
  const auto [alpha, theory, kind] = GetParam();
  Section s = steel(0.05);
  s.rotary_inertia = theory == BeamTheory::Timoshenko;
  const double L = 0.3, x1 = 0.2, y1 = -0.1;
  const double x2 = x1 + L * std::cos(alpha), y2 = y1 + L * std::sin(alpha);
  Matrix6 K, M;
  beam_matrices(s, theory, kind, x1, y1, x2, y2, K, M);
  const double kscale = K.cwiseAbs().maxCoeff();
  // Relative 1e-13: a few roundings of O(1) trigonometric products.
  EXPECT_LE((K - K.transpose()).cwiseAbs().maxCoeff(), 1e-13 * kscale);
  EXPECT_LE((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-13 * M.cwiseAbs().maxCoeff());
  const auto r = rigid_modes(x1, y1, x2, y2);
  EXPECT_LE((K * r).cwiseAbs().maxCoeff(), 1e-12 * kscale);
  // Kinetic energy of a unit translation in any direction is that of the whole mass.
  const double m = s.rho * s.A * L;
  for (double phi : {0.0, 0.7, 2.0}) {
    Eigen::Matrix<double, 6, 1> u;
    u << std::cos(phi), std::sin(phi), 0, std::cos(phi), std::sin(phi), 0;
    EXPECT_NEAR(u.dot(M * u), m, 1e-13 * m);
  }
  // Exactly three zero eigenvalues (the rigid motions) and three positive ones; M positive.
  Eigen::SelfAdjointEigenSolver<Matrix6> ek(K), em(M);
  EXPECT_LE(std::abs(ek.eigenvalues()[2]), 1e-12 * kscale);
  EXPECT_GT(ek.eigenvalues()[3], 1e-6 * kscale);
  EXPECT_GT(em.eigenvalues()[0], 0.0);
}

INSTANTIATE_TEST_SUITE_P(
    All, ElementOrientation,
    ::testing::Combine(::testing::Values(0.0, 0.4, std::numbers::pi / 2, 2.5, -1.0),
                       ::testing::Values(BeamTheory::EulerBernoulli, BeamTheory::Timoshenko),
                       ::testing::Values(MassKind::Consistent, MassKind::Lumped)));

TEST(Element, TimoshenkoTendsToEulerBernoulliAsShearStiffnessGrows) {
  Section s = steel(0.05);
  const double L = 0.2;
  const Matrix6 eb = local_stiffness(s, L, BeamTheory::EulerBernoulli);
  const Matrix6 mb = local_mass(s, L, BeamTheory::EulerBernoulli, MassKind::Consistent);
  s.kappa = 1e12;  // Phi ~ 1e-14: relative difference of that order
  const Matrix6 et = local_stiffness(s, L, BeamTheory::Timoshenko);
  const Matrix6 mt = local_mass(s, L, BeamTheory::Timoshenko, MassKind::Consistent);
  EXPECT_LE((et - eb).cwiseAbs().maxCoeff(), 1e-12 * eb.cwiseAbs().maxCoeff());
  EXPECT_LE((mt - mb).cwiseAbs().maxCoeff(), 1e-12 * mb.cwiseAbs().maxCoeff());
}

TEST(Element, ConsistentMassIsTheClassicalCubicMatrix) {
  // Independent check of Przemieniecki's Phi = 0 coefficients: the 156/22/54/13/4/3 matrix.
  const Section s = steel();
  const double L = 0.5;
  const double m = s.rho * s.A * L;
  const Matrix6 M = local_mass(s, L, BeamTheory::EulerBernoulli, MassKind::Consistent);
  const double c = m / 420.0;
  EXPECT_NEAR(M(1, 1), 156 * c, 1e-15 * m);
  EXPECT_NEAR(M(1, 2), 22 * L * c, 1e-15 * m);
  EXPECT_NEAR(M(1, 4), 54 * c, 1e-15 * m);
  EXPECT_NEAR(M(1, 5), -13 * L * c, 1e-15 * m);
  EXPECT_NEAR(M(2, 2), 4 * L * L * c, 1e-15 * m);
  EXPECT_NEAR(M(2, 4), 13 * L * c, 1e-15 * m);
  EXPECT_NEAR(M(2, 5), -3 * L * L * c, 1e-15 * m);
  EXPECT_NEAR(M(0, 0), m / 3, 1e-15 * m);
  EXPECT_NEAR(M(0, 3), m / 6, 1e-15 * m);
}

TEST(Element, GlobalMatricesAreRotatedLocalOnes) {
  // The in-place rotation used by beam_matrices equals R^T k R with the explicit R.
  Section s = steel(0.03);
  s.rotary_inertia = true;
  const double L = 0.4, a = 2.2;
  Matrix6 K, M;
  beam_matrices(s, BeamTheory::Timoshenko, MassKind::Consistent, 0.1, 0.2, 0.1 + L * std::cos(a),
                0.2 + L * std::sin(a), K, M);
  const Matrix6 R = rotation(std::cos(a), std::sin(a));
  const Matrix6 Kr = R.transpose() * local_stiffness(s, L, BeamTheory::Timoshenko) * R;
  const Matrix6 Mr =
      R.transpose() * local_mass(s, L, BeamTheory::Timoshenko, MassKind::Consistent) * R;
  EXPECT_LE((K - Kr).cwiseAbs().maxCoeff(), 1e-13 * Kr.cwiseAbs().maxCoeff());
  EXPECT_LE((M - Mr).cwiseAbs().maxCoeff(), 1e-13 * Mr.cwiseAbs().maxCoeff());
}

TEST(Element, RejectsZeroLength) {
  Matrix6 K, M;
  EXPECT_THROW(
      beam_matrices(steel(), BeamTheory::EulerBernoulli, MassKind::Consistent, 1, 1, 1, 1, K, M),
      ModelError);
}

}  // namespace
}  // namespace stiffmap::fem
