#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "lumped/model.hpp"

namespace stiffmap::lumped {
namespace {

using mechanism::Vec2;

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Rotational compliance of the passive chain under a moment M on the coupler at C6, by
// virtual work: coupler statics from the joint coordinates, then the strain energy of the
// two two-force cranks and of the coupler (axial + bending, integrated numerically).
double chain_compliance(const mechanism::Params& p, const mechanism::Data& d) {
  const auto& j = d.joints;
  const double E = p.E, A6 = p.link[6].area, I6 = p.link[6].inertia;
  const Vec2 d7 = (j.C7 - j.P7).normalized(), d8 = (j.C8 - j.P8).normalized();
  const double M = 1;
  // Unknowns: crank tensions T7, T8 (force on the coupler -T d) and the slider's force H
  // normal to the cursor (along x at theta = 0).
  Eigen::Matrix3d A;
  A << -d7.x(), -d8.x(), 1, -d7.y(), -d8.y(), 0, cross(j.C7 - j.C6, -d7), cross(j.C8 - j.C6, -d8),
      0;
  const Eigen::Vector3d t = A.partialPivLu().solve(Eigen::Vector3d(0, 0, -M));
  const double T7 = t(0), T8 = t(1);
  double U = 0.5 * T7 * T7 * p.link[7].length / (E * p.link[7].area) +
             0.5 * T8 * T8 * p.link[8].length / (E * p.link[8].area);
  const Vec2 F7 = -T7 * d7, H(t(2), 0);
  const double len = (j.C8 - j.C7).norm();
  const Vec2 ax = (j.C8 - j.C7) / len;
  const int n = 20000;  // midpoint rule, each half separately (kink at C6)
  for (int half = 0; half < 2; ++half)
    for (int i = 0; i < n; ++i) {
      const double s = (half + (i + 0.5) / n) * len / 2;
      const Vec2 X = j.C7 + s * ax;
      // Resultants of the loads on the part [C7, X] of the coupler.
      Vec2 F = F7;
      double Mb = cross(j.C7 - X, F7);
      if (half == 1) {
        F += H;
        Mb += cross(j.C6 - X, H) + M;
      }
      const double N = F.dot(ax);
      U += (0.5 * N * N / (E * A6) + 0.5 * Mb * Mb / (E * I6)) * (len / 2) / n;
    }
  return 2 * U / (M * M);
}

TEST(K7, EqualsVirtualWorkOnThePassiveChain) {
  const mechanism::Params p = mechanism::table1();
  const Model model(p);
  Data d;
  for (double x : {0.0, 0.1, -0.17, 0.3})
    for (double y : {0.5, 0.6}) {
      if (evaluate(model, d, {x, y, 0}) != mechanism::Reason::Reachable) continue;
      const double c = chain_compliance(p, d.mech);
      EXPECT_NEAR(1 / d.k7, c, 1e-8 * c) << x << " " << y;
      EXPECT_EQ(d.passive.kq(6), d.k7);
    }
}

TEST(K7, DependsOnTheCrankAngleOnly) {
  const Model model(mechanism::table1());
  Data a, b;
  ASSERT_EQ(evaluate(model, a, {0.1, 0.5, 0}), mechanism::Reason::Reachable);
  ASSERT_EQ(evaluate(model, b, {0.1, 0.62, 0}), mechanism::Reason::Reachable);
  EXPECT_NEAR(a.k7, b.k7, 1e-12 * a.k7);
  ASSERT_EQ(evaluate(model, b, {0.2, 0.62, 0}), mechanism::Reason::Reachable);
  EXPECT_LT(b.k7, a.k7);  // cranks further from vertical: softer
}

}  // namespace
}  // namespace stiffmap::lumped
