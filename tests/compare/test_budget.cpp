// The error budget's ladder (compare/budget.hpp) against its exact checks: identical statics on
// the first three rungs, the Guyan stiffness equal to the lumped K_x, Guyan frequencies as
// Rayleigh-Ritz upper bounds of the FE's, the Guyan mass equal to the consistent M_x when the
// links are rigid, and a stiff cursor bringing fe_cursor back to fe.
#include <gtest/gtest.h>

#include <cmath>

#include "compare/budget.hpp"
#include "mechanism/table1.hpp"

namespace stiffmap::compare {
namespace {

using mechanism::Variant;

constexpr std::pair<double, double> kPoses[] = {{0, 550}, {-250, 650}, {200, 470}};

Settings table1_settings() {
  Settings s;
  s.mech = mechanism::table1();
  return s;
}

const RungResult& at(const BudgetRecord& b, Rung r, Variant v) {
  for (std::size_t k = 0; k < b.ladder.size(); ++k)
    if (b.ladder[k] == r) return b.rungs[k][static_cast<int>(v)];
  throw std::logic_error("rung not in the ladder");
}

double rel(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return (a - b).norm() / b.norm(); }

TEST(Budget, FirstThreeRungsShareTheStaticsAndGuyanStiffnessIsTheLumpedOne) {
  BudgetEvaluator ev(table1_settings());
  for (const auto& [x, y] : kPoses) {
    const BudgetRecord b = ev.record(x, y);
    ASSERT_EQ(b.reason, mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const auto& p = at(b, Rung::LumpedPaper, v);
      const auto& c = at(b, Rung::LumpedConsistent, v);
      const auto& g = at(b, Rung::Guyan, v);
      ASSERT_TRUE(p.computed && c.computed && g.computed);
      EXPECT_EQ(p.compliance, c.compliance) << "the inertia reading changes no statics";
      EXPECT_LT(rel(g.compliance, p.compliance), 1e-9) << x << ", " << y;
      EXPECT_LT((g.deflection - p.deflection).norm() / p.deflection.norm(), 1e-9);
    }
  }
}

TEST(Budget, GuyanFrequenciesBoundTheFeOnesFromAbove) {
  BudgetEvaluator ev(table1_settings());
  for (const auto& [x, y] : kPoses) {
    const BudgetRecord b = ev.record(x, y);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const auto& g = at(b, Rung::Guyan, v).all_frequencies_hz;
      const auto& fe = at(b, Rung::Fe, v).all_frequencies_hz;
      ASSERT_GE(fe.size(), g.size());
      for (std::size_t k = 0; k < g.size(); ++k)
        EXPECT_GE(g[k], fe[k] * (1 - 1e-12)) << x << ", " << y << " mode " << k + 1;
    }
  }
}

// With the links 1e6 times stiffer, the static deflection shapes are the rigid-link motions the
// actuator springs allow, so the Guyan mass is the consistent reading's M_x.
TEST(Budget, WithRigidLinksTheGuyanMassIsTheConsistentLumpedMass) {
  Settings s = table1_settings();
  s.mech.E *= 1e6;
  s.mech.actuator_stiffness = 5000;
  BudgetEvaluator ev(s);
  for (const auto& [x, y] : kPoses) {
    const BudgetRecord b = ev.record(x, y);
    const auto& g = at(b, Rung::Guyan, Variant::NoPassive);
    const auto& c = at(b, Rung::LumpedConsistent, Variant::NoPassive);
    ASSERT_TRUE(g.computed && c.computed);
    EXPECT_LT(rel(g.mass, c.mass), 1e-5) << x << ", " << y;
  }
}

// A cursor section 1e6 times stiffer takes fe_cursor back to fe, its difference shrinking as the
// cursor's compliance: to 1e-6 of the difference the Table 1 section makes. That section makes
// C_θθ about 10 times the rigid one, so 1e-5 relative remains, not issue 12's 1e-6.
TEST(Budget, AStiffCursorBringsFeCursorBackToFe) {
  Settings soft = table1_settings(), stiff = soft;
  stiff.mech.cursor.inertia *= 1e6;
  stiff.mech.cursor.area *= 1e6;
  BudgetEvaluator a(soft), b(stiff);
  for (const auto& [x, y] : kPoses) {
    const BudgetRecord ra = a.record(x, y), rb = b.record(x, y);
    const auto& fe = at(rb, Rung::Fe, Variant::Passive);
    const auto& fc_soft = at(ra, Rung::FeCursor, Variant::Passive);
    const auto& fc = at(rb, Rung::FeCursor, Variant::Passive);
    ASSERT_TRUE(fe.computed && fc.computed && fc_soft.computed);
    EXPECT_EQ(fe.compliance, at(ra, Rung::Fe, Variant::Passive).compliance)
        << "the rigid cursor does not see its section";
    const double ratio =
        (fc.compliance - fe.compliance).norm() / (fc_soft.compliance - fe.compliance).norm();
    EXPECT_GT(ratio, 0.5e-6) << x << ", " << y;
    EXPECT_LT(ratio, 2e-6) << x << ", " << y;
    // Frequencies follow the compliance: half its relative change, ~5e-6 here.
    for (std::size_t i = 0; i < fe.frequencies_hz.size(); ++i)
      if (std::isfinite(fe.frequencies_hz[i])) {
        EXPECT_NEAR(fc.frequencies_hz[i], fe.frequencies_hz[i], 2e-5 * fe.frequencies_hz[i])
            << x << ", " << y << " f" << i + 1;
      }
  }
}

// The budget's reason to exist: the beam cursor changes the passive variant's first frequency by
// far more than the other rungs (issue 12's table: 35.3 -> 30.8 Hz at (0, 550) mm).
TEST(Budget, TheBeamCursorIsTheLargestStepAtTheCentre) {
  BudgetEvaluator ev(table1_settings());
  const BudgetRecord b = ev.record(0, 550);
  const double fe = at(b, Rung::Fe, Variant::Passive).frequencies_hz[0];
  const double fc = at(b, Rung::FeCursor, Variant::Passive).frequencies_hz[0];
  const double paper = at(b, Rung::LumpedPaper, Variant::Passive).frequencies_hz[0];
  std::printf("f1 at (0, 550): paper %.3f, fe %.3f, fe_cursor %.3f Hz\n", paper, fe, fc);
  EXPECT_NEAR(paper, 35.18, 0.01);
  EXPECT_NEAR(fe, 35.28, 0.01);
  EXPECT_LT(fc, 0.95 * fe);
}

}  // namespace
}  // namespace stiffmap::compare
