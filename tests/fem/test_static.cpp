#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "fem/static_solver.hpp"
#include "fixtures.hpp"

namespace stiffmap::fem {
namespace {

using test::steel;
using test::straight_beam;
using test::Support;

// Euler–Bernoulli cubic elements reproduce the exact nodal values of beams loaded at nodes
// (the exact deflection is itself cubic between nodes). The only error is rounding in the
// factorization: cond(K_r) ~ 1e9 here, so relative 1e-10 on O(1)-scaled values is the bound
// stated by the issue, met with margin in practice.
constexpr double kExact = 1e-10;

Eigen::MatrixXd solve(const Model& m, const Eigen::MatrixXd& F) {
  System sys(m);
  StaticSolver solver;
  Eigen::MatrixXd U(sys.num_full(), F.cols());
  const Status s = solver.compute(sys, F, U);
  EXPECT_TRUE(s.ok()) << s.message;
  return U;
}

TEST(Static, CantileverPointLoadAndMomentAtEveryNode) {
  const Section s = steel();
  const double L = 1.2, P = 3.0, C = 0.7;
  const int n = 12;
  Model m = straight_beam(n, L, 0.0, s, Support::Clamped, Support::Free);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 3);
  F(m.dof(n, Dof::Uy), 0) = P;
  F(m.dof(n, Dof::Rz), 1) = C;
  F(m.dof(n, Dof::Ux), 2) = P;
  const Eigen::MatrixXd U = solve(m, F);
  const double EI = s.E * s.I;
  const double vtip = P * L * L * L / (3 * EI);
  for (int i = 0; i <= n; ++i) {
    const double x = L * i / n;
    EXPECT_NEAR(U(m.dof(i, Dof::Uy), 0), P * x * x * (3 * L - x) / (6 * EI), kExact * vtip);
    EXPECT_NEAR(U(m.dof(i, Dof::Rz), 0), P * x * (2 * L - x) / (2 * EI), kExact * vtip / L);
    EXPECT_NEAR(U(m.dof(i, Dof::Uy), 1), C * x * x / (2 * EI), kExact * C * L * L / EI);
    EXPECT_NEAR(U(m.dof(i, Dof::Rz), 1), C * x / EI, kExact * C * L / EI);
    EXPECT_NEAR(U(m.dof(i, Dof::Ux), 2), P * x / (s.E * s.A), kExact * P * L / (s.E * s.A));
    EXPECT_NEAR(U(m.dof(i, Dof::Ux), 0), 0.0, kExact * vtip);
  }
}

TEST(Static, SimplySupportedMidspanLoadAndEndMoment) {
  const Section s = steel();
  const double L = 2.0, P = 5.0, C = 1.5;
  const int n = 16;
  Model m = straight_beam(n, L, 0.0, s, Support::Pinned, Support::Roller);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 2);
  F(m.dof(n / 2, Dof::Uy), 0) = -P;
  F(m.dof(0, Dof::Rz), 1) = C;
  const Eigen::MatrixXd U = solve(m, F);
  const double EI = s.E * s.I;
  const double vmid = P * L * L * L / (48 * EI);
  for (int i = 0; i <= n; ++i) {
    const double x = L * i / n;
    const double xs = std::min(x, L - x);  // symmetric
    EXPECT_NEAR(U(m.dof(i, Dof::Uy), 0), -P * xs * (3 * L * L - 4 * xs * xs) / (48 * EI),
                kExact * vmid);
    // End moment C at x = 0 (counter-clockwise): v = C x (L - x)(2L - x) / (6 EI L).
    EXPECT_NEAR(U(m.dof(i, Dof::Uy), 1), C * x * (L - x) * (2 * L - x) / (6 * EI * L),
                kExact * C * L * L / EI);
  }
  EXPECT_NEAR(U(m.dof(0, Dof::Rz), 1), C * L / (3 * EI), kExact * C * L / EI);
  EXPECT_NEAR(U(m.dof(n, Dof::Rz), 1), -C * L / (6 * EI), kExact * C * L / EI);
}

TEST(Static, InclinedCantileverMatchesAxisAligned) {
  const Section s = steel();
  const double L = 0.8, alpha = 0.9;
  const int n = 6;
  const Eigen::Vector2d e(std::cos(alpha), std::sin(alpha)), t(-std::sin(alpha), std::cos(alpha));
  Model flat = straight_beam(n, L, 0.0, s, Support::Clamped, Support::Free);
  Model tilted = straight_beam(n, L, alpha, s, Support::Clamped, Support::Free);
  Eigen::MatrixXd F0 = Eigen::MatrixXd::Zero(flat.num_dofs(), 1), F1 = F0;
  F0(flat.dof(n, Dof::Ux), 0) = 2.0;  // axial 2, transverse 3, moment 0.5
  F0(flat.dof(n, Dof::Uy), 0) = 3.0;
  F0(flat.dof(n, Dof::Rz), 0) = 0.5;
  const Eigen::Vector2d f = 2.0 * e + 3.0 * t;
  F1(tilted.dof(n, Dof::Ux), 0) = f.x();
  F1(tilted.dof(n, Dof::Uy), 0) = f.y();
  F1(tilted.dof(n, Dof::Rz), 0) = 0.5;
  const Eigen::MatrixXd U0 = solve(flat, F0), U1 = solve(tilted, F1);
  const double scale = U0.cwiseAbs().maxCoeff();
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector2d u1(U1(tilted.dof(i, Dof::Ux), 0), U1(tilted.dof(i, Dof::Uy), 0));
    EXPECT_NEAR(u1.dot(e), U0(flat.dof(i, Dof::Ux), 0), kExact * scale);
    EXPECT_NEAR(u1.dot(t), U0(flat.dof(i, Dof::Uy), 0), kExact * scale);
    EXPECT_NEAR(U1(tilted.dof(i, Dof::Rz), 0), U0(flat.dof(i, Dof::Rz), 0), kExact * scale / L);
  }
}

TEST(Static, TimoshenkoDeepCantilever) {
  // Deep beam (L / h = 2): shear deflection is ~ a fifth of the total. The shear-deformable
  // cubic element is exact at the nodes for end loads, so kExact applies for any mesh.
  Section s = steel(0.5, 0.1);
  const double L = 1.0, P = 1e4;
  for (int n : {1, 3, 8}) {
    Model m = straight_beam(n, L, 0.0, s, Support::Clamped, Support::Free, BeamTheory::Timoshenko);
    Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 1);
    F(m.dof(n, Dof::Uy), 0) = P;
    const Eigen::MatrixXd U = solve(m, F);
    const double bending = P * L * L * L / (3 * s.E * s.I);
    const double shear = P * L / (s.kappa * s.G() * s.A);
    ASSERT_GT(shear, 0.1 * bending);
    EXPECT_NEAR(U(m.dof(n, Dof::Uy), 0), bending + shear, kExact * (bending + shear)) << n;
    EXPECT_NEAR(U(m.dof(n, Dof::Rz), 0), P * L * L / (2 * s.E * s.I), kExact * bending / L);
  }
}

TEST(Static, TwoBarPinnedTruss) {
  // Two bars from pinned supports (-a, 0) and (a, 0) to an apex (0, c), pinned together there
  // (each bar its own apex node, translations shared, rotations independent). With no load
  // between nodes and pins at both ends the bars carry axial force only: the truss solution.
  const Section s = steel();
  const double a = 0.6, c = 0.8, L = std::hypot(a, c), sa = c / L, ca = a / L;
  Model m;
  const int sec = m.add_section(s);
  const int left = m.add_node(-a, 0), right = m.add_node(a, 0);
  const int apex1 = m.add_node(0, c), apex2 = m.add_node(0, c);
  m.add_beam(left, apex1, sec);
  m.add_beam(right, apex2, sec);
  m.fix_translations(left);
  m.fix_translations(right);
  m.add_pin(apex1, apex2);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 2);
  const double P = 1e3;
  F(m.dof(apex1, Dof::Uy), 0) = -P;
  F(m.dof(apex2, Dof::Ux), 1) = P;  // a load on the slave goes to the shared translation
  const Eigen::MatrixXd U = solve(m, F);
  const double EA = s.E * s.A;
  const double dv = P * L / (2 * EA * sa * sa), dh = P * L / (2 * EA * ca * ca);
  EXPECT_NEAR(U(m.dof(apex1, Dof::Uy), 0), -dv, kExact * dv);
  EXPECT_NEAR(U(m.dof(apex2, Dof::Uy), 0), -dv, kExact * dv);
  EXPECT_NEAR(U(m.dof(apex1, Dof::Ux), 0), 0.0, kExact * dv);
  EXPECT_NEAR(U(m.dof(apex1, Dof::Ux), 1), dh, kExact * dh);
  EXPECT_NEAR(U(m.dof(apex2, Dof::Ux), 1), dh, kExact * dh);
}

// Fixed-base portal (columns h, beam b), lateral load P at the beam level. Slope-deflection
// with inextensible members: k = 24 EI_c / h^3 (1 + 6 rho) / (4 + 6 rho), rho = (I_b/b)/(I_c/h).
Model portal(double h, double b, const Section& col, const Section& beam, int n, double angle) {
  Model m;
  const int sc = m.add_section(col), sb = m.add_section(beam);
  const double c = std::cos(angle), s = std::sin(angle);
  auto node = [&](double x, double y) { return m.add_node(c * x - s * y, s * x + c * y); };
  std::vector<int> ids;
  for (int i = 0; i <= n; ++i) ids.push_back(node(0, h * i / n));      // left column
  for (int i = 1; i <= n; ++i) ids.push_back(node(b * i / n, h));      // beam
  for (int i = n - 1; i >= 0; --i) ids.push_back(node(b, h * i / n));  // right column
  for (int i = 0; i < 3 * n; ++i) m.add_beam(ids[i], ids[i + 1], (i >= n && i < 2 * n) ? sb : sc);
  m.fix_node(ids.front());
  m.fix_node(ids.back());
  return m;
}

TEST(Static, PortalFrameSwayStiffnessAndRotationInvariance) {
  // The closed form ignores axial strain, which changes the sway by c / A with
  // I / (A h^2) ~ 1e-5. Two solves with A and 10 A and first-order extrapolation in 1 / A
  // leave O((I / (A h^2))^2) ~ 1e-10 plus rounding (cond(K_r) ~ 1e10): tolerance 1e-8.
  const Section col = steel(0.01, 0.01), beam = steel(0.015, 0.01);
  const double h = 1.0, b = 1.5, P = 10.0;
  const int n = 4;
  const double rho = (beam.I / b) / (col.I / h);
  const double k = 24 * col.E * col.I / (h * h * h) * (1 + 6 * rho) / (4 + 6 * rho);
  auto sway = [&](double area_factor, double angle) {
    Section c = col, bm = beam;
    c.A *= area_factor;
    bm.A *= area_factor;
    Model m = portal(h, b, c, bm, n, angle);
    Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 1);
    F(m.dof(n, Dof::Ux), 0) = P * std::cos(angle);
    F(m.dof(n, Dof::Uy), 0) = P * std::sin(angle);
    const Eigen::MatrixXd U = solve(m, F);
    return U(m.dof(n, Dof::Ux), 0) * std::cos(angle) + U(m.dof(n, Dof::Uy), 0) * std::sin(angle);
  };
  const double s1 = sway(1.0, 0.0), s10 = sway(10.0, 0.0);
  EXPECT_GT(std::abs(s1 - P / k), 1e-7 * P / k) << "axial strain should be visible";
  EXPECT_NEAR((10.0 * s10 - s1) / 9.0, P / k, 1e-8 * P / k);
  // Rotating the whole frame and its load changes nothing but rounding.
  for (double angle : {0.6, -2.2}) EXPECT_NEAR(sway(1.0, angle), s1, 1e-10 * s1) << angle;
}

// Closed-form tip stiffness of an Euler–Bernoulli cantilever of length L along angle a, in
// global (u_x, u_y, r_z) of its tip.
Eigen::Matrix3d tip_stiffness(const Section& s, double L, double a) {
  Eigen::Matrix3d kl;
  const double EI = s.E * s.I;
  kl << s.E * s.A / L, 0, 0, 0, 12 * EI / (L * L * L), -6 * EI / (L * L), 0, -6 * EI / (L * L),
      4 * EI / L;
  Eigen::Matrix3d r;
  r << std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r.transpose() * kl * r;
}

TEST(Static, SliderAgainstHandCalculation) {
  // Cantilever A along x to node a at (L, 0); cantilever B along y from (L, -L) to node b at
  // the same point. Slider (master a, slave b) along d: u_b = u_a + s d, r_b = r_a. By hand:
  // q = (u_ax, u_ay, r_a, s), u_a = Ea q, u_b = Eb q, K_q = Ea^T KA Ea + Eb^T KB Eb.
  const Section s = steel();
  const double L = 0.7;
  for (double phi : {0.0, 0.5, 1.3}) {
    const Eigen::Vector2d d(std::cos(phi), std::sin(phi));
    Model m;
    const int sec = m.add_section(s);
    const int a0 = m.add_node(0, 0), a = m.add_node(L, 0);
    const int b0 = m.add_node(L, -L), b = m.add_node(L, 0);
    m.add_beam(a0, a, sec);
    m.add_beam(b0, b, sec);
    m.fix_node(a0);
    m.fix_node(b0);
    m.add_slider(a, b, 2.0 * d);  // direction need not be unit
    Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 3);
    F(m.dof(a, Dof::Ux), 0) = 1.0;
    F(m.dof(b, Dof::Uy), 1) = 1.0;
    F(m.dof(a, Dof::Rz), 2) = 0.1;
    const Eigen::MatrixXd U = solve(m, F);

    Eigen::Matrix<double, 3, 4> Ea = Eigen::Matrix<double, 3, 4>::Zero(), Eb;
    Ea.leftCols(3).setIdentity();
    Eb = Ea;
    Eb.col(3) << d.x(), d.y(), 0;
    const Eigen::Matrix4d Kq = Ea.transpose() * tip_stiffness(s, L, 0.0) * Ea +
                               Eb.transpose() * tip_stiffness(s, L, std::numbers::pi / 2) * Eb;
    Eigen::Matrix<double, 4, 3> Fq;
    Fq.col(0) = Ea.transpose() * Eigen::Vector3d(1, 0, 0);
    Fq.col(1) = Eb.transpose() * Eigen::Vector3d(0, 1, 0);
    Fq.col(2) = Ea.transpose() * Eigen::Vector3d(0, 0, 0.1);
    const Eigen::Matrix<double, 4, 3> q = Kq.ldlt().solve(Fq);
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d ua = Ea * q.col(c), ub = Eb * q.col(c);
      const double scale = ub.head<2>().norm() + ua.head<2>().norm();
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(U(m.dof(a, static_cast<Dof>(k)), c), ua[k], kExact * scale / (k == 2 ? L : 1));
        EXPECT_NEAR(U(m.dof(b, static_cast<Dof>(k)), c), ub[k], kExact * scale / (k == 2 ? L : 1));
      }
      // Normal relative displacement is zero by construction.
      const Eigen::Vector2d rel = ub.head<2>() - ua.head<2>();
      EXPECT_NEAR(rel.x() * -d.y() + rel.y() * d.x(), 0.0, 1e-14 * scale);
    }
  }
}

TEST(Static, RigidArmAtCantileverTip) {
  // Rigid body: master = tip node t of a cantilever, slave c at offset r. A force F at c is
  // F plus the moment r x F at t; the tip response is closed form; u_c = u_t + r_t e_z x r.
  const Section s = steel();
  const double L = 1.0;
  const int n = 5;
  Model m = straight_beam(n, L, 0.0, s, Support::Clamped, Support::Free);
  const Eigen::Vector2d r(0.3, -0.4);
  const int c = m.add_node(L + r.x(), r.y());
  m.add_rigid_body(n, {c});
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 1);
  const double Fx = 2.0, Fy = 5.0;
  F(m.dof(c, Dof::Ux), 0) = Fx;
  F(m.dof(c, Dof::Uy), 0) = Fy;
  const Eigen::MatrixXd U = solve(m, F);
  const double EI = s.E * s.I, Mz = r.x() * Fy - r.y() * Fx;
  const double vt = Fy * L * L * L / (3 * EI) + Mz * L * L / (2 * EI);
  const double tt = Fy * L * L / (2 * EI) + Mz * L / EI;
  const double ut = Fx * L / (s.E * s.A);
  EXPECT_NEAR(U(m.dof(n, Dof::Uy), 0), vt, kExact * vt);
  EXPECT_NEAR(U(m.dof(n, Dof::Rz), 0), tt, kExact * tt);
  EXPECT_NEAR(U(m.dof(n, Dof::Ux), 0), ut, kExact * vt);
  EXPECT_NEAR(U(m.dof(c, Dof::Ux), 0), ut - tt * r.y(), kExact * vt);
  EXPECT_NEAR(U(m.dof(c, Dof::Uy), 0), vt + tt * r.x(), kExact * vt);
  EXPECT_NEAR(U(m.dof(c, Dof::Rz), 0), tt, kExact * tt);
}

TEST(Static, GeneralMultiPointConstraintTiesTwoCantilevers) {
  // Tip of B follows tip of A vertically with ratio g: u_B = g u_A. A load P at A's tip sees
  // k_A + g^2 k_B, k = 3 EI / L^3 (tip rotations stay independent, so each is a pure cantilever
  // under a tip force).
  const Section s = steel();
  const double L = 0.5, g = -0.6, P = 2.0;
  Model m;
  const int sec = m.add_section(s);
  const int a0 = m.add_node(0, 0), a = m.add_node(L, 0), b0 = m.add_node(0, 1),
            b = m.add_node(L, 1);
  m.add_beam(a0, a, sec);
  m.add_beam(b0, b, sec);
  m.fix_node(a0);
  m.fix_node(b0);
  m.add_constraint({b, Dof::Uy}, {{a, Dof::Uy}}, {g});
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 1);
  F(m.dof(a, Dof::Uy), 0) = P;
  const Eigen::MatrixXd U = solve(m, F);
  const double k = 3 * s.E * s.I / (L * L * L);
  const double ua = P / (k * (1 + g * g));
  EXPECT_NEAR(U(m.dof(a, Dof::Uy), 0), ua, kExact * ua);
  EXPECT_NEAR(U(m.dof(b, Dof::Uy), 0), g * ua, kExact * ua);
}

TEST(Static, GroundSpringInSeriesWithCantilever) {
  // Spring k_s at the tip in parallel with the cantilever: u = P / (3 EI / L^3 + k_s).
  const Section s = steel();
  const double L = 1.0, P = 1.0;
  Model m = straight_beam(4, L, 0.0, s, Support::Clamped, Support::Free);
  const double kb = 3 * s.E * s.I / (L * L * L);
  m.add_ground_spring(4, 0.0, 2.5 * kb, 0.0);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(m.num_dofs(), 1);
  F(m.dof(4, Dof::Uy), 0) = P;
  const Eigen::MatrixXd U = solve(m, F);
  EXPECT_NEAR(U(m.dof(4, Dof::Uy), 0), P / (3.5 * kb), kExact * P / kb);
}

}  // namespace
}  // namespace stiffmap::fem
