#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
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
  const auto links = mechanism::link_states(md);
  const auto set = [&](int node, int link) {
    const auto& C = lum.Cx[link];
    const Eigen::Vector2d r =
        Eigen::Vector2d(f.nodes()[node].x, f.nodes()[node].y) - links[link].com;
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
    test::Case data;
    double worst = 0;
    for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
      ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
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
  for (fem::MassKind mt : {fem::MassKind::Consistent, fem::MassKind::Lumped}) {
    const std::vector<int> ns{2, 4, 8, 16};  // 16: 1 mm elements on the coupler
    std::vector<std::vector<double>> f;
    for (int n : ns) {
      Options o;
      o.elements_per_link = n;
      o.mass = mt;
      const Model model(mechanism::table1(), o);
      test::Case data;
      ASSERT_EQ(test::evaluate(model, data, {0.03, 0.55, 0}), mechanism::Reason::Reachable);
      ASSERT_TRUE(data.result(Variant::Passive).status.ok());
      f.push_back(data.result(Variant::Passive).frequencies_hz);
    }
    for (int i = 0; i < 4; ++i) {
      const double d1 = f[0][i] - f[1][i], d2 = f[1][i] - f[2][i], d3 = f[2][i] - f[3][i];
      const double p1 = std::log2(std::abs(d1 / d2)), p2 = std::log2(std::abs(d2 / d3));
      std::printf("[convergence] %s mass, mode %d: f = %.6f %.6f %.6f %.6f Hz, order %.2f %.2f\n",
                  mt == fem::MassKind::Consistent ? "consistent" : "lumped", i + 1, f[0][i],
                  f[1][i], f[2][i], f[3][i], p1, p2);
      if (mt == fem::MassKind::Lumped) {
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
      if (mt == fem::MassKind::Consistent) {
        EXPECT_GT(d1, 0);
        EXPECT_GT(d2, 0);
        EXPECT_GT(d3, 0);
      }
    }
  }
}

// Kinetic energy per member: phi^T M phi = 1 for the M-normalised modes and M is the sum of the
// element mass matrices and the point masses, so every column of member_energy sums to 1; a
// member the variant or configuration lacks (or a massless one: the beam cursor) carries none.
TEST(Modes, MemberEnergySumsToOneOverMembersAndPointMasses) {
  struct Config {
    const char* name;
    Options o;
  };
  std::vector<Config> configs(6);
  configs[0].name = "default";
  configs[1].name = "lumped mass";
  configs[1].o.mass = fem::MassKind::Lumped;
  configs[2].name = "timoshenko";
  configs[2].o.element = fem::BeamTheory::Timoshenko;
  configs[3].name = "beam platform";
  configs[3].o.platform = MemberModel::Beam;
  configs[4].name = "beam cursor";
  configs[4].o.cursor = MemberModel::Beam;
  configs[5].name = "1 el/link, 8 modes";
  configs[5].o.elements_per_link = 1;
  configs[5].o.modes = 8;
  const auto row = [](Member m) { return static_cast<int>(m); };
  for (const Config& c : configs) {
    const Model model(mechanism::table1(), c.o);
    test::Case data;
    double worst = 0;
    for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
      ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
      for (Variant v : {Variant::Passive, Variant::NoPassive}) {
        const Result& r = data.result(v);
        ASSERT_TRUE(r.status.ok()) << c.name << ": " << r.status.message;
        const Eigen::MatrixXd& E = r.member_energy;
        ASSERT_EQ(E.rows(), kMemberCount + 1);
        ASSERT_EQ(E.cols(), static_cast<int>(r.frequencies_hz.size()));
        const double err = (E.colwise().sum().array() - 1).abs().maxCoeff();
        EXPECT_LE(err, 1e-12) << c.name << " " << name(v) << " " << pose.x << " " << pose.y;
        worst = std::max(worst, err);
        EXPECT_GE(E.minCoeff(), -1e-15) << c.name;
        if (v == Variant::NoPassive) {
          for (Member m : {Member::Crank7, Member::Crank8, Member::Coupler7, Member::Coupler8})
            EXPECT_EQ(E.row(row(m)).norm(), 0.0) << c.name;
        }
        EXPECT_EQ(E.row(row(Member::Cursor)).norm(), 0.0) << c.name;  // massless or absent
        if (c.o.platform == MemberModel::Rigid) {
          EXPECT_EQ(E.row(row(Member::Platform)).norm(), 0.0) << c.name;
          EXPECT_GT(E.row(kPointMassRow).maxCoeff(), 0.1) << c.name;  // m5 moves in f1, f2
        } else {
          EXPECT_EQ(E.row(kPointMassRow).norm(), 0.0) << c.name;
          EXPECT_GT(E.row(row(Member::Platform)).maxCoeff(), 0.1) << c.name;
        }
      }
    }
    std::printf("[energy] %s: max |column sum - 1| %.2e\n", c.name, worst);
  }
}

// A local link mode keeps its kinetic energy in that link. Links 2 and 4 are identical bars:
// their bending modes (FE modes 3 and 4) are nearly degenerate and mix where the two frequencies
// are close (at x = 0 each is about half in either link, 96 % in the two together); at
// (+-100, 550) mm with the chain they separate, each in one link, the mirror swapping the links.
// The global modes 1 and 2 move the platform: its point mass carries about half their energy.
TEST(Modes, MemberEnergyLocatesLocalLinkModes) {
  const Model model(mechanism::table1());
  std::array<std::array<int, 2>, 2> where{};  // [pose][mode 3, 4]: the member carrying most
  for (int side = 0; side < 2; ++side) {
    test::Case data;
    const mechanism::Pose pose{side == 0 ? 0.1 : -0.1, 0.55, 0};
    ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
    const Result& r = data.result(Variant::Passive);
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    const Eigen::MatrixXd& E = r.member_energy;
    for (int j = 0; j < E.cols(); ++j) {
      int top = 0;
      E.col(j).maxCoeff(&top);
      std::printf(
          "[energy] (%4.0f, 550) mm mode %d %.1f Hz: %.3f in row %d, links 1-4 %.3f %.3f %.3f "
          "%.3f, point mass %.3f\n",
          pose.x * 1e3, j + 1, r.frequencies_hz[j], E(top, j), top, E(0, j), E(1, j), E(2, j),
          E(3, j), E(kPointMassRow, j));
      if (j < 2) {
        EXPECT_GT(E(kPointMassRow, j), 0.4) << "mode " << j + 1;
      }
      if (j == 2 || j == 3) {
        where[side][j - 2] = top;
        EXPECT_TRUE(top == static_cast<int>(Member::Link2) ||
                    top == static_cast<int>(Member::Link4));
        EXPECT_GT(E(top, j), 0.85) << "mode " << j + 1;
        EXPECT_LT(E(kPointMassRow, j), 0.05) << "mode " << j + 1;
      }
    }
    EXPECT_NE(where[side][0], where[side][1]);
  }
  EXPECT_EQ(where[0][0], where[1][1]);  // the mirror swaps links 2 and 4
  EXPECT_EQ(where[0][1], where[1][0]);
}

// Reuse: a pose sequence on one Data gives what a fresh Data gives at each pose.
TEST(Reuse, RemeshedResultsEqualColdResults) {
  const Model model(mechanism::table1());
  test::Case warm;
  int reused = 0;
  for (const mechanism::Pose& pose : test::spread_poses(model.mech)) {
    test::Case cold;
    ASSERT_EQ(test::evaluate(model, warm, pose), mechanism::Reason::Reachable);
    ASSERT_EQ(test::evaluate(model, cold, pose), mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const Result& a = warm.result(v);
      const Result& b = cold.result(v);
      EXPECT_FALSE(b.reused);
      reused += a.reused;
      EXPECT_LE((a.compliance - b.compliance).norm(), 1e-12 * b.compliance.norm());
      ASSERT_EQ(a.frequencies_hz.size(), b.frequencies_hz.size());
      for (std::size_t i = 0; i < a.frequencies_hz.size(); ++i)
        EXPECT_NEAR(a.frequencies_hz[i], b.frequencies_hz[i], 1e-9 * b.frequencies_hz[i]);
      ASSERT_EQ(a.member_energy.cols(), b.member_energy.cols());
      EXPECT_LE((a.member_energy - b.member_energy).cwiseAbs().maxCoeff(), 1e-9);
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
  test::Case warm, cold;
  ASSERT_EQ(test::evaluate(model, warm, {0, 0.45, 0}), mechanism::Reason::Reachable);
  const int c0 = warm.mesh(Variant::Passive).counts()[static_cast<int>(Member::Cursor)];
  EXPECT_EQ(c0, model.elements_for(warm.mech.cursor_length));
  ASSERT_EQ(test::evaluate(model, warm, {0, 0.65, 0}), mechanism::Reason::Reachable);
  const int c1 = warm.mesh(Variant::Passive).counts()[static_cast<int>(Member::Cursor)];
  EXPECT_GT(c1, c0);
  EXPECT_FALSE(warm.result(Variant::Passive).reused);
  EXPECT_TRUE(warm.result(Variant::NoPassive).reused);  // no cursor without the chain
  ASSERT_EQ(test::evaluate(model, cold, {0, 0.65, 0}), mechanism::Reason::Reachable);
  EXPECT_LE(
      (warm.result(Variant::Passive).compliance - cold.result(Variant::Passive).compliance).norm(),
      1e-12 * cold.result(Variant::Passive).compliance.norm());
}

// No zero or negative eigenvalue anywhere in the default workspace (x -250..250 mm,
// y 450..650 mm), swept on a 20 mm grid to keep the suite fast; both variants, default mesh.
TEST(Modes, NoZeroOrNegativeEigenvalueInTheDefaultWorkspace) {
  const Model model(mechanism::table1());
  test::Case data;
  int poses = 0, retries = 0;
  double lowest = 1e300, static_residual = 0, mode_residual = 0;
  for (int ix = -250; ix <= 250; ix += 20)
    for (int iy = 450; iy <= 650; iy += 20) {
      if (test::evaluate(model, data, {ix * 1e-3, iy * 1e-3, 0}) != mechanism::Reason::Reachable)
        continue;
      ++poses;
      for (Variant v : {Variant::Passive, Variant::NoPassive}) {
        const Result& r = data.result(v);
        ASSERT_TRUE(r.status.ok()) << ix << " " << iy << ": " << r.status.message;
        ASSERT_EQ(r.frequencies_hz.size(), 6u);
        EXPECT_GT(r.frequencies_hz[0], 1.0) << ix << " " << iy;
        lowest = std::min(lowest, r.frequencies_hz[0]);
        EXPECT_TRUE(r.certificate.certified()) << ix << " " << iy << ": " << r.certificate.reason();
        EXPECT_EQ(r.certificate.found, 6);
        EXPECT_GT(r.certificate.sigma, std::pow(2 * std::numbers::pi * r.frequencies_hz[5], 2));
        retries += r.certificate.retries;
        static_residual = std::max(static_residual, r.certificate.static_residual);
        mode_residual = std::max(mode_residual, r.certificate.mode_residual);
      }
    }
  std::printf(
      "[workspace] %d reachable poses on the 20 mm grid, lowest FE f1 %.1f Hz; certificate: %d "
      "retries, residuals static %.2g, modes %.2g\n",
      poses, lowest, retries, static_residual, mode_residual);
  EXPECT_GT(poses, 100);
}

// At 1000 elements a link the static residual of the solution rounded to double (eps |K| |q|,
// EA/h ~ 1e12 N/m beside the rotations) is 4.8e-6 at (0, 550) mm, above its bound: the result is
// kept and marked not certified. (Since the natural-form refinement the no-chain deflection is
// off by 6e-10 only, 2.4e-5 before; the residual bound is conservative there, docs/fem.md.)
TEST(Certificate, RoundOffOfAFineMeshIsReportedNotCertified) {
  Options o;
  o.elements_per_link = 1000;
  const Model model(mechanism::table1(), o);
  mechanism::Data md;
  ASSERT_EQ(mechanism::workspace_check(model.mech, md, {0, 0.55, 0}), mechanism::Reason::Reachable);
  Data data;
  ASSERT_TRUE(evaluate(model, data, md, Variant::NoPassive).ok());
  const Result& r = data.result(Variant::NoPassive);
  EXPECT_FALSE(r.certificate.certified());
  EXPECT_EQ(r.certificate.status, fem::Certification::Residual);
  EXPECT_GT(r.certificate.static_residual, fem::kStaticResidualBound);
  EXPECT_NE(r.certificate.reason().find("static residual"), std::string::npos)
      << r.certificate.reason();
  EXPECT_EQ(r.frequencies_hz.size(), 6u);
}

}  // namespace
}  // namespace stiffmap::mesh

namespace stiffmap::mesh {
namespace {

// modes_below_hz: as many modes as the Sturm count gives below the frequency, i.e. exactly the
// dense spectrum's below it; at (0, 550) mm below 400 Hz that includes the chain's platform
// rotation (FE mode 7, ~289 Hz), beyond the default 6.
TEST(Modes, ModesBelowAFrequencyAreCountedBySturm) {
  Options o;
  o.modes_below_hz = 400;
  const Model model(mechanism::table1(), o);
  mechanism::Data md;
  ASSERT_EQ(mechanism::workspace_check(model.mech, md, {0, 0.55, 0}), mechanism::Reason::Reachable);
  Data data;
  for (Variant v : {Variant::Passive, Variant::NoPassive}) {
    ASSERT_TRUE(evaluate(model, data, md, v).ok());
    const Result& r = data.result(v);
    fem::Modes dense;
    const fem::System& sys = data.mesh(v).system();
    ASSERT_TRUE(fem::solve_dense_eigen(sys.Kr(), sys.Mr(), sys.num_reduced(), dense).ok());
    const Eigen::VectorXd f = dense.frequencies_hz();
    const auto below = static_cast<std::size_t>((f.array() < 400).count());
    EXPECT_EQ(r.frequencies_hz.size(), std::max<std::size_t>(3, below)) << name(v);
    for (std::size_t j = 0; j < r.frequencies_hz.size(); ++j)
      EXPECT_NEAR(r.frequencies_hz[j], f[static_cast<Eigen::Index>(j)], 1e-8 * f[0]);
    EXPECT_TRUE(r.certificate.certified()) << r.certificate.reason();
  }
  EXPECT_GE(data.result(Variant::Passive).frequencies_hz.size(), 7u);
}

}  // namespace
}  // namespace stiffmap::mesh
