#pragma once

#include <cmath>
#include <functional>
#include <numbers>

#include "fem/model.hpp"

namespace stiffmap::fem::test {

// Steel strip 10 mm x 10 mm, 1 m long: slender (L / r = 346), so the lowest axial mode lies
// far above the bending modes the tests look at.
inline Section steel(double h = 0.01, double b = 0.01) {
  Section s;
  s.E = 210e9;
  s.nu = 0.3;
  s.A = b * h;
  s.I = b * h * h * h / 12.0;
  s.rho = 7850.0;
  return s;
}

enum class Support { Free, Clamped, Pinned, Roller };

// Straight beam of n elements from the origin at angle alpha; node i at distance i L / n.
inline Model straight_beam(int n, double L, double alpha, const Section& s, Support left,
                           Support right, BeamTheory theory = BeamTheory::EulerBernoulli) {
  Model m;
  const int sec = m.add_section(s);
  for (int i = 0; i <= n; ++i) {
    const double x = L * i / n;
    m.add_node(x * std::cos(alpha), x * std::sin(alpha));
  }
  for (int i = 0; i < n; ++i) m.add_beam(i, i + 1, sec, theory);
  auto support = [&](int node, Support k) {
    if (k == Support::Clamped) m.fix_node(node);
    if (k == Support::Pinned) m.fix_translations(node);
    // Roller: transverse translation held; only used axis-aligned (alpha = 0).
    if (k == Support::Roller) m.fix(node, Dof::Uy);
  };
  support(0, left);
  support(n, right);
  return m;
}

// Roots of f on successive brackets by bisection then Newton to full double precision.
inline double newton_root(const std::function<double(double)>& f,
                          const std::function<double(double)>& df, double lo, double hi) {
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if ((f(lo) < 0.0) == (f(mid) < 0.0))
      lo = mid;
    else
      hi = mid;
  }
  double x = 0.5 * (lo + hi);
  for (int i = 0; i < 5; ++i) x -= f(x) / df(x);
  return x;
}

// k-th positive root (k = 1, 2, ...) of cos(b) cosh(b) = sign: -1 cantilever, +1 free-free,
// solved as cos(b) - sign / cosh(b) = 0 (bounded, one root per bracket).
inline double beam_root(int k, double sign) {
  auto f = [sign](double b) { return std::cos(b) - sign / std::cosh(b); };
  auto df = [sign](double b) { return -std::sin(b) + sign * std::tanh(b) / std::cosh(b); };
  const double pi = std::numbers::pi;
  const double c = sign < 0 ? (k - 0.5) * pi : (k + 0.5) * pi;
  return newton_root(f, df, c - 0.45 * pi, c + 0.45 * pi);
}

}  // namespace stiffmap::fem::test
