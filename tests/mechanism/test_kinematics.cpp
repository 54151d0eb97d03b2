#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>
#include <vector>

#include "mechanism/kinematics.hpp"

namespace stiffmap::mechanism {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<Pose> reachable_poses(const Model& m) {
  std::vector<Pose> out;
  Data d;
  for (double x = -0.3; x <= 0.3; x += 0.025)
    for (double y = 0.40; y <= 0.75; y += 0.025)
      for (double th : {0.0, 0.05, -0.08})
        if (workspace_check(m, d, {x, y, th}) == Reason::Reachable) out.push_back({x, y, th});
  return out;
}

TEST(Kinematics, ClosureResidualsVanishAtTheSolution) {
  const Model m(table1());
  const auto poses = reachable_poses(m);
  ASSERT_GT(poses.size(), 100u);
  Data d;
  for (const Pose& p : poses) {
    ASSERT_EQ(inverse_kinematics(m, d, p), Reason::Reachable);
    const Eigen::Vector3d r = closure_residuals(m, d);
    EXPECT_LE(std::abs(r(0)), 1e-12) << p.x << " " << p.y << " " << p.theta;
    EXPECT_LE(std::abs(r(1)), 1e-12);
    EXPECT_LE(std::abs(r(2)), 1e-12);
    // Eq. 10 holds by construction (q3 = theta); the joints are where the paper puts them.
    EXPECT_NEAR((d.joints.A1 - d.joints.O1).norm(), m.L1, 1e-14);
    EXPECT_NEAR((d.joints.A2 - d.joints.O2).norm(), m.L3, 1e-14);
    EXPECT_NEAR((d.joints.C7 - d.joints.P7).norm(), m.L7, 1e-14);
    EXPECT_NEAR((d.joints.C8 - d.joints.P8).norm(), m.L8, 1e-14);
    EXPECT_NEAR((d.joints.C8 - d.joints.C7).y(), 0, 1e-14);  // the coupler translates
    EXPECT_NEAR(((d.joints.C7 + d.joints.C8) / 2 - d.joints.C6).norm(), 0, 1e-14);
    EXPECT_NEAR((d.joints.C6 - d.joints.B).norm(), d.cursor_length, 1e-14);
    // The cursor runs from B towards the base along -n(theta).
    const Vec2 n(-std::sin(p.theta), std::cos(p.theta));
    EXPECT_GT((d.joints.B - d.joints.C6).dot(n), 0);
    EXPECT_GE(d.q1, 0);
    EXPECT_LE(d.q1, kPi / 2);
    EXPECT_GE(d.q2, 0);
    EXPECT_LE(d.q2, kPi / 2);
    // Elbows out: A1 right of O1 B1, A2 left of O2 B2 (outward of the parallelogram).
    EXPECT_GT(d.joints.A1.x(), m.L0);
    EXPECT_LT(d.joints.A2.x(), -m.L0);
  }
}

TEST(Kinematics, Eq1And2AsPrintedHoldAtThetaZero) {
  const Model m(table1());
  Data d;
  ASSERT_EQ(workspace_check(m, d, {0.07, 0.6, 0}), Reason::Reachable);
  const double xB = 0.07, yB = 0.6;
  const double f1 = std::pow(-m.L1 * std::cos(d.q1) - m.L0 + xB + m.L5, 2) +
                    std::pow(-m.L1 * std::sin(d.q1) + yB, 2) - m.L2 * m.L2;
  const double f2 = std::pow(m.L3 * std::cos(d.q2) + m.L0 + xB - m.L5, 2) +
                    std::pow(-m.L3 * std::sin(d.q2) + yB, 2) - m.L4 * m.L4;
  EXPECT_LE(std::abs(f1), 1e-12);
  EXPECT_LE(std::abs(f2), 1e-12);
  EXPECT_NEAR(std::cos(d.phi), xB / m.L7, 1e-14);
  EXPECT_NEAR(d.cursor_length, yB - m.yP - m.L7 * std::sin(d.phi), 1e-14);
}

TEST(Kinematics, MirrorSwapsTheLimbs) {
  const Model m(table1());
  Data a, b;
  for (const Pose& p : reachable_poses(m)) {
    ASSERT_EQ(workspace_check(m, b, {-p.x, p.y, -p.theta}), Reason::Reachable);
    workspace_check(m, a, p);
    EXPECT_NEAR(a.q1, b.q2, 1e-12);
    EXPECT_NEAR(a.q2, b.q1, 1e-12);
    EXPECT_NEAR(a.phi, kPi - b.phi, 1e-12);
    EXPECT_NEAR(a.cursor_length, b.cursor_length, 1e-12);
    EXPECT_NEAR(a.joints.A1.x(), -b.joints.A2.x(), 1e-12);
    EXPECT_NEAR(a.joints.A1.y(), b.joints.A2.y(), 1e-12);
    EXPECT_NEAR(a.sin_distal, b.sin_distal, 1e-12);
  }
}

// A right limb stretched at angle q: B1 at (almost) full reach.
Pose stretched_right(const Model& m, double q, double reach) {
  const Vec2 B1 = m.O1 + reach * (m.L1 + m.L2) * Vec2(std::cos(q), std::sin(q));
  return {B1.x() - m.L5, B1.y(), 0};
}

TEST(Workspace, EveryReasonIsProduced) {
  const Params def = table1();
  const Model m(def);
  Data d;
  std::set<Reason> seen;
  auto expect = [&](const Model& model, Pose p, Reason r) {
    EXPECT_EQ(workspace_check(model, d, p), r)
        << "(" << p.x << ", " << p.y << "): got " << to_string(d.reason);
    EXPECT_EQ(d.reason, r);
    seen.insert(r);
  };
  expect(m, {0, 0.55, 0}, Reason::Reachable);
  expect(m, {0, 0.80, 0}, Reason::RightLimbOpen);  // beyond L1 + L2 of both: right tested first
  expect(m, {0.0375, 0.77, 0}, Reason::LeftLimbOpen);
  expect(m, {0.05, 0.275, 0}, Reason::BranchOutside);
  expect(m, {0, 0.40, 0}, Reason::CursorTooShort);  // L_c = 0.40 - L7 < 0.02

  Params longc = def;
  longc.cursor_max = 3;
  longc.cursor_min = 1e-4;
  const Model ml(longc);
  expect(ml, {-m.L7 * 1.0001, 0.468, 0}, Reason::CrankOutOfReach);
  expect(ml, {-m.L7 * std::cos(0.005), 0.468, 0}, Reason::SingularCrank);
  expect(m, {0.3725, 0.5, 0}, Reason::CursorTooLong);  // sin(phi) small: L_c near y_B

  Params longleft = longc;
  longleft.link[3].length = longleft.link[4].length = 0.6;
  const Model mll(longleft);
  expect(mll, stretched_right(mll, 1.12, 1 - 1e-6), Reason::SingularLimb);
  expect(mll, stretched_right(mll, 1.12, 1 - 1e-2), Reason::Reachable);

  // Links 2 and 4 both vertical at the symmetric pose when L5 = L0 + L1 cos(q).
  Params wide = def;
  const double q = 1.0;
  wide.link[5].length = def.L0 + def.link[1].length * std::cos(q);
  const Model mw(wide);
  const double y = mw.L1 * std::sin(q) + mw.L2;
  expect(mw, {0, y, 0}, Reason::SingularDistal);
  EXPECT_LT(d.sin_distal, 1e-7);
  expect(mw, {0, y - 0.03, 0}, Reason::Reachable);

  EXPECT_EQ(seen.size(), static_cast<size_t>(kReasonCount));
}

TEST(Workspace, ReasonsHaveDistinctKeysAndSentences) {
  std::set<std::string_view> keys, sentences;
  for (int i = 0; i < kReasonCount; ++i) {
    keys.insert(to_key(static_cast<Reason>(i)));
    sentences.insert(to_string(static_cast<Reason>(i)));
  }
  EXPECT_EQ(keys.size(), static_cast<size_t>(kReasonCount));
  EXPECT_EQ(sentences.size(), static_cast<size_t>(kReasonCount));
}

TEST(Workspace, SingularBandGrowsWithTheTolerance) {
  Params p = table1();
  p.link[3].length = p.link[4].length = 0.6;
  p.cursor_max = 3;
  Data d;
  const Model tight(p);
  p.singular_sin_min = 0.3;
  const Model loose(p);
  const Pose pose = stretched_right(tight, 1.12, 1 - 1e-2);
  EXPECT_EQ(workspace_check(tight, d, pose), Reason::Reachable);
  EXPECT_GT(d.sin_right, tight.sin_min);
  EXPECT_LT(d.sin_right, 0.3);
  EXPECT_EQ(workspace_check(loose, d, pose), Reason::SingularLimb);
}

TEST(Model, RejectsBadParameters) {
  Params p = table1();
  p.link[8].length *= 1.1;
  EXPECT_THROW(Model{p}, std::invalid_argument);
  p = table1();
  p.link[2].area = 0;
  EXPECT_THROW(Model{p}, std::invalid_argument);
  p = table1();
  p.cursor_min = p.cursor_max;
  EXPECT_THROW(Model{p}, std::invalid_argument);
}

TEST(Model, ActuatorSpringInSeriesWithLinkBending) {
  Params p = table1();
  const double k1 = Model(p).k[0];
  p.actuator_stiffness = k1;  // equal springs in series: half as stiff
  const Model m(p);
  EXPECT_NEAR(m.k[0], k1 / 2, 1e-9 * k1);
  EXPECT_EQ(m.k[2], Model(table1()).k[2]);  // axial springs unaffected
}

TEST(Model, UniformBarInertia) {
  const Model m(table1());
  // Platform and coupler are 2 L5 and 2 L6 long (Table 1 gives half-lengths).
  EXPECT_NEAR(m.Iz[5], m.mass[5] * std::pow(2 * m.L5, 2) / 12, 1e-15);
  EXPECT_NEAR(m.Iz[6], m.mass[6] * std::pow(2 * m.L6, 2) / 12, 1e-15);
  EXPECT_NEAR(m.Iz[2], m.mass[2] * m.L2 * m.L2 / 12, 1e-15);
}

}  // namespace
}  // namespace stiffmap::mechanism
