#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <vector>

#include "lumped/model.hpp"

namespace stiffmap::lumped {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using mechanism::Params;
using mechanism::Pose;
using mechanism::Reason;
using Vec7 = Eigen::Matrix<double, 7, 1>;

// The closure equations exactly as printed, Eqs. 8-10, in x = (x_B, y_B, theta_B) and
// q_ext = (q1, q2, L1, L3, L2, L4, q3).
Vector3d closure(const mechanism::Model& m, const Vector3d& x, const Vec7& q) {
  const double xB = x(0), yB = x(1), th = x(2);
  const double q1 = q(0), q2 = q(1), L1 = q(2), L3 = q(3), L2 = q(4), L4 = q(5), q3 = q(6);
  const double L0 = m.L0, L5 = m.L5;
  return {std::pow(-L1 * std::cos(q1) - L0 + xB + L5 * std::cos(th), 2) +
              std::pow(-L1 * std::sin(q1) + yB + L5 * std::sin(th), 2) - L2 * L2,
          std::pow(L3 * std::cos(q2) + L0 + xB - L5 * std::cos(th), 2) +
              std::pow(-L3 * std::sin(q2) + yB - L5 * std::sin(th), 2) - L4 * L4,
          th - q3};
}

Vec7 qext(const mechanism::Model& m, const mechanism::Data& d) {
  Vec7 q;
  q << d.q1, d.q2, m.L1, m.L3, m.L2, m.L4, d.pose.theta;
  return q;
}

Vector3d vec(const Pose& p) { return {p.x, p.y, p.theta}; }
Pose pose(const Vector3d& x) { return {x(0), x(1), x(2)}; }

// Forward kinematics by Newton on the printed closure: the pose for given q_ext.
Vector3d forward(const mechanism::Model& m, const Vec7& q, Vector3d x) {
  for (int it = 0; it < 30; ++it) {
    Matrix3d Jx;
    const double h = 1e-7;
    for (int k = 0; k < 3; ++k) {
      Vector3d dx = Vector3d::Zero();
      dx(k) = h;
      Jx.col(k) = (closure(m, x + dx, q) - closure(m, x - dx, q)) / (2 * h);
    }
    const Vector3d step = Jx.partialPivLu().solve(closure(m, x, q));
    x -= step;
    if (step.norm() < 1e-16) break;
  }
  return x;
}

double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / b.norm(); }

std::vector<Pose> test_poses() {
  return {{0, 0.55, 0},      {0.12, 0.6, 0},     {-0.2, 0.5, 0},    {0.05, 0.45, 0},
          {0.1, 0.62, 0.06}, {-0.08, 0.5, -0.1}, {0.25, 0.55, 0.02}};
}

// Unequal limbs, offset centres of mass and a raised parallelogram, so that no symbol can
// stand in for another (e.g. L2 for L4, correction 2) unnoticed.
Params asymmetric() {
  Params p = mechanism::table1();
  p.link[3].length = 0.33;
  p.link[4].length = 0.45;
  p.link[3].mass = 0.29;
  p.link[4].mass = 0.25;
  p.link[2].area *= 1.3;
  p.link[3].inertia *= 0.8;
  p.link[6].length = 0.09;
  p.yP = 0.03;
  return p;
}

struct Fixture : ::testing::Test {
  Params params = mechanism::table1();
  Model paper{params, {PassiveInertia::Paper}};
  Model consistent{params, {PassiveInertia::Consistent}};
  Model asym_paper{asymmetric(), {PassiveInertia::Paper}};
  Model asym_consistent{asymmetric(), {PassiveInertia::Consistent}};
  std::vector<std::pair<const Model*, const Model*>> sets{{&paper, &consistent},
                                                          {&asym_paper, &asym_consistent}};
  Data d;
};

TEST_F(Fixture, PosesAreReachable) {
  for (auto [pm, cm] : sets) {
    for (const Pose& p : test_poses()) EXPECT_EQ(evaluate(*pm, d, p), Reason::Reachable);
  }
}

TEST_F(Fixture, JxAndJqextAreTheDerivativesOfTheClosure) {
  for (auto [pm, cm] : sets) {
    const auto& m = pm->mech;
    for (const Pose& p : test_poses()) {
      ASSERT_EQ(evaluate(*pm, d, p), Reason::Reachable);
      const Vector3d x = vec(p);
      const Vec7 q = qext(m, d.mech);
      const double h = 1e-6;
      Matrix3d Jx;
      Eigen::Matrix<double, 3, 7> Jq;
      for (int k = 0; k < 3; ++k) {
        Vector3d dx = Vector3d::Zero();
        dx(k) = h;
        Jx.col(k) = (closure(m, x + dx, q) - closure(m, x - dx, q)) / (2 * h);
      }
      for (int k = 0; k < 7; ++k) {
        Vec7 dq = Vec7::Zero();
        dq(k) = h;
        Jq.col(k) = -(closure(m, x, q + dq) - closure(m, x, q - dq)) / (2 * h);
      }
      EXPECT_LT(rel(d.passive.Jx, Jx), 1e-8);
      EXPECT_LT(rel(d.passive.Jqext, Jq), 1e-8);
      EXPECT_LT(rel(d.no_passive.Jx, Jx.topLeftCorner<2, 2>()), 1e-8);
      EXPECT_LT(rel(d.no_passive.Jqext, Jq.topLeftCorner<2, 6>()), 1e-8);
    }
  }
}

TEST_F(Fixture, JprimeIsTheForwardKinematicsDerivative) {
  for (auto [pm, cm] : sets) {
    const auto& m = pm->mech;
    for (const Pose& p : test_poses()) {
      ASSERT_EQ(evaluate(*pm, d, p), Reason::Reachable);
      const Vec7 q = qext(m, d.mech);
      Eigen::Matrix<double, 3, 7> fd;
      const double h = 1e-6;
      for (int k = 0; k < 7; ++k) {
        Vec7 dq = Vec7::Zero();
        dq(k) = h;
        fd.col(k) = (forward(m, q + dq, vec(p)) - forward(m, q - dq, vec(p))) / (2 * h);
      }
      EXPECT_LT(rel(d.passive.Jprime, fd), 1e-7);
    }
  }
}

TEST_F(Fixture, ConventionalJacobianIsTheInverseKinematicsDerivative) {
  for (auto [pm, cm] : sets) {
    mechanism::Data e;
    for (const Pose& p : test_poses()) {
      ASSERT_EQ(evaluate(*pm, d, p), Reason::Reachable);
      Matrix3d fd;
      const double h = 1e-6;
      for (int k = 0; k < 3; ++k) {
        Vector3d dx = Vector3d::Zero();
        dx(k) = h;
        mechanism::inverse_kinematics(pm->mech, e, pose(vec(p) + dx));
        const Vector3d qp(e.q1, e.q2, e.pose.theta);
        mechanism::inverse_kinematics(pm->mech, e, pose(vec(p) - dx));
        const Vector3d qm(e.q1, e.q2, e.pose.theta);
        fd.col(k) = (qp - qm) / (2 * h);
      }
      EXPECT_LT(rel(d.passive.J, fd), 1e-8);
      EXPECT_LT(rel(d.no_passive.J, fd.topLeftCorner<2, 2>()), 1e-8);
    }
  }
}

// Centre-of-mass velocity and angular rate of every link per unit pose rate, by central
// differences of the inverse kinematics along x_dot.
std::array<Vector3d, 9> link_rates(const mechanism::Model& m, const Pose& p, const Vector3d& xdot,
                                   double h = 1e-6) {
  mechanism::Data a, b;
  mechanism::inverse_kinematics(m, a, pose(vec(p) + h * xdot));
  mechanism::inverse_kinematics(m, b, pose(vec(p) - h * xdot));
  const auto la = mechanism::link_states(a), lb = mechanism::link_states(b);
  std::array<Vector3d, 9> v{};
  for (int i = 1; i <= 8; ++i) {
    v[i].head<2>() = (la[i].com - lb[i].com) / (2 * h);
    v[i](2) = std::remainder(la[i].angle - lb[i].angle, 2 * std::numbers::pi) / (2 * h);
  }
  return v;
}

TEST_F(Fixture, LinkJacobiansAreTheLinkMotion) {
  for (auto [pm, cm] : sets) {
    for (const Pose& p : test_poses()) {
      for (int k = 0; k < 3; ++k) {
        Vector3d xdot = Vector3d::Zero();
        xdot(k) = 1;
        const auto v = link_rates(pm->mech, p, xdot);
        ASSERT_EQ(evaluate(*cm, d, p), Reason::Reachable);
        for (int i = 1; i <= 8; ++i) {
          const Vector3d c = d.passive.Cx[i].col(k);
          EXPECT_LT((c - v[i]).norm(), 1e-7 * (1 + v[i].norm())) << "link " << i << " col " << k;
          if (k < 2 && i <= 5) {
            const Vector3d c2 = d.no_passive.Cx[i].col(k);
            const Vector3d v2 = v[i];
            EXPECT_LT((c2 - v2).norm(), 1e-7 * (1 + v2.norm())) << "2-DOF link " << i;
          }
        }
        ASSERT_EQ(evaluate(*pm, d, p), Reason::Reachable);
        for (int i = 1; i <= 8; ++i) {
          const Vector3d c = d.passive.Cx[i].col(k);
          if (k < 2 || i <= 5) {
            EXPECT_LT((c - v[i]).norm(), 1e-7 * (1 + v[i].norm())) << "link " << i << " col " << k;
          } else {
            EXPECT_EQ(c.norm(), 0) << "paper: links 6-8 ignore theta rate";
          }
        }
      }
    }
  }
}

double kinetic_energy(const mechanism::Model& m, const std::array<Vector3d, 9>& v, int links) {
  double T = 0;
  for (int i = 1; i <= links; ++i)
    T += 0.5 * m.mass[i] * v[i].head<2>().squaredNorm() + 0.5 * m.Iz[i] * v[i](2) * v[i](2);
  return T;
}

TEST_F(Fixture, KineticEnergyOfTheLinks) {
  for (auto [pm, cm] : sets) {
    const auto& m = pm->mech;
    const std::vector<Vector3d> rates = {{0.3, -0.7, 2.0}, {-1.1, 0.2, -0.4}, {0, 0, 1}};
    for (const Pose& p : test_poses()) {
      for (const Vector3d& xd : rates) {
        const double T = kinetic_energy(m, link_rates(m, p, xd), 8);
        evaluate(*cm, d, p);
        EXPECT_NEAR(0.5 * xd.dot(d.passive.Mx * xd), T, 1e-8 * T);

        const Vector3d xd0(xd(0), xd(1), 0);
        const double T0 = kinetic_energy(m, link_rates(m, p, xd0), 8);
        evaluate(*pm, d, p);
        if (T0 > 0) {
          EXPECT_NEAR(0.5 * xd0.dot(d.passive.Mx * xd0), T0, 1e-8 * T0);
        }
        const double T2 = kinetic_energy(m, link_rates(m, p, xd0), 5);
        const Eigen::Vector2d x2 = xd0.head<2>();
        if (T2 > 0) {
          EXPECT_NEAR(0.5 * x2.dot(d.no_passive.Mx * x2), T2, 1e-8 * T2);
        }
      }
    }
  }
}

template <class M>
void expect_spd(const M& a, const char* what) {
  EXPECT_LT((a - a.transpose()).norm(), 1e-14 * a.norm()) << what;
  Eigen::SelfAdjointEigenSolver<M> es(a);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0) << what;
}

TEST_F(Fixture, StiffnessAndInertiaAreSymmetricPositiveDefinite) {
  for (auto [pm, cm] : sets) {
    for (const Model* model : {pm, cm})
      for (const Pose& p : test_poses()) {
        ASSERT_EQ(evaluate(*model, d, p), Reason::Reachable);
        expect_spd(d.passive.stiffness, "K_x");
        expect_spd(d.passive.Mx, "M_x");
        expect_spd(d.no_passive.stiffness, "K_x 2-DOF");
        expect_spd(d.no_passive.Mx, "M_x 2-DOF");
        EXPECT_LT((d.passive.stiffness * d.passive.compliance - Matrix3d::Identity()).norm(),
                  1e-10);
        // The structure J' K_q^-1 J'^T itself is symmetric before any symmetrisation.
        const Matrix3d raw = d.passive.Jprime * d.passive.kq.cwiseInverse().asDiagonal() *
                             d.passive.Jprime.transpose();
        EXPECT_LT(rel(raw, d.passive.compliance), 1e-14);
      }
  }
}

// Actuator deflections dq = K_q^-1 J'^T F (virtual work), pushed through the printed closure,
// move B by C F.
TEST_F(Fixture, DeflectionIsTheKinematicResponseOfTheSprings) {
  for (auto [pm, cm] : sets) {
    const auto& m = pm->mech;
    const Vector3d F(0.4, 1.0, -0.3);
    for (const Pose& p : test_poses()) {
      ASSERT_EQ(evaluate(*pm, d, p), Reason::Reachable);
      const Vec7 q = qext(m, d.mech);
      const Vec7 dq = d.passive.kq.cwiseInverse().asDiagonal() * d.passive.Jprime.transpose() * F;
      const double eps = 1e-3 / dq.cwiseAbs().maxCoeff() * 1e-3;
      const Vector3d dx =
          (forward(m, q + eps * dq, vec(p)) - forward(m, q - eps * dq, vec(p))) / (2 * eps);
      EXPECT_LT(rel(dx, deflection(d.passive, F)), 1e-6);
      const Vector3d Fy(0, 1, 0);
      EXPECT_LT(rel(d.passive.deflection, deflection(d.passive, Fy)), 1e-15);  // default load
    }
  }
}

TEST_F(Fixture, ThetaHeldStiffnessIsTheTwoDofStiffness) {
  for (auto [pm, cm] : sets) {
    for (const Pose& p : test_poses()) {
      if (p.theta != 0) continue;
      ASSERT_EQ(evaluate(*pm, d, p), Reason::Reachable);
      // Holding theta, q3 cannot move, so k7 adds nothing to the translational stiffness.
      EXPECT_LT(rel(d.passive.stiffness.topLeftCorner<2, 2>(), d.no_passive.stiffness), 1e-10);
    }
  }
}

TEST(Limits, StiffPassiveChainGivesTheTwoDofCompliance) {
  const Pose p{0.12, 0.6, 0};
  double previous = 0;
  for (double s : {1e2, 1e4, 1e6}) {
    Params q = mechanism::table1();
    for (int i : {6, 7, 8}) {
      q.link[i].area *= s;
      q.link[i].inertia *= s;
    }
    const Model m(q);
    Data d;
    ASSERT_EQ(evaluate(m, d, p), Reason::Reachable);
    const double err = rel(d.passive.compliance.topLeftCorner<2, 2>(), d.no_passive.compliance);
    if (previous > 0) {
      EXPECT_NEAR(err / previous, 1e-2, 1e-4);  // error ~ 1/k7
    }
    previous = err;
  }
  EXPECT_LT(previous, 1e-6);
}

Matrix3d S3() { return Eigen::Vector3d(-1, 1, -1).asDiagonal(); }

TEST_F(Fixture, MirrorSymmetry) {
  Data e;
  const Eigen::Matrix2d S2 = Eigen::Vector2d(-1, 1).asDiagonal();
  for (const Model* model : {&paper, &consistent})
    for (const Pose& p : test_poses()) {
      ASSERT_EQ(evaluate(*model, d, p), Reason::Reachable);
      ASSERT_EQ(evaluate(*model, e, {-p.x, p.y, -p.theta}), Reason::Reachable);
      EXPECT_NEAR(d.k7, e.k7, 1e-10 * d.k7);
      EXPECT_LT(rel(S3() * d.passive.compliance * S3(), e.passive.compliance), 1e-12);
      EXPECT_LT(rel(S3() * d.passive.Mx * S3(), e.passive.Mx), 1e-12);
      EXPECT_LT(rel(S2 * d.no_passive.compliance * S2, e.no_passive.compliance), 1e-12);
      EXPECT_LT(rel(S2 * d.no_passive.Mx * S2, e.no_passive.Mx), 1e-12);
      EXPECT_LT(rel(d.passive.frequencies_hz, e.passive.frequencies_hz), 1e-12);
      EXPECT_LT(rel(d.no_passive.frequencies_hz, e.no_passive.frequencies_hz), 1e-12);
      // Under F_y the mirrored pose deflects the same in y, opposite in x and theta.
      EXPECT_LT(rel(S3() * d.passive.deflection, e.passive.deflection), 1e-12);
    }
}

TEST_F(Fixture, ModesSolveTheGeneralizedEigenproblem) {
  for (auto [pm, cm] : sets) {
    for (const Model* model : {pm, cm})
      for (const Pose& p : test_poses()) {
        ASSERT_EQ(evaluate(*model, d, p), Reason::Reachable);
        const auto& r = d.passive;
        for (int i = 0; i < 3; ++i) {
          const double w = 2 * std::numbers::pi * r.frequencies_hz(i);
          const Vector3d phi = r.modes.col(i);
          EXPECT_LT((r.stiffness * phi - w * w * r.Mx * phi).norm(),
                    1e-9 * (r.stiffness * phi).norm());
          if (i > 0) {
            EXPECT_LE(r.frequencies_hz(i - 1), r.frequencies_hz(i));
          }
        }
        EXPECT_LT((r.modes.transpose() * r.Mx * r.modes - Matrix3d::Identity()).norm(), 1e-10);
      }
  }
}

// At x_B = 0 the pose is symmetric: the y motion decouples, its frequency is sqrt(K_yy/M_yy).
TEST_F(Fixture, SymmetricPoseHasAnUncoupledVerticalMode) {
  for (const Model* model : {&paper, &consistent}) {
    ASSERT_EQ(evaluate(*model, d, {0, 0.55, 0}), Reason::Reachable);
    const double fy3 =
        std::sqrt(d.passive.stiffness(1, 1) / d.passive.Mx(1, 1)) / (2 * std::numbers::pi);
    const double fy2 =
        std::sqrt(d.no_passive.stiffness(1, 1) / d.no_passive.Mx(1, 1)) / (2 * std::numbers::pi);
    EXPECT_NEAR((d.passive.frequencies_hz.array() - fy3).abs().minCoeff(), 0, 1e-9 * fy3);
    EXPECT_NEAR((d.no_passive.frequencies_hz.array() - fy2).abs().minCoeff(), 0, 1e-9 * fy2);
    EXPECT_NEAR(d.passive.deflection(0), 0, 1e-12 * d.passive.deflection(1));
    EXPECT_NEAR(d.passive.deflection(2), 0, 1e-12 * d.passive.deflection(1));
  }
}

TEST_F(Fixture, ReadingsDifferOnlyInTheRotationRate) {
  Data e;
  for (const Pose& p : test_poses()) {
    evaluate(paper, d, p);
    evaluate(consistent, e, p);
    EXPECT_LT(rel(d.passive.Mx.topLeftCorner<2, 2>(), e.passive.Mx.topLeftCorner<2, 2>()), 1e-14);
    EXPECT_EQ(d.passive.compliance, e.passive.compliance);
  }
}

template <class R>
void expect_identical(const R& a, const R& b) {
  EXPECT_EQ(a.Jx, b.Jx);
  EXPECT_EQ(a.Jqext, b.Jqext);
  EXPECT_EQ(a.Jprime, b.Jprime);
  EXPECT_EQ(a.kq, b.kq);
  EXPECT_EQ(a.compliance, b.compliance);
  EXPECT_EQ(a.stiffness, b.stiffness);
  EXPECT_EQ(a.J, b.J);
  for (int i = 1; i <= 8; ++i) EXPECT_EQ(a.Cx[i], b.Cx[i]) << "link " << i;
  EXPECT_EQ(a.Mx, b.Mx);
  EXPECT_EQ(a.deflection, b.deflection);
  EXPECT_EQ(a.frequencies_hz, b.frequencies_hz);
  EXPECT_EQ(a.modes, b.modes);
}

// The shared two-variant evaluation equals each variant evaluated alone, to the bit.
TEST_F(Fixture, BothVariantsAtOnceEqualEachAlone) {
  int poses = 0;
  for (auto [pm, cm] : sets) {
    for (const Model* model : {pm, cm}) {
      for (double th : {0.0, 0.05}) {
        for (double x = -0.3; x <= 0.3; x += 0.02) {
          for (double y = 0.3; y <= 0.8; y += 0.02) {
            mechanism::Data md;
            if (mechanism::workspace_check(model->mech, md, {x, y, th}) != Reason::Reachable)
              continue;
            Data both, passive, no_passive;
            both.mech = md;
            evaluate(*model, both);
            evaluate(*model, passive, md, Variant::Passive);
            evaluate(*model, no_passive, md, Variant::NoPassive);
            expect_identical(both.passive, passive.passive);
            expect_identical(both.no_passive, no_passive.no_passive);
            EXPECT_EQ(both.k7, passive.k7);
            ++poses;
          }
        }
      }
    }
  }
  EXPECT_GT(poses, 1000);
}

TEST_F(Fixture, UnreachablePoseLeavesResultsAlone) {
  ASSERT_EQ(evaluate(paper, d, {0, 0.55, 0}), Reason::Reachable);
  const Matrix3d C = d.passive.compliance;
  EXPECT_EQ(evaluate(paper, d, {0, 0.9, 0}), Reason::RightLimbOpen);
  EXPECT_EQ(d.mech.reason, Reason::RightLimbOpen);
  EXPECT_EQ(d.passive.compliance, C);
}

}  // namespace
}  // namespace stiffmap::lumped
