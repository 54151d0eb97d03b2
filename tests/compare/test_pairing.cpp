// The pairing of FE modes with lumped modes (compare/pairing.hpp, docs/mesh.md "Modes, MAC,
// share and pairing"), on FE results that mesh/ computes without knowing the lumped model.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "compare/errors.hpp"
#include "compare/evaluate.hpp"
#include "compare/pairing.hpp"
#include "tests/mesh/common.hpp"

namespace stiffmap::compare {
namespace {

using mechanism::Variant;

// The pairing of one variant of a test case (lumped in the paper reading for the MAC, the
// consistent reading for the share).
Pairing paired(const mesh::test::Case& c, Variant v) {
  Pairing p;
  pair(c.lumped, c.consistent, v, c.result(v).platform_modes, p);
  return p;
}

// f1 and f2 of FE and lumped: the figures are printed; the bound is "a few percent" loosely
// (the lumped model ignores distributed mass in vibration; nothing is tuned).
TEST(Pairing, FeAndLumpedLowestFrequenciesAgreeWithinAFewPercent) {
  const mesh::Model model(mechanism::table1());
  mesh::test::Case data;
  for (const mechanism::Pose& pose : std::vector<mechanism::Pose>{
           {0, 0.55, 0}, {-0.2, 0.5, 0}, {0.15, 0.62, 0}, {0.0, 0.45, 0}, {0.25, 0.65, 0}}) {
    ASSERT_EQ(mesh::test::evaluate(model, data, pose), mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const mesh::Result& r = data.result(v);
      ASSERT_TRUE(r.status.ok()) << r.status.message;
      const Pairing p = paired(data, v);
      const auto& fl = v == Variant::Passive
                           ? Eigen::VectorXd(data.lumped.passive.frequencies_hz)
                           : Eigen::VectorXd(data.lumped.no_passive.frequencies_hz);
      for (int i = 0; i < 2; ++i) {
        const int j = p.matched_to_lumped[i];
        ASSERT_GE(j, 0);
        const double rel = r.frequencies_hz[j] / fl(i) - 1;
        std::printf(
            "[f%d] %-10s (%5.0f, %3.0f) mm: lumped %.1f Hz, FE mode %d %.1f Hz (%+.2f %%), MAC "
            "%.4f, share %.3f\n",
            i + 1, name(v), pose.x * 1e3, pose.y * 1e3, fl(i), j + 1, r.frequencies_hz[j],
            100 * rel, p.mac[i], p.platform_share[j]);
        EXPECT_LT(std::abs(rel), 0.05);
        EXPECT_GT(p.mac[i], 0.99);
        EXPECT_GT(p.platform_share[j], 0.9);
      }
    }
  }
}

// Share of motion at B: near 1 for the modes paired with lumped f1, f2 (a few % above 1: the
// rigid-link field gives links 1 and 3 the kinetic energy of a rigid rotation, m L^2 / 3, while
// the bent cantilever's is less), small for local link modes.
TEST(Pairing, PlatformShareSeparatesGlobalFromLocalModes) {
  mesh::Options o;
  o.modes = 10;
  const mesh::Model model(mechanism::table1(), o);
  mesh::test::Case data;
  ASSERT_EQ(mesh::test::evaluate(model, data, {0, 0.55, 0}), mechanism::Reason::Reachable);
  const mesh::Result& r = data.result(Variant::Passive);
  ASSERT_EQ(r.frequencies_hz.size(), 10u);
  const Pairing p = paired(data, Variant::Passive);
  ASSERT_EQ(p.platform_share.size(), 10u);
  ASSERT_EQ(p.mac_matrix.rows(), 3);
  ASSERT_EQ(p.participation.cols(), 10);
  int local = 0;
  for (std::size_t j = 0; j < p.platform_share.size(); ++j) {
    std::printf(
        "[share] mode %zu: %.1f Hz, share %.4f, participation in lumped 1..3 %.4f %.4f "
        "%.4f\n",
        j + 1, r.frequencies_hz[j], p.platform_share[j], p.participation(0, j),
        p.participation(1, j), p.participation(2, j));
    EXPECT_GE(p.platform_share[j], 0);
    EXPECT_LE(p.platform_share[j], 1.1);
    local += p.platform_share[j] < 0.1;
  }
  for (int l = 0; l < 3; ++l) {
    const int j = p.matched_to_lumped[l];
    ASSERT_GE(j, 0);
    EXPECT_GT(p.platform_share[j], 0.8) << "lumped mode " << l + 1;
    EXPECT_GT(p.mac[l], 0.9) << "lumped mode " << l + 1;
  }
  EXPECT_GE(local, 2);  // at least links 2 and 4 bending
  EXPECT_EQ(p.matched_to_lumped, (std::vector<int>{0, 1, 6}));

  // With the default 6 modes the rotation mode (FE mode 7 here) is not among them: lumped mode 3
  // stays unpaired rather than taking a local mode.
  const mesh::Model six(mechanism::table1());
  ASSERT_EQ(mesh::test::evaluate(six, data, {0, 0.55, 0}), mechanism::Reason::Reachable);
  const Pairing p6 = paired(data, Variant::Passive);
  EXPECT_EQ(p6.matched_to_lumped, (std::vector<int>{0, 1, -1}));
  EXPECT_EQ(p6.mac[2], 0.0);
}

TEST(Pairing, PairingIsGreedyByDescendingScoreWithoutReuse) {
  Eigen::MatrixXd m(3, 4);
  m << 0.10, 0.90, 0.80, 0.00,  //
      0.05, 0.95, 0.10, 0.00,   //
      0.00, 0.00, 0.30, 0.20;
  EXPECT_EQ(pair_modes(m), (std::vector<int>{2, 1, 3}));
  EXPECT_EQ(pair_modes(m.leftCols(2)), (std::vector<int>{0, 1, -1}));
  EXPECT_EQ(pair_modes(m, 0.5), (std::vector<int>{2, 1, -1}));
}

// The pairing's MAC is the M_x-weighted modal assurance: 1 for a mode against any multiple of
// itself, (a^T W b)^2 / ((a^T W a)(b^T W b)) otherwise.
TEST(Pairing, MacMatrixIsTheWeightedModalAssurance) {
  const mechanism::Model mech(mechanism::table1());
  mechanism::Data md;
  ASSERT_EQ(mechanism::workspace_check(mech, md, {0.05, 0.55, 0}), mechanism::Reason::Reachable);
  const lumped::Model lm(mechanism::table1());
  lumped::Data ld;
  lumped::evaluate(lm, ld, md, Variant::Passive);
  const auto& r = ld.passive;
  Eigen::MatrixXd fe(3, 2);  // an FE "mode" equal to -7 x lumped mode 2, and an arbitrary one
  fe.col(0) = -7 * r.modes.col(1);
  fe.col(1) = Eigen::Vector3d(-0.5e-3, 0.1e-3, 4e-3);
  Pairing p;
  pair(r, r, fe, p);
  EXPECT_NEAR(p.mac_matrix(1, 0), 1, 1e-12);
  const Eigen::Matrix3d W = r.Mx;
  for (int l = 0; l < 3; ++l) {
    const Eigen::Vector3d a = r.modes.col(l), b = fe.col(1);
    EXPECT_NEAR(p.mac_matrix(l, 1), std::pow(a.dot(W * b), 2) / (a.dot(W * a) * b.dot(W * b)),
                1e-12);
  }
}

// Lumped f1 and f2 find their FE counterparts among the default 6 modes everywhere in the default
// workspace (x -250..250 mm, y 450..650 mm, 20 mm grid), both variants.
TEST(Pairing, LumpedF1AndF2ArePairedEverywhereInTheDefaultWorkspace) {
  const mesh::Model model(mechanism::table1());
  mesh::test::Case data;
  int poses = 0;
  double worst_mac = 1;
  for (int ix = -250; ix <= 250; ix += 20)
    for (int iy = 450; iy <= 650; iy += 20) {
      if (mesh::test::evaluate(model, data, {ix * 1e-3, iy * 1e-3, 0}) !=
          mechanism::Reason::Reachable)
        continue;
      ++poses;
      for (Variant v : {Variant::Passive, Variant::NoPassive}) {
        ASSERT_TRUE(data.result(v).status.ok()) << ix << " " << iy;
        const Pairing p = paired(data, v);
        EXPECT_GE(p.matched_to_lumped[0], 0) << ix << " " << iy;
        EXPECT_GE(p.matched_to_lumped[1], 0) << ix << " " << iy;
        worst_mac = std::min({worst_mac, p.mac[0], p.mac[1]});
      }
    }
  std::printf("[workspace] %d reachable poses, lowest MAC of the f1/f2 pairs %.4f\n", poses,
              worst_mac);
  EXPECT_GT(poses, 100);
}

// The Evaluator solves the inverse kinematics once and gives the lumped model and the FE the
// same pose: its FE pairing equals the one computed here from separately solved models, and the
// FE only selection (which still needs the lumped modes for the pairing) agrees with both models.
TEST(Pairing, EvaluatorPairsLikeTheModelsDo) {
  Settings settings;
  settings.mech = mechanism::table1();
  Evaluator both(settings, {});
  Selection fe_only;
  fe_only.lumped = false;
  Evaluator fe(settings, fe_only);
  const mesh::Model model(settings.mech, settings.fe);
  const auto near = [](const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!(std::abs(a[i] - b[i]) <= 1e-9)) return false;
    return true;
  };
  for (const auto& [x, y] : {std::pair{0.0, 550.0}, {-200.0, 500.0}, {150.0, 620.0}}) {
    const PoseRecord a = both.record(x, y);
    const PoseRecord b = fe.record(x, y);
    mesh::test::Case data;  // cold, like the Evaluator without warm start
    ASSERT_EQ(mesh::test::evaluate(model, data, {x * 1e-3, y * 1e-3, 0}),
              mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const auto kind = v == Variant::Passive ? Variant::Passive : Variant::NoPassive;
      const VariantResult& ra = a.at(ModelKind::Fe, kind);
      const VariantResult& rb = b.at(ModelKind::Fe, kind);
      ASSERT_TRUE(ra.computed && rb.computed) << ra.error << rb.error;
      EXPECT_TRUE(a.at(ModelKind::Lumped, kind).computed);
      EXPECT_FALSE(b.at(ModelKind::Lumped, kind).computed);
      const Pairing p = paired(data, v);
      EXPECT_EQ(ra.matched_to_lumped, p.matched_to_lumped);
      EXPECT_EQ(rb.matched_to_lumped, p.matched_to_lumped);
      EXPECT_TRUE(near(ra.mac, p.mac));
      EXPECT_TRUE(near(rb.mac, p.mac));
      EXPECT_TRUE(near(ra.platform_share, p.platform_share));
      EXPECT_TRUE(near(rb.platform_share, p.platform_share));
      ASSERT_EQ(ra.member_energy.rows(), mesh::kMemberCount + 1);
      ASSERT_EQ(ra.member_energy.cols(), data.result(v).member_energy.cols());
      EXPECT_LE((ra.member_energy - data.result(v).member_energy).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

// Near the crank singularity the passive chain's inertia couples x and theta strongly, and the
// paper reading's M_x (without the cursor's lever term) misses it: in its metric FE mode 3 (60.1
// Hz) carried 8.2 "modal masses" of lumped mode 1 and took the pair (-79 %). In the consistent
// metric, in which the FE modes are normalised, lumped f1 pairs with FE mode 1 (8.42 Hz, the global
// mode), one lumped mode's participations sum to about 1, and the consistent reading's three modes
// pair one to one within 3 %: the +47 % left is the paper reading's, near this singularity.
TEST(Pairing, NearTheCrankSingularityLumpedF1PairsWithTheGlobalLowestFeMode) {
  Settings settings;
  settings.mech = mechanism::table1();
  settings.fe_modes_auto = true;
  Evaluator ev(settings, {});
  Settings consistent = settings;
  consistent.lumped.passive_inertia = lumped::PassiveInertia::Consistent;
  Evaluator ev_c(consistent, {});
  for (const double x : {-380.0, 380.0}) {
    const PoseRecord p = ev.record(x, 460);
    const VariantResult& fe = p.at(ModelKind::Fe, Variant::Passive);
    const VariantResult& lu = p.at(ModelKind::Lumped, Variant::Passive);
    ASSERT_TRUE(fe.computed && lu.computed) << fe.error;
    EXPECT_TRUE(fe.certified);
    EXPECT_NEAR(lu.frequencies_hz[0], 12.41, 0.01);
    EXPECT_NEAR(fe.frequencies_hz[0], 8.42, 0.01);
    EXPECT_EQ(fe.matched_to_lumped[0], 0) << x;
    EXPECT_EQ(fe.matched_to_lumped[1], 1) << x;
    EXPECT_GT(fe.platform_share[0], 0.99);
    EXPECT_GT(fe.mac[0], 0.99);
    const double e1 = frequency_error(p, Variant::Passive, 0);
    std::printf("[singular] (%g, 460) mm: lumped f1 %.2f Hz vs FE mode %d %.2f Hz: %+.1f %%\n", x,
                lu.frequencies_hz[0], fe.matched_to_lumped[0] + 1, fe.frequencies_hz[0], 100 * e1);
    EXPECT_NEAR(e1, 0.473, 0.01);
    // Lumped f3 (143 Hz, the paper reading's rotation) has no FE mode of its shape and modal mass.
    EXPECT_EQ(fe.matched_to_lumped[2], -1);

    mesh::test::Case data;
    const mesh::Model model(settings.mech, settings.fe);
    ASSERT_EQ(mesh::test::evaluate(model, data, {x * 1e-3, 0.46, 0}), mechanism::Reason::Reachable);
    const Pairing pr = paired(data, Variant::Passive);
    for (int l = 0; l < 3; ++l) EXPECT_LT(pr.participation.row(l).sum(), 1.05) << l;

    const PoseRecord c = ev_c.record(x, 460);
    const VariantResult& fc = c.at(ModelKind::Fe, Variant::Passive);
    EXPECT_EQ(fc.matched_to_lumped, (std::vector<int>{0, 1, 2}));
    for (int l = 0; l < 3; ++l)
      EXPECT_LT(std::abs(frequency_error(c, Variant::Passive, l)), 0.03) << l;
  }
}

// A lumped mode sharing more than half its modal mass with an FE mode whose shape at B is another
// (MAC below kMinMac) stays unpaired: an FE "mode" M_x-normalised, 0.6 of lumped mode 1 and 0.4 of
// mode 2 (MAC 0.6 and 0.4), then 0.85 / 0.15 (paired).
TEST(Pairing, APairBelowTheMacThresholdIsUnpaired) {
  const mechanism::Model mech(mechanism::table1());
  mechanism::Data md;
  ASSERT_EQ(mechanism::workspace_check(mech, md, {0.05, 0.55, 0}), mechanism::Reason::Reachable);
  const lumped::Model lm(mechanism::table1());
  lumped::Data ld;
  lumped::evaluate(lm, ld, md, Variant::Passive);
  const auto& r = ld.passive;
  const auto unit = [&](int l) {
    const Eigen::Vector3d a = r.modes.col(l);
    return Eigen::Vector3d(a / std::sqrt(a.dot(r.Mx * a)));
  };
  for (const double w : {0.6, 0.85}) {
    Eigen::MatrixXd fe(3, 1);
    fe.col(0) = std::sqrt(w) * unit(0) + std::sqrt(1 - w) * unit(1);
    Pairing p;
    pair(r, r, fe, p);
    EXPECT_NEAR(p.mac_matrix(0, 0), w, 1e-9);
    EXPECT_NEAR(p.participation(0, 0), w, 1e-9);
    EXPECT_EQ(p.matched_to_lumped[0], w >= kMinMac ? 0 : -1) << w;
    EXPECT_EQ(p.mac[0], w >= kMinMac ? p.mac_matrix(0, 0) : 0.0);
  }
}

// fe.modes = "auto": the Sturm count below 1.3 x the variant's highest lumped frequency, at least
// 3. At (0, 550) mm with the chain: 7 modes below 1.3 x 308 Hz, the seventh the platform rotation
// paired with lumped f3; without the chain 2 below 1.3 x 44 Hz, so 3. A cap below the count keeps
// the cap's modes and says so in modes_below.
TEST(Pairing, AutoModesPairEveryLumpedMode) {
  Settings settings;
  settings.mech = mechanism::table1();
  settings.fe_modes_auto = true;
  Evaluator ev(settings, {});
  const PoseRecord p = ev.record(0, 550);
  const VariantResult& fp = p.at(ModelKind::Fe, Variant::Passive);
  const VariantResult& fn = p.at(ModelKind::Fe, Variant::NoPassive);
  ASSERT_TRUE(fp.computed && fn.computed);
  const double bound =
      kAutoModesFactor * p.at(ModelKind::Lumped, Variant::Passive).frequencies_hz[2];
  EXPECT_EQ(fp.modes_below, 7);
  ASSERT_EQ(fp.frequencies_hz.size(), 7u);
  EXPECT_LT(fp.frequencies_hz.back(), bound);
  EXPECT_TRUE(fp.certified);
  EXPECT_EQ(fp.matched_to_lumped, (std::vector<int>{0, 1, 6}));
  EXPECT_GT(fp.mac[2], 0.9);
  EXPECT_TRUE(std::isfinite(frequency_error(p, Variant::Passive, 2)));
  EXPECT_EQ(fn.modes_below, 2);
  EXPECT_EQ(fn.frequencies_hz.size(), 3u);
  EXPECT_EQ(fn.matched_to_lumped, (std::vector<int>{0, 1}));

  settings.fe.modes_max = 5;
  Evaluator capped(settings, {});
  const PoseRecord pc = capped.record(0, 550);
  const VariantResult& c = pc.at(ModelKind::Fe, Variant::Passive);
  EXPECT_EQ(c.modes_below, 7);
  EXPECT_EQ(c.frequencies_hz.size(), 5u);
  EXPECT_TRUE(c.certified);
  EXPECT_EQ(c.matched_to_lumped[2], -1);

  settings.fe_modes_auto = false;
  Evaluator fixed(settings, {});
  const PoseRecord pf = fixed.record(0, 550);
  const VariantResult& f = pf.at(ModelKind::Fe, Variant::Passive);
  EXPECT_EQ(f.modes_below, -1);
  EXPECT_EQ(f.frequencies_hz.size(), 6u);
}

}  // namespace
}  // namespace stiffmap::compare
