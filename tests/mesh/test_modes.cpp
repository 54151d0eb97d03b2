#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>

#include "common.hpp"

namespace stiffmap::mesh {
namespace {

using test::compliance_error;

// Rigid-link velocity field of a pose rate: each node of a member of link i moves with that
// link's centre-of-mass velocity plus omega x (node - centre), and rotates at omega (lumped C_xi).
template <class R>
Eigen::MatrixXd rigid_link_field(const Mesh& mesh, const mechanism::Data& md, const R& lum) {
  const fem::Model& f = mesh.fem_model();
  Eigen::MatrixXd V = Eigen::MatrixXd::Zero(f.num_dofs(), R::dof);
  const auto set = [&](int node, int link) {
    const auto& C = lum.Cx[link];
    const Eigen::Vector2d r =
        Eigen::Vector2d(f.nodes()[node].x, f.nodes()[node].y) - md.link[link].com;
    V.row(3 * node + 0) = C.row(0) - r.y() * C.row(2);
    V.row(3 * node + 1) = C.row(1) + r.x() * C.row(2);
    V.row(3 * node + 2) = C.row(2);
  };
  for (int n = 0; n < f.num_nodes(); ++n) set(n, 5);  // platform nodes carry no beam
  for (std::size_t e = 0; e < f.beams().size(); ++e) {
    const int link = link_of(mesh.element_member(static_cast<int>(e)));
    set(f.beams()[e].n1, link);
    set(f.beams()[e].n2, link);
  }
  return V;
}

// MODEL.md: the FE consistent mass driven by the rigid-link velocity field of x_dot gives the
// lumped M_x of the consistent reading (cubic Hermite shape functions carry rigid motion exactly).
TEST(Mass, ConsistentMassOfTheRigidLinkFieldIsTheLumpedMx) {
  for (int n : {1, 2, 8}) {
    Options o;
    o.elements_per_link = n;
    const Model model(mechanism::table1(), o);
    Data data;
    double worst = 0;
    for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
      ASSERT_EQ(evaluate(model, data, pose), mechanism::Reason::Reachable);
      const Mesh& mp = data.mesh(Variant::Passive);
      const Eigen::MatrixXd Vp = rigid_link_field(mp, data.mech, data.consistent.passive);
      const Eigen::MatrixXd Mp = Vp.transpose() * mp.system().M() * Vp;
      const Mesh& mn = data.mesh(Variant::NoPassive);
      const Eigen::MatrixXd Vn = rigid_link_field(mn, data.mech, data.consistent.no_passive);
      const Eigen::MatrixXd Mn = Vn.transpose() * mn.system().M() * Vn;
      const double ep = compliance_error(Mp, data.consistent.passive.Mx);
      const double en = compliance_error(Mn, data.consistent.no_passive.Mx);
      EXPECT_LE(ep, 1e-12) << n << " " << pose.x << " " << pose.y;
      EXPECT_LE(en, 1e-12) << n << " " << pose.x << " " << pose.y;
      worst = std::max({worst, ep, en});
    }
    std::printf("[mass] %d el/link: max rel. error of V^T M V vs M_x %.2e\n", n, worst);
  }
}

// Frequencies converge under refinement: Euler-Bernoulli cubic elements with consistent mass
// at rate h^4 in the eigenvalue, lumped (diagonal) mass at h^2.
TEST(Modes, FrequenciesConvergeUnderRefinement) {
  for (MassType mt : {MassType::Consistent, MassType::Lumped}) {
    const std::vector<int> ns{2, 4, 8, 16};  // 16: 1 mm elements on the coupler
    std::vector<std::vector<double>> f;
    for (int n : ns) {
      Options o;
      o.elements_per_link = n;
      o.mass = mt;
      const Model model(mechanism::table1(), o);
      Data data;
      ASSERT_EQ(evaluate(model, data, {0.03, 0.55, 0}), mechanism::Reason::Reachable);
      ASSERT_TRUE(data.result(Variant::Passive).status.ok());
      f.push_back(data.result(Variant::Passive).frequencies_hz);
    }
    for (int i = 0; i < 4; ++i) {
      const double d1 = f[0][i] - f[1][i], d2 = f[1][i] - f[2][i], d3 = f[2][i] - f[3][i];
      const double p1 = std::log2(std::abs(d1 / d2)), p2 = std::log2(std::abs(d2 / d3));
      std::printf("[convergence] %s mass, mode %d: f = %.6f %.6f %.6f %.6f Hz, order %.2f %.2f\n",
                  mt == MassType::Consistent ? "consistent" : "lumped", i + 1, f[0][i], f[1][i],
                  f[2][i], f[3][i], p1, p2);
      if (mt == MassType::Lumped) {
        EXPECT_NEAR(p1, 2, 0.2) << "mode " << i + 1;
        EXPECT_NEAR(p2, 2, 0.2) << "mode " << i + 1;
      } else if (i >= 2) {
        // Links 2 and 4 bending: pure cubic-element bending, h^4.
        EXPECT_NEAR(p1, 4, 0.2) << "mode " << i + 1;
        EXPECT_NEAR(p2, 4, 0.2) << "mode " << i + 1;
      } else {
        // Global modes: h^4 from bending plus a far smaller h^2 term of the linear axial
        // interpolation, which shows as the order drifts below 4 on fine meshes.
        EXPECT_GT(p1, 3.3) << "mode " << i + 1;
        EXPECT_LT(p1, 4.3) << "mode " << i + 1;
        EXPECT_GT(p2, 3.0) << "mode " << i + 1;
        EXPECT_LT(p2, 4.3) << "mode " << i + 1;
      }
      // From above with the consistent mass (Rayleigh-Ritz with a conforming subspace).
      if (mt == MassType::Consistent) {
        EXPECT_GT(d1, 0);
        EXPECT_GT(d2, 0);
        EXPECT_GT(d3, 0);
      }
    }
  }
}

// f1 and f2 of FE and lumped: the figures are printed; the bound is "a few percent" loosely
// (the lumped model ignores distributed mass in vibration; nothing is tuned).
TEST(Modes, FeAndLumpedLowestFrequenciesAgreeWithinAFewPercent) {
  const Model model(mechanism::table1());
  Data data;
  for (const mechanism::Pose& pose : std::vector<mechanism::Pose>{
           {0, 0.55, 0}, {-0.2, 0.5, 0}, {0.15, 0.62, 0}, {0.0, 0.45, 0}, {0.25, 0.65, 0}}) {
    ASSERT_EQ(evaluate(model, data, pose), mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const Result& r = data.result(v);
      ASSERT_TRUE(r.status.ok()) << r.status.message;
      const auto& fl = v == Variant::Passive
                           ? Eigen::VectorXd(data.lumped.passive.frequencies_hz)
                           : Eigen::VectorXd(data.lumped.no_passive.frequencies_hz);
      for (int i = 0; i < 2; ++i) {
        const int j = r.matched_to_lumped[i];
        ASSERT_GE(j, 0);
        const double rel = r.frequencies_hz[j] / fl(i) - 1;
        std::printf(
            "[f%d] %-10s (%5.0f, %3.0f) mm: lumped %.1f Hz, FE mode %d %.1f Hz (%+.2f %%), MAC "
            "%.4f, "
            "share %.3f\n",
            i + 1, v == Variant::Passive ? "passive" : "no passive", pose.x * 1e3, pose.y * 1e3,
            fl(i), j + 1, r.frequencies_hz[j], 100 * rel, r.mac[i], r.platform_share[j]);
        EXPECT_LT(std::abs(rel), 0.05);
        EXPECT_GT(r.mac[i], 0.99);
        EXPECT_GT(r.platform_share[j], 0.9);
      }
    }
  }
}

// Share of motion at B: near 1 for the modes paired with lumped f1, f2 (a few % above 1: the
// rigid-link field gives links 1 and 3 the kinetic energy of a rigid rotation, m L^2 / 3, while
// the bent cantilever's is less), small for local link modes.
TEST(Modes, PlatformShareSeparatesGlobalFromLocalModes) {
  Options o;
  o.modes = 10;
  const Model model(mechanism::table1(), o);
  Data data;
  ASSERT_EQ(evaluate(model, data, {0, 0.55, 0}), mechanism::Reason::Reachable);
  const Result& r = data.result(Variant::Passive);
  ASSERT_EQ(r.frequencies_hz.size(), 10u);
  int local = 0;
  for (std::size_t j = 0; j < r.platform_share.size(); ++j) {
    std::printf(
        "[share] mode %zu: %.1f Hz, share %.4f, participation in lumped 1..3 %.4f %.4f "
        "%.4f\n",
        j + 1, r.frequencies_hz[j], r.platform_share[j], r.participation(0, j),
        r.participation(1, j), r.participation(2, j));
    EXPECT_GE(r.platform_share[j], 0);
    EXPECT_LE(r.platform_share[j], 1.1);
    local += r.platform_share[j] < 0.1;
  }
  for (int l = 0; l < 3; ++l) {
    const int j = r.matched_to_lumped[l];
    ASSERT_GE(j, 0);
    EXPECT_GT(r.platform_share[j], 0.8) << "lumped mode " << l + 1;
    EXPECT_GT(r.mac[l], 0.9) << "lumped mode " << l + 1;
  }
  EXPECT_GE(local, 2);  // at least links 2 and 4 bending
  EXPECT_EQ(r.matched_to_lumped, (std::vector<int>{0, 1, 6}));

  // With the default 6 modes the rotation mode (FE mode 7 here) is not among them: lumped mode 3
  // stays unpaired rather than taking a local mode.
  const Model six(mechanism::table1());
  ASSERT_EQ(evaluate(six, data, {0, 0.55, 0}), mechanism::Reason::Reachable);
  EXPECT_EQ(data.result(Variant::Passive).matched_to_lumped, (std::vector<int>{0, 1, -1}));
  EXPECT_EQ(data.result(Variant::Passive).mac[2], 0.0);
}

TEST(Modes, PairingIsGreedyByDescendingScoreWithoutReuse) {
  Eigen::MatrixXd m(3, 4);
  m << 0.10, 0.90, 0.80, 0.00,  //
      0.05, 0.95, 0.10, 0.00,   //
      0.00, 0.00, 0.30, 0.20;
  EXPECT_EQ(pair_modes(m), (std::vector<int>{2, 1, 3}));
  EXPECT_EQ(pair_modes(m.leftCols(2)), (std::vector<int>{0, 1, -1}));
  EXPECT_EQ(pair_modes(m, 0.5), (std::vector<int>{2, 1, -1}));
  const Eigen::Matrix3d W = Eigen::Vector3d(2, 3, 0.01).asDiagonal();
  const Eigen::Vector3d a(1, 2, 30), b(-0.5, 0.1, 4);
  EXPECT_NEAR(mac(a, -7 * a, W), 1, 1e-15);
  EXPECT_NEAR(mac(a, b, W), mac(b, a, W), 1e-15);
  EXPECT_NEAR(mac(a, b, W), std::pow(a.dot(W * b), 2) / (a.dot(W * a) * b.dot(W * b)), 1e-15);
}

// Reuse: a pose sequence on one Data gives what a fresh Data gives at each pose.
TEST(Reuse, RemeshedResultsEqualColdResults) {
  const Model model(mechanism::table1());
  Data warm;
  int reused = 0;
  for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
    Data cold;
    ASSERT_EQ(evaluate(model, warm, pose), mechanism::Reason::Reachable);
    ASSERT_EQ(evaluate(model, cold, pose), mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const Result& a = warm.result(v);
      const Result& b = cold.result(v);
      EXPECT_FALSE(b.reused);
      reused += a.reused;
      EXPECT_LE((a.compliance - b.compliance).norm(), 1e-12 * b.compliance.norm());
      ASSERT_EQ(a.frequencies_hz.size(), b.frequencies_hz.size());
      for (std::size_t i = 0; i < a.frequencies_hz.size(); ++i)
        EXPECT_NEAR(a.frequencies_hz[i], b.frequencies_hz[i], 1e-9 * b.frequencies_hz[i]);
      EXPECT_EQ(a.matched_to_lumped, b.matched_to_lumped);
    }
  }
  const int poses = static_cast<int>(test::spread_poses(model.mech).size());
  EXPECT_EQ(reused, 2 * (poses - 1));
  // One symbolic analysis per topology, one numeric factorization per pose, shared by the
  // eigen solve (its own factor is never used).
  for (Variant v : {Variant::Passive, Variant::NoPassive}) {
    EXPECT_EQ(warm.mesh(v).static_solver().cholesky().analyses(), 1);
    EXPECT_EQ(warm.mesh(v).static_solver().cholesky().factorizations(), poses);
    EXPECT_EQ(warm.mesh(v).eigen_solver().cholesky().factorizations(), 0);
  }
}

// With a target element length the beam cursor's element count follows its length: a new
// topology is built when it changes, and the identity-free results stay consistent with a cold
// build.
TEST(Reuse, CursorElementCountFollowsItsLength) {
  Options o;
  o.cursor = MemberModel::Beam;
  o.element_length = 0.04;
  const Model model(mechanism::table1(), o);
  Data warm, cold;
  ASSERT_EQ(evaluate(model, warm, {0, 0.45, 0}), mechanism::Reason::Reachable);
  const int c0 = warm.mesh(Variant::Passive).counts()[static_cast<int>(Member::Cursor)];
  EXPECT_EQ(c0, model.elements_for(warm.mech.cursor_length));
  ASSERT_EQ(evaluate(model, warm, {0, 0.65, 0}), mechanism::Reason::Reachable);
  const int c1 = warm.mesh(Variant::Passive).counts()[static_cast<int>(Member::Cursor)];
  EXPECT_GT(c1, c0);
  EXPECT_FALSE(warm.result(Variant::Passive).reused);
  EXPECT_TRUE(warm.result(Variant::NoPassive).reused);  // no cursor without the chain
  ASSERT_EQ(evaluate(model, cold, {0, 0.65, 0}), mechanism::Reason::Reachable);
  EXPECT_LE(
      (warm.result(Variant::Passive).compliance - cold.result(Variant::Passive).compliance).norm(),
      1e-12 * cold.result(Variant::Passive).compliance.norm());
}

// No zero or negative eigenvalue anywhere in the default workspace (x -250..250 mm,
// y 450..650 mm), swept on a 20 mm grid to keep the suite fast; both variants, default mesh.
TEST(Modes, NoZeroOrNegativeEigenvalueInTheDefaultWorkspace) {
  const Model model(mechanism::table1());
  Data data;
  int poses = 0;
  double lowest = 1e300, worst_mac = 1;
  for (int ix = -250; ix <= 250; ix += 20)
    for (int iy = 450; iy <= 650; iy += 20) {
      if (evaluate(model, data, {ix * 1e-3, iy * 1e-3, 0}) != mechanism::Reason::Reachable)
        continue;
      ++poses;
      for (Variant v : {Variant::Passive, Variant::NoPassive}) {
        const Result& r = data.result(v);
        ASSERT_TRUE(r.status.ok()) << ix << " " << iy << ": " << r.status.message;
        ASSERT_EQ(r.frequencies_hz.size(), 6u);
        EXPECT_GT(r.frequencies_hz[0], 1.0) << ix << " " << iy;
        // Lumped f1 and f2 find their FE counterparts among the 6 modes everywhere.
        EXPECT_GE(r.matched_to_lumped[0], 0) << ix << " " << iy;
        EXPECT_GE(r.matched_to_lumped[1], 0) << ix << " " << iy;
        worst_mac = std::min({worst_mac, r.mac[0], r.mac[1]});
        lowest = std::min(lowest, r.frequencies_hz[0]);
      }
    }
  std::printf(
      "[workspace] %d reachable poses on the 20 mm grid, lowest FE f1 %.1f Hz, lowest MAC "
      "of the f1/f2 pairs %.4f\n",
      poses, lowest, worst_mac);
  EXPECT_GT(poses, 100);
}

}  // namespace
}  // namespace stiffmap::mesh
