// The FE's estimate of its own discretisation error (compare/fe_error.hpp): the Richardson rule,
// the matching of modes across meshes, and the estimate against the true error of `converge`'s
// kind (the same pose at 64 elements a link).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "compare/evaluate.hpp"
#include "compare/fe_error.hpp"
#include "mechanism/table1.hpp"

namespace stiffmap::compare {
namespace {

TEST(FeError, RichardsonIsExactForAPureHToTheP) {
  const double exact = 35.0, c = 0.37, h = 0.01;
  for (int p : {2, 4}) {
    const double fine = exact + c * std::pow(h, p), coarse = exact + c * std::pow(2 * h, p);
    EXPECT_NEAR(richardson_rel(fine, coarse, p), (fine - exact) / fine, 1e-15);
  }
  EXPECT_TRUE(std::isnan(richardson_rel(1.0, std::nan(""), 4)));
}

TEST(FeError, ModesAreMatchedByWhereTheirEnergyIsNotByIndex) {
  // Two global modes (platform) and a local one (link 2) whose order swaps on the coarse mesh.
  Eigen::MatrixXd fine(3, 3), coarse(3, 3);
  fine.col(0) << 0.1, 0.0, 0.9;    // global
  fine.col(1) << 0.95, 0.0, 0.05;  // local: link
  fine.col(2) << 0.15, 0.05, 0.8;  // global
  coarse.col(0) << 0.1, 0.0, 0.9;
  coarse.col(1) << 0.15, 0.05, 0.8;
  coarse.col(2) << 0.95, 0.0, 0.05;
  const auto m = match_modes(fine, {30, 40, 45}, coarse, {30.1, 45.2, 48});
  EXPECT_EQ(m, (std::vector<int>{0, 2, 1}));
  Eigen::MatrixXd other(3, 1);
  other.col(0) << 0, 1, 0;  // nothing like any fine mode
  EXPECT_EQ(match_modes(fine, {30, 40, 45}, other, {30}), (std::vector<int>{-1, -1, -1}));
}

TEST(FeError, TheObservedOrderIsUsedWithinItsBandElseTheElements) {
  const double exact = 35.0, c = 0.37, h = 0.01;
  const auto q = [&](double p, double hh) { return exact + c * std::pow(hh, p); };
  for (double p : {2.5, 3.3, 4.0})
    EXPECT_NEAR(estimated_order(q(p, h), q(p, 2 * h), q(p, 4 * h), 4), p, 1e-6) << p;
  EXPECT_EQ(estimated_order(q(1.5, h), q(1.5, 2 * h), q(1.5, 4 * h), 4), 4) << "below order / 2";
  EXPECT_EQ(estimated_order(q(5.0, h), q(5.0, 2 * h), q(5.0, 4 * h), 4), 4) << "above the order";
  EXPECT_EQ(estimated_order(35.0, 35.1, 35.05, 4), 4) << "the differences change sign";
  EXPECT_EQ(estimated_order(35.0, 35.0, 35.1, 4), 4) << "no difference: round-off";
  EXPECT_EQ(estimated_order(35.0, 35.1, std::nan(""), 4), 4);
  // With the observed order the estimate is exact for a pure h^p.
  const double p = 3.4;
  EXPECT_NEAR(
      richardson_rel(q(p, h), q(p, 2 * h), estimated_order(q(p, h), q(p, 2 * h), q(p, 4 * h), 4)),
      (q(p, h) - exact) / q(p, h), 1e-12);
}

// A half-mesh solve that is not certified gives no estimate; a quarter-mesh one that is not
// certified leaves the element's order.
TEST(FeError, AnUncertifiedHalfMeshSolveGivesNoEstimate) {
  mesh::Result fine, half, quarter;
  Eigen::MatrixXd energy(3, 2);
  energy.col(0) << 0.1, 0.0, 0.9;
  energy.col(1) << 0.95, 0.0, 0.05;
  fine.frequencies_hz = {30.0, 40.0};
  half.frequencies_hz = {30.3, 40.4};
  quarter.frequencies_hz = {33.3, 44.4};  // observed order log2(3.0 / 0.3) = 3.32
  fine.member_energy = half.member_energy = quarter.member_energy = energy;
  fine.deflection = half.deflection = quarter.deflection = Eigen::Vector3d(1e-6, 1e-5, 0);
  for (auto* r : {&fine, &half, &quarter}) r->certificate.status = fem::Certification::Certified;
  const auto certified = estimate_discretisation_error(fine, half, &quarter, 4, 0.1);
  const double p = std::log2(3.0 / 0.3);
  EXPECT_NEAR(certified.frequency_rel[0], 0.3 / (std::pow(2.0, p) - 1) / 30.0, 1e-12);
  EXPECT_TRUE(std::isfinite(certified.deflection_rel));

  quarter.certificate.status = fem::Certification::CountMismatch;
  const auto element_order = estimate_discretisation_error(fine, half, &quarter, 4, 0.1);
  EXPECT_NEAR(element_order.frequency_rel[0], 0.3 / 15 / 30.0, 1e-12);
  EXPECT_NEAR(element_order.frequency_rel[1], 0.4 / 15 / 40.0, 1e-12);

  half.certificate.status = fem::Certification::Residual;
  const auto none = estimate_discretisation_error(fine, half, &quarter, 4, 0.1);
  ASSERT_EQ(none.frequency_rel.size(), 2u);
  for (double e : none.frequency_rel) EXPECT_TRUE(std::isnan(e));
  EXPECT_TRUE(std::isnan(none.deflection_rel));
  half.certificate.status = fem::Certification::Certified;
  half.status = fem::Status{fem::StatusCode::NotPositiveDefinite, "indefinite"};
  EXPECT_TRUE(
      std::isnan(estimate_discretisation_error(fine, half, nullptr, 4, 0.1).frequency_rel[0]));
}

// At 8 elements a link the estimate (from 4 and 2 elements) is within a factor 2 of the true error
// against 64 elements, for every mode it gives an estimate of (the modes paired with lumped f1,
// f2, f3 among them), at `stiffmap converge`'s default poses (5 x 5 over the map's region), both
// variants, fe.modes = "auto" as in the map. With the element's order alone (p = 4) the global
// f2 was underestimated to 0.476-0.499 at y = 600-650 mm (pre-asymptotic between 4 and 8
// elements: observed orders 3.2-3.9).
TEST(FeError, EstimateIsWithinAFactorTwoOfTheErrorAgainst64Elements) {
  Settings s;
  s.mech = mechanism::table1();
  s.fe_modes_auto = true;
  Selection sel;
  sel.lumped = false;
  sel.fe_error = true;
  Evaluator coarse(s, sel);
  Settings fine_settings = s;
  fine_settings.fe.elements_per_link = 64;
  Selection plain = sel;
  plain.fe_error = false;
  Evaluator reference(fine_settings, plain);
  int checked = 0, paired = 0;
  double lo = 1e9, hi = 0;
  for (double y : {450.0, 500.0, 550.0, 600.0, 650.0})
    for (double x : {-250.0, -125.0, 0.0, 125.0, 250.0}) {
      const PoseRecord p = coarse.record(x, y);
      const PoseRecord r = reference.record(x, y);
      for (const Variant v : kVariants) {
        const auto& a = p.at(ModelKind::Fe, v);
        const auto& b = r.at(ModelKind::Fe, v);
        ASSERT_TRUE(a.computed && b.computed) << x << ", " << y;
        const auto match =
            match_modes(a.member_energy, a.frequencies_hz, b.member_energy, b.frequencies_hz);
        for (std::size_t j = 0; j < a.frequencies_hz.size(); ++j) {
          if (match[j] < 0 || std::isnan(a.frequency_disc_rel[j])) continue;
          const double f64 = b.frequencies_hz[match[j]];
          const double truth = (a.frequencies_hz[j] - f64) / f64;
          const double ratio = a.frequency_disc_rel[j] / truth;
          EXPECT_GT(ratio, 0.5) << x << ", " << y << " " << name(v) << " mode " << j + 1;
          EXPECT_LT(ratio, 2.0) << x << ", " << y << " " << name(v) << " mode " << j + 1;
          lo = std::min(lo, ratio);
          hi = std::max(hi, ratio);
          ++checked;
          for (int m : a.matched_to_lumped) paired += m == static_cast<int>(j);
        }
      }
    }
  std::printf("%d modes (%d paired with a lumped mode): ratio estimate / true error %.3f-%.3f\n",
              checked, paired, lo, hi);
  EXPECT_GE(checked, 250);
  EXPECT_GE(paired, 121) << "converge's f1, f2 (and f3 where it pairs) at every pose";
}

}  // namespace
}  // namespace stiffmap::compare
