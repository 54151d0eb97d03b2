#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "common.hpp"
#include "fem/eigen_solver.hpp"
#include "long_double.hpp"

namespace stiffmap::mesh {
namespace {

using test::compliance_error;
using test::LongDouble;

// The poses of issue 11 (the first the worst of the 64-element round-off before the remedy).
const mechanism::Pose kPoses[] = {{-0.1594, 0.5433, 0}, {0, 0.55, 0}};

struct Solved {
  Eigen::MatrixXd compliance;  // at B, N x N
  long double f1, f2;          // Hz
};

// The FE's discrete problem at a variant solved in long double: `natural` with the reference's
// refinement in natural form, otherwise its assembled K_r only.
Solved reference(const Mesh& m, Variant v, bool natural) {
  const int N = v == Variant::Passive ? 3 : 2;
  const fem::Model& f = m.fem_model();
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(f.num_dofs(), N);
  for (int c = 0; c < N; ++c) F(f.dof(m.node_B(), static_cast<fem::Dof>(c)), c) = 1;
  const LongDouble ld(f, m.system(), natural);
  const int dB = f.dof(m.node_B(), fem::Dof::Ux);
  const auto hz = [](long double lambda) {
    return std::sqrt(lambda) / (2 * std::numbers::pi_v<long double>);
  };
  return {ld.displacements(F).block(dB, 0, N, N).cast<double>(),
          hz(ld.eigenvalue(m.modes().shapes.col(0))), hz(ld.eigenvalue(m.modes().shapes.col(1)))};
}

Eigen::MatrixXd lumped_compliance(const test::Case& c, Variant v) {
  if (v == Variant::Passive) return c.lumped.passive.compliance;
  return c.lumped.no_passive.compliance;
}

double rel(double a, long double b) { return static_cast<double>(std::abs((a - b) / b)); }

// Issue 11, item 3: at 64 elements a link f1 (and f2) within 5e-9 of the long-double solution
// of the same discrete problem, the compliance at B within 1e-9. Before the natural-form
// refinement: f1 4.9e-8, compliance 9.8e-8 (chain, first pose); measured after: <= 2e-13.
TEST(Precision, SixtyFourElementsALinkEqualTheLongDoubleSolution) {
  Options o;
  o.elements_per_link = 64;
  const Model model(mechanism::table1(), o);
  test::Case data;
  for (const mechanism::Pose& pose : kPoses) {
    ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const Result& r = data.result(v);
      ASSERT_TRUE(r.status.ok()) << r.status.message;
      EXPECT_TRUE(r.certificate.certified()) << r.certificate.reason();
      const int N = v == Variant::Passive ? 3 : 2;
      const Solved exact = reference(data.mesh(v), v, true);
      const double e1 = rel(r.frequencies_hz[0], exact.f1), e2 = rel(r.frequencies_hz[1], exact.f2);
      const double ec = compliance_error(r.compliance.topLeftCorner(N, N), exact.compliance);
      EXPECT_LE(e1, 5e-9) << pose.x << " " << name(v);
      EXPECT_LE(e2, 5e-9) << pose.x << " " << name(v);
      EXPECT_LE(ec, 1e-9) << pose.x << " " << name(v);
      // The reference's natural form is the assembled K: without it the long-double solve
      // differs by its own round-off only (measured <= 1.6e-11 on f1, 9e-12 on the compliance).
      const Solved plain = reference(data.mesh(v), v, false);
      EXPECT_LE(rel(static_cast<double>(plain.f1), exact.f1), 1e-10);
      EXPECT_LE(compliance_error(plain.compliance, exact.compliance), 1e-10);
      std::printf("[precision] (%g, %g) mm %s, 64 el/link: f1 %.1e, f2 %.1e, compliance %.1e\n",
                  pose.x * 1e3, pose.y * 1e3, name(v), e1, e2, ec);
    }
  }
}

// Without the refinement (Options::refine = false) the same comparison shows the round-off of
// the double K_r that issue 11 measured: the reference sees it, the remedy removes it.
TEST(Precision, WithoutTheRefinementTheRoundOffOfKrShows) {
  Options o;
  o.elements_per_link = 64;
  o.refine = false;
  const Model model(mechanism::table1(), o);
  test::Case data;
  ASSERT_EQ(test::evaluate(model, data, kPoses[0]), mechanism::Reason::Reachable);
  const Result& r = data.result(Variant::Passive);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  const Solved exact = reference(data.mesh(Variant::Passive), Variant::Passive, true);
  const double e1 = rel(r.frequencies_hz[0], exact.f1);
  const double ec = compliance_error(r.compliance, exact.compliance);
  EXPECT_GT(e1, 1e-8);
  EXPECT_GT(ec, 1e-8);
  EXPECT_GT(compliance_error(r.compliance, data.lumped.passive.compliance), 1e-8);
  std::printf("[precision] unrefined, 64 el/link, chain: f1 %.1e, compliance %.1e\n", e1, ec);
}

// MODEL.md's identity C_FE = K_x^-1 (rigid cursor and platform, EB) at every mesh of issue 11;
// before the refinement it was 9.8e-8 at 64 el/link and 9.0e-9 at 32 (chain, first pose).
TEST(Precision, ComplianceIdentityFromOneToSixtyFourElementsALink) {
  for (int n : {1, 2, 4, 8, 16, 32, 64}) {
    Options o;
    o.elements_per_link = n;
    const Model model(mechanism::table1(), o);
    test::Case data;
    double worst = 0;
    for (const mechanism::Pose& pose : kPoses) {
      ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
      for (Variant v : {Variant::Passive, Variant::NoPassive}) {
        const Result& r = data.result(v);
        ASSERT_TRUE(r.status.ok()) << r.status.message;
        const int N = v == Variant::Passive ? 3 : 2;
        const double e =
            compliance_error(r.compliance.topLeftCorner(N, N), lumped_compliance(data, v));
        EXPECT_LE(e, 1e-12) << n << " " << pose.x << " " << name(v);
        worst = std::max(worst, e);
      }
    }
    std::printf("[precision] identity at %d el/link: %.1e\n", n, worst);
  }
}

// The table of docs/fem.md, "Precision" (STIFFMAP_MEASURE=1 build/tests/test_mesh
// --gtest_filter=Precision.Table; STIFFMAP_UNREFINED=1 for Options::refine = false): errors
// against the long-double solution in natural form.
TEST(Precision, Table) {
  if (!std::getenv("STIFFMAP_MEASURE")) GTEST_SKIP() << "set STIFFMAP_MEASURE=1";
  const bool dense = std::getenv("STIFFMAP_DENSE") != nullptr;
  for (const mechanism::Pose& pose : kPoses) {
    for (int n : {1, 2, 4, 8, 16, 32, 64}) {
      Options o;
      o.elements_per_link = n;
      o.refine = std::getenv("STIFFMAP_UNREFINED") == nullptr;
      const Model model(mechanism::table1(), o);
      test::Case data;
      ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
      for (Variant v : {Variant::Passive, Variant::NoPassive}) {
        const Mesh& m = data.mesh(v);
        const Result& r = data.result(v);
        const int N = v == Variant::Passive ? 3 : 2;
        const Solved exact = reference(m, v, true), plain = reference(m, v, false);
        double fdense = NAN;
        if (dense) {
          fem::Modes dm;
          (void)fem::solve_dense_eigen(m.system().Kr(), m.system().Mr(), 1, dm);
          fdense = std::sqrt(dm.eigenvalues(0)) / (2 * std::numbers::pi);
        }
        std::printf(
            "(%6.1f, %5.1f) %-10s %2d el %4d dof | f1: fe %.1e plain-ld %.1e dense %.1e | C: fe "
            "%.1e plain-ld %.1e | identity: fe %.1e ld %.1e | static res %.1e mode res %.1e\n",
            pose.x * 1e3, pose.y * 1e3, name(v), n, r.dofs, rel(r.frequencies_hz[0], exact.f1),
            rel(static_cast<double>(plain.f1), exact.f1), rel(fdense, exact.f1),
            compliance_error(r.compliance.topLeftCorner(N, N), exact.compliance),
            compliance_error(plain.compliance, exact.compliance),
            compliance_error(r.compliance.topLeftCorner(N, N), lumped_compliance(data, v)),
            compliance_error(exact.compliance, lumped_compliance(data, v)),
            r.certificate.static_residual, r.certificate.mode_residual);
      }
    }
  }
}

}  // namespace
}  // namespace stiffmap::mesh
