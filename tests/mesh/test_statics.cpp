#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cstdio>

#include "common.hpp"

namespace stiffmap::mesh {
namespace {

using test::compliance_error;

struct Identity : ::testing::TestWithParam<int> {};

// MODEL.md "What must agree exactly": rigid cursor and platform, Euler-Bernoulli elements.
TEST_P(Identity, FeComplianceAtBEqualsLumpedInverseStiffness) {
  const mechanism::Params p = mechanism::table1();
  Options o;
  o.elements_per_link = GetParam();
  const Model model(p, o);
  const auto poses = test::spread_poses(model.mech);
  ASSERT_GE(poses.size(), 10u);
  test::Case data;
  double worst_passive = 0, worst_no = 0;
  for (const mechanism::Pose& pose : poses) {
    ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
    const Result& rp = data.result(Variant::Passive);
    const Result& rn = data.result(Variant::NoPassive);
    ASSERT_TRUE(rp.status.ok()) << rp.status.message;
    ASSERT_TRUE(rn.status.ok()) << rn.status.message;
    const double ep = compliance_error(rp.compliance, data.lumped.passive.compliance);
    const double en =
        compliance_error(rn.compliance.topLeftCorner<2, 2>(), data.lumped.no_passive.compliance);
    EXPECT_LE(ep, 1e-12) << pose.x << " " << pose.y;
    EXPECT_LE(en, 1e-12) << pose.x << " " << pose.y;
    worst_passive = std::max(worst_passive, ep);
    worst_no = std::max(worst_no, en);
    // Without the chain nothing moves r_z, and the deflection is the compliance times the load.
    EXPECT_EQ(rn.compliance.row(2).norm() + rn.compliance.col(2).norm(), 0.0);
    EXPECT_LE((rp.deflection - rp.compliance * model.load).norm(), 1e-15 * rp.compliance.norm());
  }
  std::printf("[identity] %d el/link, %zu poses: max rel. error passive %.2e, no passive %.2e\n",
              GetParam(), poses.size(), worst_passive, worst_no);
}

INSTANTIATE_TEST_SUITE_P(ElementsPerLink, Identity, ::testing::Values(1, 2, 8, 64));

TEST(Statics, ElementLengthControlsTheCountAndKeepsTheIdentity) {
  const mechanism::Params p = mechanism::table1();
  Options o;
  o.element_length = 0.05;
  const Model model(p, o);
  EXPECT_EQ(model.elements_for(0.35), 7);
  EXPECT_EQ(model.elements_for(0.422), 9);
  EXPECT_EQ(model.elements_for(0.01), 1);
  test::Case data;
  ASSERT_EQ(test::evaluate(model, data, {0.05, 0.55, 0}), mechanism::Reason::Reachable);
  const Mesh& m = data.mesh(Variant::Passive);
  EXPECT_EQ(m.counts()[static_cast<int>(Member::Link1)], 7);
  EXPECT_EQ(m.counts()[static_cast<int>(Member::Link2)], 9);
  EXPECT_EQ(m.counts()[static_cast<int>(Member::Coupler7)], 2);
  EXPECT_LE(
      compliance_error(data.result(Variant::Passive).compliance, data.lumped.passive.compliance),
      1e-9);
}

// Finite actuator stiffness: a torsional spring at O1, O2 in series with 3 E I / L of links 1, 3,
// exactly as mechanism::Model::k folds it into k1, k2.
TEST(Statics, ActuatorSpringInSeriesWithTheLinkBending) {
  const Model locked(mechanism::table1());
  test::Case dl;
  for (double k : {150.0, 1500.0}) {  // N m/rad, against 3 E I_A1 / L1 = 8.7 kN m/rad
    for (int n : {1, 2, 8}) {
      mechanism::Params p = mechanism::table1();
      p.actuator_stiffness = k;
      Options o;
      o.elements_per_link = n;
      const Model model(p, o);
      test::Case data;
      double worst = 0;
      for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
        ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
        ASSERT_EQ(test::evaluate(locked, dl, pose), mechanism::Reason::Reachable);
        const double ep = compliance_error(data.result(Variant::Passive).compliance,
                                           data.lumped.passive.compliance);
        const double en =
            compliance_error(data.result(Variant::NoPassive).compliance.topLeftCorner<2, 2>(),
                             data.lumped.no_passive.compliance);
        // 150 N m/rad makes K_r ~60x worse conditioned than locked actuators: 4.2e-9 at 8 el/link
        // before the natural-form refinement of the static solve (docs/fem.md), 1.1e-14 after.
        const double tol = 1e-12;
        EXPECT_LE(ep, tol) << k << " " << n << " " << pose.x << " " << pose.y;
        EXPECT_LE(en, tol) << k << " " << n << " " << pose.x << " " << pose.y;
        worst = std::max({worst, ep, en});
        // The spring is soft enough to matter: the compliance grows by far more than round-off.
        EXPECT_GT(data.result(Variant::NoPassive).compliance(1, 1),
                  1.2 * dl.result(Variant::NoPassive).compliance(1, 1));
      }
      std::printf("[actuator] k = %g N m/rad, %d el/link: max rel. error %.2e\n", k, n, worst);
    }
  }
}

// The mirror x -> -x maps the pose (x, y, 0) to (-x, y, 0), swapping the limbs; the compliance
// transforms by S = diag(-1, 1, -1) and the frequencies are unchanged.
TEST(Statics, MirrorSymmetry) {
  const Model model(mechanism::table1());
  test::Case a, b;
  const Eigen::Vector3d s(-1, 1, -1);
  for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
    ASSERT_EQ(test::evaluate(model, a, pose), mechanism::Reason::Reachable);
    ASSERT_EQ(test::evaluate(model, b, {-pose.x, pose.y, 0}), mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const Result& ra = a.result(v);
      const Result& rb = b.result(v);
      const Eigen::Matrix3d mirrored = s.asDiagonal() * rb.compliance * s.asDiagonal();
      const int n = v == Variant::Passive ? 3 : 2;
      EXPECT_LE(compliance_error(mirrored.topLeftCorner(n, n), ra.compliance.topLeftCorner(n, n)),
                1e-9);
      ASSERT_EQ(ra.frequencies_hz.size(), rb.frequencies_hz.size());
      for (std::size_t i = 0; i < ra.frequencies_hz.size(); ++i)
        EXPECT_NEAR(ra.frequencies_hz[i], rb.frequencies_hz[i], 1e-8 * ra.frequencies_hz[i]);
    }
  }
}

// The beam cursor, with link 6's section, governs the platform's rotation: C_tt grows
// (MODEL.md: 7-14x), while the translational compliance without rotation barely changes.
TEST(Statics, BeamCursorSoftensTheRotation) {
  Options o;
  o.cursor = MemberModel::Beam;
  const Model beam(mechanism::table1(), o);
  const Model rigid(mechanism::table1());
  test::Case db, dr;
  for (const mechanism::Pose& pose : test::spread_poses(rigid.mech)) {
    ASSERT_EQ(test::evaluate(beam, db, pose), mechanism::Reason::Reachable);
    ASSERT_EQ(test::evaluate(rigid, dr, pose), mechanism::Reason::Reachable);
    ASSERT_TRUE(db.result(Variant::Passive).status.ok());
    const double ratio =
        db.result(Variant::Passive).compliance(2, 2) / dr.result(Variant::Passive).compliance(2, 2);
    EXPECT_GT(ratio, 2.0) << pose.x << " " << pose.y;
    EXPECT_LT(ratio, 50.0) << pose.x << " " << pose.y;
  }
}

// Lumped compliance J' diag(1/k) J'^T with the springs k (the lumped kq, changed by the caller).
template <class R>
typename R::MatN compliance_with(const R& r, const Eigen::Matrix<double, R::actuators, 1>& k) {
  return r.Jprime * k.cwiseInverse().asDiagonal() * r.Jprime.transpose();
}

// Timoshenko elements add shear flexibility where members carry shear, and only there: links 1
// and 3 (tip shear V = P: 1/k1 gains 1 / (kappa G A1 L1) in q1's units) and the coupler under the
// central moment (V = M / (2 L6) along its whole length 2 L6: 1/k7 gains 1 / (2 L6 kappa G A6));
// two-force links carry none. The FE compliance must equal the lumped one with those springs.
TEST(Statics, TimoshenkoShearMatchesTheShearCorrectedLumpedSprings) {
  const mechanism::Params p = mechanism::table1();
  Options o;
  o.element = fem::BeamTheory::Timoshenko;
  const Model model(p, o);
  const double G = p.E / (2 * (1 + p.poisson)), kap = p.shear_coefficient;
  test::Case data;
  double worst = 0, growth = 0;
  for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
    ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
    const auto& lp = data.lumped.passive;
    const auto& ln = data.lumped.no_passive;
    Eigen::Matrix<double, 7, 1> kp = lp.kq;
    kp(0) = 1 / (1 / kp(0) + 1 / (kap * G * p.link[1].area * p.link[1].length));
    kp(1) = 1 / (1 / kp(1) + 1 / (kap * G * p.link[3].area * p.link[3].length));
    kp(6) = 1 / (1 / kp(6) + 1 / (2 * p.link[6].length * kap * G * p.link[6].area));
    const Eigen::Matrix<double, 6, 1> kn = kp.head<6>();
    const double ep =
        compliance_error(data.result(Variant::Passive).compliance, compliance_with(lp, kp));
    const double en = compliance_error(
        data.result(Variant::NoPassive).compliance.topLeftCorner<2, 2>(), compliance_with(ln, kn));
    EXPECT_LE(ep, 1e-9) << pose.x << " " << pose.y;
    EXPECT_LE(en, 1e-9) << pose.x << " " << pose.y;
    worst = std::max({worst, ep, en});
    growth = std::max(growth, data.result(Variant::Passive).compliance(2, 2) / lp.compliance(2, 2));
  }
  std::printf(
      "[timoshenko] max rel. error vs shear-corrected lumped %.2e; C_tt up to %.1f %% above EB\n",
      worst, 100 * (growth - 1));
  EXPECT_GT(growth, 1.01);  // the stubby coupler (L6 / r = 12) makes the shear visible
}

// A beam platform (link 5's section, m5 spread along it): each half is a cantilever from B loaded
// at its tip by the two-force link 2 (or 4), so link 2's axial spring gains, in series, the
// platform's tip compliance along u2: (u2.e)^2 L5 / (E A5) + (u2.n)^2 L5^3 / (3 E I5).
TEST(Statics, BeamPlatformMatchesTheLumpedModelWithTheCantileverInSeries) {
  const mechanism::Params p = mechanism::table1();
  Options o;
  o.platform = MemberModel::Beam;
  const Model model(p, o);
  const double L5 = p.link[5].length, EA = p.E * p.link[5].area, EI = p.E * p.link[5].inertia;
  test::Case data;
  double worst = 0, df = 0;
  test::Case rigid;
  const Model rigid_model(p);
  for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
    ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
    ASSERT_EQ(test::evaluate(rigid_model, rigid, pose), mechanism::Reason::Reachable);
    const mechanism::Joints& j = data.mech.joints;
    const Eigen::Vector2d e(std::cos(pose.theta), std::sin(pose.theta)), n(-e.y(), e.x());
    const auto tip = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      const Eigen::Vector2d u = (b - a).normalized();
      return std::pow(u.dot(e), 2) * L5 / EA + std::pow(u.dot(n), 2) * L5 * L5 * L5 / (3 * EI);
    };
    const auto& lp = data.lumped.passive;
    Eigen::Matrix<double, 7, 1> kp = lp.kq;
    kp(4) = 1 / (1 / kp(4) + tip(j.A1, j.B1));
    kp(5) = 1 / (1 / kp(5) + tip(j.A2, j.B2));
    const Eigen::Matrix<double, 6, 1> kn = kp.head<6>();
    const double ep =
        compliance_error(data.result(Variant::Passive).compliance, compliance_with(lp, kp));
    const double en =
        compliance_error(data.result(Variant::NoPassive).compliance.topLeftCorner<2, 2>(),
                         compliance_with(data.lumped.no_passive, kn));
    EXPECT_LE(ep, 1e-9) << pose.x << " " << pose.y;
    EXPECT_LE(en, 1e-9) << pose.x << " " << pose.y;
    worst = std::max({worst, ep, en});
    df = std::max(df, 1 - data.result(Variant::Passive).frequencies_hz[0] /
                              rigid.result(Variant::Passive).frequencies_hz[0]);
  }
  std::printf(
      "[beam platform] max rel. error vs lumped with cantilevers in series %.2e; f1 down by "
      "up to %.1f %%\n",
      worst, 100 * df);
}

// An actuator spring of 1e-12 N m/rad leaves the limbs free to swing: K_r is singular to
// working precision. The result says so (fem's Mechanism status naming the motion), no throw,
// no NaN in the result.
TEST(Statics, SingularSystemIsReportedNotThrown) {
  mechanism::Params p = mechanism::table1();
  p.actuator_stiffness = 1e-12;
  const Model model(p);
  test::Case data;
  ASSERT_EQ(test::evaluate(model, data, {0, 0.55, 0}), mechanism::Reason::Reachable);
  for (Variant v : {Variant::Passive, Variant::NoPassive}) {
    const Result& r = data.result(v);
    EXPECT_EQ(r.status.code, fem::StatusCode::Mechanism);
    EXPECT_FALSE(r.status.message.empty());
    EXPECT_TRUE(r.compliance.allFinite());
    EXPECT_TRUE(r.frequencies_hz.empty());
  }
  std::printf("[singular] %s\n", data.result(Variant::NoPassive).status.message.c_str());
}

TEST(Statics, UnreachablePoseIsReportedWithItsReason) {
  const Model model(mechanism::table1());
  test::Case data;
  EXPECT_EQ(test::evaluate(model, data, {0.0, 1.5, 0}), mechanism::Reason::RightLimbOpen);
}

}  // namespace
}  // namespace stiffmap::mesh
