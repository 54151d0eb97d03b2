// The CalculiX deck (io/calculix): its text checked against the mesh it comes from, and ccx run
// on it at three poses against stiffmap's FE on the same mesh (docs/calculix.md).
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io/calculix.hpp"
#include "io/config.hpp"
#include "io/files.hpp"
#include "mechanism/kinematics.hpp"
#include "mesh/model.hpp"

namespace stiffmap::io {
namespace {

using mechanism::Variant;

compare::Settings defaults() { return settings(Config::defaults()); }

// Keyword blocks of a deck: the data lines after each line starting with `keyword`.
std::vector<std::string> block_lines(const std::string& deck, const std::string& keyword) {
  std::vector<std::string> out;
  std::istringstream in(deck);
  std::string l;
  bool on = false;
  while (std::getline(in, l)) {
    if (l.rfind("**", 0) == 0) continue;
    if (l.rfind("*", 0) == 0) {
      on = l.rfind(keyword, 0) == 0;
      continue;
    }
    if (on) out.push_back(l);
  }
  return out;
}

std::vector<double> numbers(const std::string& l) {
  std::vector<double> v;
  std::string s = l;
  for (char& c : s)
    if (c == ',') c = ' ';
  std::istringstream in(s);
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

struct Equation {
  std::vector<std::array<double, 3>> terms;  // node, dof, coefficient
};

std::vector<Equation> equations(const std::string& deck) {
  std::vector<Equation> out;
  const auto lines = block_lines(deck, "*EQUATION");
  for (std::size_t i = 0; i < lines.size();) {
    const int n = static_cast<int>(numbers(lines[i++])[0]);
    Equation e;
    while (static_cast<int>(e.terms.size()) < n) {
      const auto v = numbers(lines[i++]);
      for (std::size_t k = 0; k + 2 < v.size(); k += 3)
        e.terms.push_back({v[k], v[k + 1], v[k + 2]});
    }
    out.push_back(e);
  }
  return out;
}

TEST(Calculix, DeckHasTheMeshesBeamsNodesAndSteps) {
  const auto s = defaults();
  for (Variant v : {Variant::Passive, Variant::NoPassive}) {
    const CalculixExport e = calculix_deck_at(s, 0, 550, v);
    ASSERT_EQ(e.reason, mechanism::Reason::Reachable);
    const mechanism::Model mech(s.mech);
    mechanism::Data pose;
    ASSERT_EQ(mechanism::workspace_check(mech, pose, {0, 0.55, 0}), mechanism::Reason::Reachable);
    const mesh::Model fe(s.mech, s.fe);
    mesh::Data data;
    mesh::build_mesh(fe, data, pose, v);
    const fem::Model& f = data.mesh(v).fem_model();
    // The mesh's beams, plus one knot stub with the chain (the slider's coupler node).
    const std::size_t stubs = v == Variant::Passive ? 1 : 0;
    EXPECT_EQ(block_lines(e.deck.text, "*ELEMENT, TYPE=B31").size(), f.beams().size() + stubs);
    EXPECT_EQ(block_lines(e.deck.text, "*ELEMENT, TYPE=B31, ELSET=E_STUB").size(), stubs);
    EXPECT_GE(block_lines(e.deck.text, "*NODE").size(), static_cast<std::size_t>(f.num_nodes()));
    EXPECT_EQ(e.deck.node_B, data.mesh(v).node_B() + 1);
    EXPECT_EQ(e.deck.node_rotation > 0, v == Variant::Passive);
    EXPECT_EQ(e.deck.static_steps, v == Variant::Passive ? 4 : 3);
    EXPECT_NE(e.deck.text.find("*FREQUENCY\n6\n"), std::string::npos);
    // Rotary inertia of the platform as two halves of m5 on the rigid body (ccx 2.20 has no
    // *ROTARY INERTIA): the masses sum to m5 + nothing else.
    double mass = 0;
    for (const auto& l : block_lines(e.deck.text, "*MASS")) mass += numbers(l)[0];
    EXPECT_NEAR(mass, s.mech.link[5].mass, 1e-15);
  }
}

// Quirk 1 (docs/calculix.md): a DOF is the dependent term of one equation at most, never fixed
// by *BOUNDARY too, and no equation has a zero coefficient (ccx's cascade rejects it).
TEST(Calculix, EveryDependentDofOnceAndNeverFixed) {
  const auto s = defaults();
  for (double x : {-250.0, 0.0, 200.0}) {
    const CalculixExport e = calculix_deck_at(s, x, 600, Variant::Passive);
    std::set<std::pair<int, int>> dependent;
    for (const Equation& q : equations(e.deck.text)) {
      ASSERT_GE(q.terms.size(), 2u);
      for (const auto& t : q.terms) EXPECT_NE(t[2], 0.0);
      EXPECT_TRUE(dependent.insert({int(q.terms[0][0]), int(q.terms[0][1])}).second)
          << "node " << q.terms[0][0] << " dof " << q.terms[0][1] << " dependent twice";
    }
    std::set<std::pair<int, int>> fixed;
    for (const auto& l : block_lines(e.deck.text, "*BOUNDARY")) {
      const auto v = numbers(l);
      for (int d = int(v[1]); d <= int(v[2]); ++d) {
        EXPECT_TRUE(fixed.insert({int(v[0]), d}).second) << "fixed twice: " << l;
        EXPECT_FALSE(dependent.count({int(v[0]), d})) << "fixed and dependent: " << l;
      }
    }
  }
}

// Quirk 2: a rotation held on an expanded, inclined beam is its DOF 6 alone (a node's DOFs
// 1..6 in one *BOUNDARY line made ccx stop in its cascade at an inclined link 1).
TEST(Calculix, ClampedActuatorsHoldOnlyTheInPlaneRotation) {
  const CalculixExport e = calculix_deck_at(defaults(), 120, 600, Variant::Passive);
  for (const auto& l : block_lines(e.deck.text, "*BOUNDARY")) {
    const auto v = numbers(l);
    EXPECT_FALSE(v[1] <= 2 && v[2] >= 4) << "translations and rotations in one range: " << l;
  }
}

// Quirk 3: ccx ignores a beam node's rotation in *EQUATION unless the node is a knot, and makes
// knots only where beams meet at an angle. The slider's coupler node, whose r_z equals the
// platform's, gets a stub across the coupler, as long as the section is high (not a tiny one).
TEST(Calculix, TheSlidersRotationEquationHasAKnotStub) {
  const auto s = defaults();
  const CalculixExport e = calculix_deck_at(s, -120, 600, Variant::Passive);
  int rotation_terms = 0, knot = -1;
  for (const Equation& q : equations(e.deck.text))
    if (q.terms[0][1] == 6) {
      ++rotation_terms;
      knot = int(q.terms[0][0]);
      ASSERT_EQ(q.terms.size(), 2u);
      EXPECT_EQ(int(q.terms[1][0]), e.deck.node_rotation);
    }
  ASSERT_EQ(rotation_terms, 1);
  const auto stub = block_lines(e.deck.text, "*ELEMENT, TYPE=B31, ELSET=E_STUB");
  ASSERT_EQ(stub.size(), 1u);
  EXPECT_EQ(int(numbers(stub[0])[1]), knot);
  // The coupler is horizontal; its stub is as long as link 6's section is high.
  const int end = int(numbers(stub[0])[2]);
  std::map<int, std::vector<double>> xyz;
  for (const auto& l : block_lines(e.deck.text, "*NODE")) {
    const auto v = numbers(l);
    if (v.size() == 4) xyz[int(v[0])] = {v[1], v[2]};
  }
  const double h = std::sqrt(12 * s.mech.link[6].inertia / s.mech.link[6].area);
  EXPECT_NEAR(std::hypot(xyz[end][0] - xyz[knot][0], xyz[end][1] - xyz[knot][1]), h, 1e-12);
}

TEST(Calculix, WhatTheDeckCannotCarryIsRefusedWithTheKey) {
  auto s = defaults();
  s.fe.mass = fem::MassKind::Lumped;
  try {
    (void)calculix_deck_at(s, 0, 550, Variant::Passive);
    FAIL() << "lumped mass accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fe.mass"), std::string::npos) << e.what();
  }
  s = defaults();
  s.mech.actuator_stiffness = 1500;
  EXPECT_THROW((void)calculix_deck_at(s, 0, 550, Variant::Passive), std::invalid_argument);
  EXPECT_NE(calculix_deck_at(defaults(), 0, 2000, Variant::Passive).reason,
            mechanism::Reason::Reachable);
}

// --- ccx itself ---------------------------------------------------------------------------

struct CcxResult {
  std::vector<double> hz;
  std::vector<std::array<double, 3>> u_B;  // per printed block: B's (vx, vy, vz)
  std::vector<double> theta;               // per printed block: the rotation node's vx
  std::string log;
};

bool have_ccx() { return std::system("command -v ccx > /dev/null 2>&1") == 0; }

CcxResult run_ccx(const std::filesystem::path& dir, const CalculixDeck& deck) {
  write_file_atomically((dir / "pose.inp").string(), deck.text);
  const std::string cmd =
      "cd '" + dir.string() + "' && OMP_NUM_THREADS=1 ccx -i pose > ccx.log 2>&1";
  CcxResult r;
  const int rc = std::system(cmd.c_str());
  r.log = read_file((dir / "ccx.log").string());
  EXPECT_EQ(rc, 0) << r.log;
  std::ifstream in(dir / "pose.dat");
  std::string l;
  bool eig = false;
  while (std::getline(in, l)) {
    if (l.find("E I G E N V A L U E   O U T P U T") != std::string::npos) {
      eig = true;
      continue;
    }
    if (l.find("P A R T I C I P A T I O N") != std::string::npos) eig = false;
    const auto v = numbers(l);
    if (eig && v.size() == 5) r.hz.push_back(v[3]);
    if (!eig && v.size() == 4 && l.find("E") != std::string::npos) {
      if (int(v[0]) == deck.node_B) r.u_B.push_back({v[1], v[2], v[3]});
      if (int(v[0]) == deck.node_rotation) r.theta.push_back(v[1]);
    }
  }
  return r;
}

TEST(Calculix, CcxAgreesWithStiffmapsFeAtThreePoses) {
  if (!have_ccx())
    GTEST_SKIP() << "ccx (CalculiX) is not installed: scripts/install-deps installs calculix-ccx";
  char tmpl[] = "/tmp/stiffmap_ccx_XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::filesystem::path dir(tmpl);
  const auto s = defaults();
  struct Case {
    double x, y;
    Variant v;
  };
  for (const Case& c : {Case{0, 550, Variant::Passive}, Case{-250, 650, Variant::Passive},
                        Case{200, 470, Variant::Passive}, Case{0, 550, Variant::NoPassive}}) {
    SCOPED_TRACE(testing::Message() << "(" << c.x << ", " << c.y << ") mm, " << name(c.v));
    const CalculixExport e = calculix_deck_at(s, c.x, c.y, c.v);
    ASSERT_EQ(e.reason, mechanism::Reason::Reachable);
    const CcxResult r = run_ccx(dir, e.deck);

    const mechanism::Model mech(s.mech);
    mechanism::Data pose;
    ASSERT_EQ(mechanism::workspace_check(mech, pose, {c.x * 1e-3, c.y * 1e-3, 0}),
              mechanism::Reason::Reachable);
    mesh::Options o = s.fe;
    o.modes = 6;
    o.modes_below_hz = 0;
    const mesh::Model fe(s.mech, o);
    mesh::Data data;
    ASSERT_TRUE(mesh::evaluate(fe, data, pose, c.v).ok());
    const mesh::Result& ref = data.result(c.v);

    ASSERT_GE(r.hz.size(), 2u) << r.log;
    ASSERT_GE(r.u_B.size(), 1u) << r.log;
    const double f1 = r.hz[0] / ref.frequencies_hz[0] - 1;
    const double f2 = r.hz[1] / ref.frequencies_hz[1] - 1;
    const double dy = r.u_B[0][1] / ref.deflection.y() - 1;
    std::printf(
        "ccx vs stiffmap FE at (%g, %g) mm %s: f1 %.3f / %.3f Hz (%+.3f %%), f2 %.3f / "
        "%.3f Hz (%+.3f %%), dy %.4f / %.4f um (%+.3f %%)\n",
        c.x, c.y, name(c.v), r.hz[0], ref.frequencies_hz[0], 100 * f1, r.hz[1],
        ref.frequencies_hz[1], 100 * f2, 1e6 * r.u_B[0][1], 1e6 * ref.deflection.y(), 100 * dy);
    EXPECT_LT(std::abs(f1), 0.006);
    EXPECT_LT(std::abs(f2), 0.006);
    EXPECT_LT(std::abs(dy), 0.01);
    // The unit load cases: C_yy equals the deflection under the unit F_y load.
    if (r.u_B.size() >= 3) {
      EXPECT_NEAR(r.u_B[2][1], r.u_B[0][1], 1e-9 * std::abs(r.u_B[0][1]));
    }
    EXPECT_EQ(r.log.find("*ERROR"), std::string::npos) << r.log;
  }
  std::filesystem::remove_all(dir);
}

// The beam options go through the same generic code: a beam cursor makes B a beam node (its
// rotation a knot carrying the platform's rigid body and rotary inertia), a beam platform
// drops the point mass.
TEST(Calculix, CcxAgreesWithBeamCursorAndBeamPlatform) {
  if (!have_ccx())
    GTEST_SKIP() << "ccx (CalculiX) is not installed: scripts/install-deps installs calculix-ccx";
  char tmpl[] = "/tmp/stiffmap_ccx_XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const std::filesystem::path dir(tmpl);
  for (int option = 0; option < 2; ++option) {
    auto s = defaults();
    (option == 0 ? s.fe.cursor : s.fe.platform) = mesh::MemberModel::Beam;
    SCOPED_TRACE(option == 0 ? "fe.cursor = beam" : "fe.platform = beam");
    const CalculixExport e = calculix_deck_at(s, 0, 550, Variant::Passive);
    ASSERT_EQ(e.reason, mechanism::Reason::Reachable);
    const CcxResult r = run_ccx(dir, e.deck);
    const mechanism::Model mech(s.mech);
    mechanism::Data pose;
    ASSERT_EQ(mechanism::workspace_check(mech, pose, {0, 0.55, 0}), mechanism::Reason::Reachable);
    mesh::Options o = s.fe;
    o.modes = 6;
    o.modes_below_hz = 0;
    const mesh::Model fe(s.mech, o);
    mesh::Data data;
    ASSERT_TRUE(mesh::evaluate(fe, data, pose, Variant::Passive).ok());
    const mesh::Result& ref = data.result(Variant::Passive);
    ASSERT_GE(r.hz.size(), 2u) << r.log;
    ASSERT_GE(r.u_B.size(), 1u) << r.log;
    std::printf("ccx vs stiffmap FE, %s: f1 %.3f / %.3f Hz, f2 %.3f / %.3f Hz, dy %.4f / %.4f um\n",
                option == 0 ? "beam cursor" : "beam platform", r.hz[0], ref.frequencies_hz[0],
                r.hz[1], ref.frequencies_hz[1], 1e6 * r.u_B[0][1], 1e6 * ref.deflection.y());
    EXPECT_LT(std::abs(r.hz[0] / ref.frequencies_hz[0] - 1), 0.006);
    EXPECT_LT(std::abs(r.hz[1] / ref.frequencies_hz[1] - 1), 0.006);
    EXPECT_LT(std::abs(r.u_B[0][1] / ref.deflection.y() - 1), 0.01);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace stiffmap::io
