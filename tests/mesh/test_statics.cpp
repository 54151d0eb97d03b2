#include <gtest/gtest.h>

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
  Data data;
  double worst_passive = 0, worst_no = 0;
  for (const mechanism::Pose& pose : poses) {
    ASSERT_EQ(evaluate(model, data, pose), mechanism::Reason::Reachable);
    const Result& rp = data.result(Variant::Passive);
    const Result& rn = data.result(Variant::NoPassive);
    ASSERT_TRUE(rp.status.ok()) << rp.status.message;
    ASSERT_TRUE(rn.status.ok()) << rn.status.message;
    const double ep = compliance_error(rp.compliance, data.lumped.passive.compliance);
    const double en =
        compliance_error(rn.compliance.topLeftCorner<2, 2>(), data.lumped.no_passive.compliance);
    EXPECT_LE(ep, 1e-9) << pose.x << " " << pose.y;
    EXPECT_LE(en, 1e-9) << pose.x << " " << pose.y;
    worst_passive = std::max(worst_passive, ep);
    worst_no = std::max(worst_no, en);
    // Without the chain nothing moves r_z, and the deflection is the compliance times the load.
    EXPECT_EQ(rn.compliance.row(2).norm() + rn.compliance.col(2).norm(), 0.0);
    EXPECT_LE((rp.deflection - rp.compliance * model.load).norm(), 1e-15 * rp.compliance.norm());
  }
  std::printf("[identity] %d el/link, %zu poses: max rel. error passive %.2e, no passive %.2e\n",
              GetParam(), poses.size(), worst_passive, worst_no);
}

INSTANTIATE_TEST_SUITE_P(ElementsPerLink, Identity, ::testing::Values(1, 2, 8));

TEST(Statics, ElementLengthControlsTheCountAndKeepsTheIdentity) {
  const mechanism::Params p = mechanism::table1();
  Options o;
  o.element_length = 0.05;
  const Model model(p, o);
  EXPECT_EQ(model.elements_for(0.35), 7);
  EXPECT_EQ(model.elements_for(0.422), 9);
  EXPECT_EQ(model.elements_for(0.01), 1);
  Data data;
  ASSERT_EQ(evaluate(model, data, {0.05, 0.55, 0}), mechanism::Reason::Reachable);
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
  Data dl;
  for (double k : {150.0, 1500.0}) {  // N m/rad, against 3 E I_A1 / L1 = 8.7 kN m/rad
    for (int n : {1, 2, 8}) {
      mechanism::Params p = mechanism::table1();
      p.actuator_stiffness = k;
      Options o;
      o.elements_per_link = n;
      const Model model(p, o);
      Data data;
      double worst = 0;
      for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
        ASSERT_EQ(evaluate(model, data, pose), mechanism::Reason::Reachable);
        ASSERT_EQ(evaluate(locked, dl, pose), mechanism::Reason::Reachable);
        const double ep = compliance_error(data.result(Variant::Passive).compliance,
                                           data.lumped.passive.compliance);
        const double en =
            compliance_error(data.result(Variant::NoPassive).compliance.topLeftCorner<2, 2>(),
                             data.lumped.no_passive.compliance);
        // Round-off grows with the stiffness ratio: 150 N m/rad makes K_r ~60x worse conditioned
        // than locked actuators (measured: 1.1e-10 at 1 el/link, 4.2e-9 at 8).
        const double tol = k < 1000 ? 1e-8 : 1e-9;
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
  Data a, b;
  const Eigen::Vector3d s(-1, 1, -1);
  for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
    ASSERT_EQ(evaluate(model, a, pose), mechanism::Reason::Reachable);
    ASSERT_EQ(evaluate(model, b, {-pose.x, pose.y, 0}), mechanism::Reason::Reachable);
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
  Data db, dr;
  for (const mechanism::Pose& pose : test::spread_poses(rigid.mech)) {
    ASSERT_EQ(evaluate(beam, db, pose), mechanism::Reason::Reachable);
    ASSERT_EQ(evaluate(rigid, dr, pose), mechanism::Reason::Reachable);
    ASSERT_TRUE(db.result(Variant::Passive).status.ok());
    const double ratio =
        db.result(Variant::Passive).compliance(2, 2) / dr.result(Variant::Passive).compliance(2, 2);
    EXPECT_GT(ratio, 2.0) << pose.x << " " << pose.y;
    EXPECT_LT(ratio, 50.0) << pose.x << " " << pose.y;
  }
}

TEST(Statics, UnreachablePoseIsReportedWithItsReason) {
  const Model model(mechanism::table1());
  Data data;
  EXPECT_EQ(evaluate(model, data, {0.0, 1.5, 0}), mechanism::Reason::RightLimbOpen);
}

}  // namespace
}  // namespace stiffmap::mesh
