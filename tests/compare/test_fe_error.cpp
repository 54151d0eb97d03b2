// The FE's estimate of its own discretisation error (compare/fe_error.hpp): the Richardson rule,
// the matching of modes across meshes, and the estimate against the true error of `converge`'s
// kind (the same pose at 64 elements a link).
#include <gtest/gtest.h>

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

// At 8 elements a link the estimate from the 4-element mesh is within a factor 2 of the true
// error against 64 elements, for the modes it gives an estimate of, at poses across the region.
TEST(FeError, EstimateIsWithinAFactorTwoOfTheErrorAgainst64Elements) {
  Settings s;
  s.mech = mechanism::table1();
  Selection sel;
  sel.lumped = false;
  sel.fe_error = true;
  Evaluator coarse(s, sel);
  Settings fine_settings = s;
  fine_settings.fe.elements_per_link = 64;
  fine_settings.fe.modes = 8;
  Selection plain = sel;
  plain.fe_error = false;
  Evaluator reference(fine_settings, plain);
  int checked = 0;
  for (const auto& [x, y] :
       {std::pair{0.0, 550.0}, {-159.4, 543.3}, {200.0, 470.0}, {-250.0, 650.0}}) {
    const PoseRecord p = coarse.record(x, y);
    const PoseRecord r = reference.record(x, y);
    for (const Variant v : kVariants) {
      const auto& a = p.at(ModelKind::Fe, v);
      const auto& b = r.at(ModelKind::Fe, v);
      ASSERT_TRUE(a.computed && b.computed);
      const auto match =
          match_modes(a.member_energy, a.frequencies_hz, b.member_energy, b.frequencies_hz);
      for (std::size_t j = 0; j < a.frequencies_hz.size(); ++j) {
        if (match[j] < 0 || std::isnan(a.frequency_disc_rel[j])) continue;
        const double f64 = b.frequencies_hz[match[j]];
        const double truth = (a.frequencies_hz[j] - f64) / f64;
        const double ratio = a.frequency_disc_rel[j] / truth;
        std::printf("(%g, %g) %s mode %zu: estimate %.3e, true %.3e, ratio %.3f\n", x, y, name(v),
                    j + 1, a.frequency_disc_rel[j], truth, ratio);
        EXPECT_GT(ratio, 0.5) << x << ", " << y << " mode " << j + 1;
        EXPECT_LT(ratio, 2.0) << x << ", " << y << " mode " << j + 1;
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 30);
}

}  // namespace
}  // namespace stiffmap::compare
