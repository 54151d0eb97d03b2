#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>

#include "fem/eigen_solver.hpp"
#include "fem/static_solver.hpp"
#include "fixtures.hpp"

namespace stiffmap::fem {
namespace {

using test::steel;
using test::straight_beam;
using test::Support;

// An inclined Timoshenko cantilever with an EB branch, a slider, a rigid arm, a point mass and
// springs: every kind of element term of K.
Model frame() {
  Model m = straight_beam(10, 1.0, 0.7, steel(0.02), Support::Clamped, Support::Free,
                          BeamTheory::Timoshenko);
  const int sec = m.add_section(steel());
  const int a = m.add_node(0.2, 1.0), b = m.add_node(0.2, 1.0), c = m.add_node(0.5, 1.3);
  m.add_beam(5, a, sec);
  m.add_slider(a, b, {1.0, 1.0});
  m.add_beam(b, 10, sec);
  m.add_rigid_body(10, {c});
  m.add_point_mass(c, 0.2, 1e-4);
  m.add_ground_spring(a, 1e3, 2e2, 10.0);
  return m;
}

// The natural form is K: K U and u^T K u element by element equal the assembled matrix's, to
// the rounding of the assembled products (|K| |U| eps).
TEST(NaturalForm, ProductAndEnergyEqualTheAssembledK) {
  const Model m = frame();
  const System sys(m);
  const Eigen::MatrixXd U = Eigen::MatrixXd::Random(sys.num_full(), 3);
  Eigen::MatrixXd KU(sys.num_full(), 3);
  sys.stiffness_product(U, KU);
  const Eigen::MatrixXd ref = sys.K() * U;
  const Eigen::MatrixXd bound = sys.K().cwiseAbs() * U.cwiseAbs();
  EXPECT_LE(((KU - ref).cwiseAbs() - 1e-13 * bound).maxCoeff(), 0.0);
  for (int c = 0; c < 3; ++c) {
    const double e = U.col(c).dot(ref.col(c));
    EXPECT_NEAR(sys.strain_energy(U.col(c)), e, 1e-13 * U.col(c).cwiseAbs().dot(bound.col(c)));
  }
}

// A rigid motion of a finely meshed free beam (2048 elements, EA/h ~ 1e12 N/m), chosen exactly
// representable (axis-aligned, h and theta powers of 2): the natural form gives exactly no
// force and no energy; the assembled product leaves forces of ~eps |K| |u|. Before the
// refinement these were the residuals the solves could not see.
TEST(NaturalForm, ExactRigidMotionOfAFineMeshHasNoForces) {
  const Model m = straight_beam(2048, 1.0, 0.0, steel(0.02), Support::Free, Support::Free);
  const System sys(m);
  Eigen::VectorXd u(sys.num_full());
  const double theta = 0x1p-10;
  for (int n = 0; n < m.num_nodes(); ++n) {
    u[3 * n] = 0x1p-10;
    u[3 * n + 1] = 0x1p-9 + theta * m.nodes()[n].x;
    u[3 * n + 2] = theta;
  }
  Eigen::VectorXd f(sys.num_full());
  sys.stiffness_product(u, f);
  const double assembled = (sys.K() * u).cwiseAbs().maxCoeff();
  std::printf("[natural] exact rigid motion: max |K u| %.1e N assembled, %.1e natural\n", assembled,
              f.cwiseAbs().maxCoeff());
  EXPECT_GT(assembled, 0.0);
  EXPECT_EQ(f.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(sys.strain_energy(u), 0.0);
}

}  // namespace
}  // namespace stiffmap::fem
