#include <gtest/gtest.h>

#include <cmath>

#include "fem/eigen_solver.hpp"
#include "fem/static_solver.hpp"
#include "fixtures.hpp"

namespace stiffmap::fem {
namespace {

using test::steel;
using test::straight_beam;
using test::Support;

TEST(Mechanism, FreeFloatingBeamIsRejectedNamingTheMotion) {
  Model m = straight_beam(4, 1.0, 0.0, steel(), Support::Free, Support::Free);
  System sys(m);
  StaticSolver solver;
  const Status st = solver.factorize(sys);
  EXPECT_EQ(st.code, StatusCode::Mechanism);
  EXPECT_NE(st.message.find("free motion: node"), std::string::npos) << st.message;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(sys.num_full(), 1), U = F;
  EXPECT_FALSE(solver.solve(sys, F, U).ok()) << "no solve after a failed factorization";
}

TEST(Mechanism, PinnedLinkSwingingFreely) {
  // Cantilever 0-1-2 plus a link 3-4 pinned at node 3 to the tip: the link rotates freely
  // about the pin. The null vector is the link's rotation: u_y of node 4 and r_z of 3 and 4.
  const Section s = steel();
  Model m = straight_beam(2, 1.0, 0.0, s, Support::Clamped, Support::Free);
  const int sec = m.add_section(s);
  const int a = m.add_node(1.0, 0.0), b = m.add_node(1.5, 0.0);
  m.add_beam(a, b, sec);
  m.add_pin(2, a);
  System sys(m);
  StaticSolver solver;
  const Status st = solver.factorize(sys);
  ASSERT_EQ(st.code, StatusCode::Mechanism) << st.message;
  EXPECT_NE(st.message.find("node 4 u_y"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("node 4 r_z"), std::string::npos) << st.message;
  EXPECT_EQ(st.message.find("node 1"), std::string::npos) << "the clamped part does not move";
  // Restraining the link's rotation at its free end by a torsional spring removes it.
  m.add_ground_spring(b, 0.0, 0.0, 1.0);
  System fixed(m);
  EXPECT_TRUE(solver.factorize(fixed).ok());
}

TEST(Mechanism, NegativeStiffnessIsNotAMechanism) {
  Model m = straight_beam(2, 1.0, 0.0, steel(), Support::Clamped, Support::Free);
  m.add_ground_spring(2, 0.0, -1e9, 0.0);
  System sys(m);
  StaticSolver solver;
  const Status st = solver.factorize(sys);
  EXPECT_EQ(st.code, StatusCode::NotPositiveDefinite) << st.message;
}

TEST(Constraints, ConflictsAndCyclesAreModelErrors) {
  Model m = straight_beam(2, 1.0, 0.0, steel(), Support::Clamped, Support::Free);
  const int a = m.add_node(1.0, 0.0);
  m.add_pin(2, a);
  {
    Model c = m;
    c.add_pin(1, a);  // a's translations slaved twice
    EXPECT_THROW(System{c}, ModelError);
  }
  {
    Model c = m;
    c.fix(a, Dof::Ux);  // fixed and slave
    EXPECT_THROW(System{c}, ModelError);
  }
  {
    Model c = m;
    c.add_constraint({1, Dof::Rz}, {{a, Dof::Rz}}, {1.0});
    c.add_constraint({a, Dof::Rz}, {{1, Dof::Rz}}, {2.0});  // cycle
    EXPECT_THROW(System{c}, ModelError);
  }
  System sys(m);
  Model other = m;
  other.add_node(3.0, 3.0);
  EXPECT_THROW(sys.update(other), ModelError) << "different topology";
}

TEST(Constraints, ChainedConstraintsResolve) {
  // Rigid body whose master is itself pinned to a cantilever tip, slave loaded: equals the
  // rigid arm directly on the tip (translations shared by the pin, rotation by a MPC).
  const Section s = steel();
  const double L = 1.0;
  Model direct = straight_beam(3, L, 0.0, s, Support::Clamped, Support::Free);
  const int c1 = direct.add_node(L + 0.2, 0.3);
  direct.add_rigid_body(3, {c1});
  Model chained = straight_beam(3, L, 0.0, s, Support::Clamped, Support::Free);
  const int hub = chained.add_node(L, 0.0);
  const int c2 = chained.add_node(L + 0.2, 0.3);
  chained.add_rigid_body(hub, {c2});
  chained.add_pin(3, hub);
  chained.add_constraint({hub, Dof::Rz}, {{3, Dof::Rz}}, {1.0});
  auto tip = [](Model& m, int c) {
    System sys(m);
    StaticSolver solver;
    Eigen::MatrixXd F = Eigen::MatrixXd::Zero(sys.num_full(), 1), U = F;
    F(m.dof(c, Dof::Uy), 0) = 1.0;
    F(m.dof(c, Dof::Ux), 0) = 0.5;
    EXPECT_TRUE(solver.compute(sys, F, U).ok());
    return Eigen::Vector3d(U(m.dof(c, Dof::Ux), 0), U(m.dof(c, Dof::Uy), 0),
                           U(m.dof(c, Dof::Rz), 0));
  };
  const Eigen::Vector3d a = tip(direct, c1), b = tip(chained, c2);
  EXPECT_LE((a - b).norm(), 1e-10 * a.norm());
}

TEST(Constraints, ReducedMatricesAreSymmetricPositiveDefiniteAndMatchDense) {
  // K_r = T^T K T, M_r = T^T M T computed in the fixed pattern equal the dense products, are
  // symmetric, and change with the pose without a new symbolic analysis.
  const Section s = steel();
  Model m = straight_beam(6, 1.0, 0.2, s, Support::Clamped, Support::Free);
  const int sec = m.add_section(s);
  const int a = m.add_node(0.6, 0.9), b = m.add_node(0.6, 0.9), c = m.add_node(0.9, 1.1);
  m.add_beam(3, a, sec);
  const int sl = m.add_slider(a, b, {0.3, 1.0});
  m.add_beam(b, 6, sec);
  m.add_rigid_body(6, {c});
  m.add_point_mass(c, 1.0, 0.01);
  System sys(m);
  StaticSolver solver;
  EigenSolver eig;
  Modes modes;
  for (int pose = 0; pose < 3; ++pose) {
    m.set_node_position(c, 0.9 + 0.1 * pose, 1.1 - 0.05 * pose);
    m.set_slider_direction(sl, {0.3 + 0.2 * pose, 1.0});
    sys.update(m);
    const Eigen::MatrixXd T(sys.T()), K(sys.K()), M(sys.M());
    const Eigen::MatrixXd Kr = T.transpose() * K * T, Mr = T.transpose() * M * T;
    EXPECT_LE((Eigen::MatrixXd(sys.Kr()) - Kr).cwiseAbs().maxCoeff(), 1e-12 * Kr.norm());
    EXPECT_LE((Eigen::MatrixXd(sys.Mr()) - Mr).cwiseAbs().maxCoeff(), 1e-12 * Mr.norm());
    EXPECT_LE((Kr - Kr.transpose()).cwiseAbs().maxCoeff(), 1e-12 * Kr.norm());
    // Rigid-body slave row: u_cx = u_6x - r_y th_6 with the current offset.
    const double ry = m.nodes()[c].y - m.nodes()[6].y;
    EXPECT_NEAR(sys.T().coeff(m.dof(c, Dof::Ux), sys.dof_map().reduced_index(m.dof(6, Dof::Rz))),
                -ry, 1e-15);
    EXPECT_TRUE(solver.factorize(sys).ok());
    EXPECT_TRUE(eig.solve(sys, EigenOptions{}, modes).ok());
  }
  EXPECT_EQ(solver.cholesky().analyses(), 1);
  EXPECT_EQ(solver.cholesky().factorizations(), 3);
  EXPECT_EQ(eig.cholesky().analyses(), 1);
  EXPECT_GT(solver.cholesky().min_pivot_ratio(), 1e-11);
}

TEST(Cholesky, PartsComposeToTheFullSolve) {
  // A^{-1} b = P^T L^{-T} L^{-1} P b, for both factor layouts.
  Model m = straight_beam(10, 1.0, 0.4, steel(), Support::Clamped, Support::Pinned);
  System sys(m);
  for (CholmodMode mode : {CholmodMode::Simplicial, CholmodMode::Supernodal}) {
    Cholesky chol(CholeskyOptions{mode});
    ASSERT_TRUE(chol.factorize(sys.Kr()).ok());
    const int n = sys.num_reduced();
    Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0), x(n), t1(n), t2(n), y(n);
    chol.solve(b.data(), x.data());
    chol.solve_part(Cholesky::Part::P, b.data(), t1.data());
    chol.solve_part(Cholesky::Part::L, t1.data(), t2.data());
    chol.solve_part(Cholesky::Part::Lt, t2.data(), t1.data());
    chol.solve_part(Cholesky::Part::Pt, t1.data(), y.data());
    EXPECT_LE((x - y).norm(), 1e-12 * x.norm());
    EXPECT_LE((sys.Kr() * x - b).norm(), 1e-6 * b.norm());  // cond(K_r) ~ 1e9
  }
}

TEST(Constraints, SupernodalAndAutoModesAgreeWithSimplicial) {
  Model m = straight_beam(40, 1.0, 0.3, steel(), Support::Clamped, Support::Pinned);
  System sys(m);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(sys.num_full(), 2);
  F(m.dof(20, Dof::Uy), 0) = 1.0;
  F(m.dof(20, Dof::Rz), 1) = 1.0;
  Eigen::MatrixXd U[3];
  int i = 0;
  for (CholmodMode mode : {CholmodMode::Simplicial, CholmodMode::Supernodal, CholmodMode::Auto}) {
    StaticSolver solver(CholeskyOptions{mode});
    U[i] = Eigen::MatrixXd::Zero(sys.num_full(), 2);
    EXPECT_TRUE(solver.compute(sys, F, U[i]).ok());
    ++i;
  }
  EXPECT_LE((U[1] - U[0]).cwiseAbs().maxCoeff(), 1e-10 * U[0].cwiseAbs().maxCoeff());
  EXPECT_LE((U[2] - U[0]).cwiseAbs().maxCoeff(), 1e-10 * U[0].cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace stiffmap::fem
