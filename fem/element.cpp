#include "fem/element.hpp"

#include <cmath>

#include "fem/status.hpp"

namespace stiffmap::fem {

const char* to_string(StatusCode code) {
  switch (code) {
    case StatusCode::Ok:
      return "ok";
    case StatusCode::Mechanism:
      return "mechanism";
    case StatusCode::NotPositiveDefinite:
      return "not positive definite";
    case StatusCode::NoConvergence:
      return "no convergence";
    case StatusCode::NumericalIssue:
      return "numerical issue";
    case StatusCode::InvalidArgument:
      return "invalid argument";
  }
  return "unknown";
}

double shear_parameter(const Section& s, double L, BeamTheory theory) {
  if (theory == BeamTheory::EulerBernoulli) return 0.0;
  return 12.0 * s.E * s.I / (s.kappa * s.G() * s.A * L * L);
}

Matrix6 local_stiffness(const Section& s, double L, BeamTheory theory) {
  const double phi = shear_parameter(s, L, theory);
  const double ea = s.E * s.A / L;
  const double c = s.E * s.I / ((1.0 + phi) * L * L * L);
  const double L2 = L * L;
  Matrix6 k = Matrix6::Zero();
  k(0, 0) = k(3, 3) = ea;
  k(0, 3) = k(3, 0) = -ea;
  const int b[4] = {1, 2, 4, 5};
  const double kb[4][4] = {{12.0, 6.0 * L, -12.0, 6.0 * L},
                           {6.0 * L, (4.0 + phi) * L2, -6.0 * L, (2.0 - phi) * L2},
                           {-12.0, -6.0 * L, 12.0, -6.0 * L},
                           {6.0 * L, (2.0 - phi) * L2, -6.0 * L, (4.0 + phi) * L2}};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) k(b[i], b[j]) = c * kb[i][j];
  return k;
}

Matrix6 local_mass(const Section& s, double L, BeamTheory theory, MassKind kind) {
  const double m = s.rho * s.A * L;
  const double jr = s.rotary_inertia ? s.rho * s.I : 0.0;
  Matrix6 mm = Matrix6::Zero();
  if (kind == MassKind::Lumped) {
    // HRZ lumping of the cubic element: translations m/2, rotation m L^2 / 78.
    mm(0, 0) = mm(1, 1) = mm(3, 3) = mm(4, 4) = 0.5 * m;
    mm(2, 2) = mm(5, 5) = m * L * L / 78.0 + 0.5 * jr * L;
    return mm;
  }
  mm(0, 0) = mm(3, 3) = m / 3.0;
  mm(0, 3) = mm(3, 0) = m / 6.0;
  const double p = shear_parameter(s, L, theory);
  const double p2 = p * p;
  const double d = (1.0 + p) * (1.0 + p);
  // Przemieniecki's consistent mass of the shear-deformable cubic element (Phi = 0: the
  // classical 156/22/54/13/4/3 matrix): translational part, then rotary inertia.
  const double t11 = 13.0 / 35.0 + 7.0 / 10.0 * p + p2 / 3.0;
  const double t12 = (11.0 / 210.0 + 11.0 / 120.0 * p + p2 / 24.0) * L;
  const double t13 = 9.0 / 70.0 + 3.0 / 10.0 * p + p2 / 6.0;
  const double t14 = -(13.0 / 420.0 + 3.0 / 40.0 * p + p2 / 24.0) * L;
  const double t22 = (1.0 / 105.0 + p / 60.0 + p2 / 120.0) * L * L;
  const double t24 = -(1.0 / 140.0 + p / 60.0 + p2 / 120.0) * L * L;
  const double mt[4][4] = {
      {t11, t12, t13, t14}, {t12, t22, -t14, t24}, {t13, -t14, t11, -t12}, {t14, t24, -t12, t22}};
  const double r11 = 6.0 / 5.0;
  const double r12 = (1.0 / 10.0 - p / 2.0) * L;
  const double r22 = (2.0 / 15.0 + p / 6.0 + p2 / 3.0) * L * L;
  const double r24 = (-1.0 / 30.0 - p / 6.0 + p2 / 6.0) * L * L;
  const double mr[4][4] = {
      {r11, r12, -r11, r12}, {r12, r22, -r12, r24}, {-r11, -r12, r11, -r12}, {r12, r24, -r12, r22}};
  const int b[4] = {1, 2, 4, 5};
  const double ct = m / d;
  const double cr = jr / (L * d);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) mm(b[i], b[j]) = ct * mt[i][j] + cr * mr[i][j];
  return mm;
}

Matrix6 rotation(double c, double s) {
  Matrix6 r = Matrix6::Zero();
  for (int n = 0; n < 2; ++n) {
    const int o = 3 * n;
    r(o, o) = c;
    r(o, o + 1) = s;
    r(o + 1, o) = -s;
    r(o + 1, o + 1) = c;
    r(o + 2, o + 2) = 1.0;
  }
  return r;
}

namespace {

// A <- R^T A R for the block-diagonal rotation R, using only its 2x2 translational blocks:
// ~100 flops instead of two dense 6x6 products.
void rotate_in_place(Matrix6& A, double c, double s) {
  for (int o : {0, 3}) {
    for (int i = 0; i < 6; ++i) {  // columns: A R
      const double ax = A(i, o), ay = A(i, o + 1);
      A(i, o) = c * ax - s * ay;
      A(i, o + 1) = s * ax + c * ay;
    }
    for (int j = 0; j < 6; ++j) {  // rows: R^T (A R)
      const double ax = A(o, j), ay = A(o + 1, j);
      A(o, j) = c * ax - s * ay;
      A(o + 1, j) = s * ax + c * ay;
    }
  }
}

}  // namespace

void beam_matrices(const Section& s, BeamTheory theory, MassKind kind, double x1, double y1,
                   double x2, double y2, Matrix6& K, Matrix6& M) {
  const double dx = x2 - x1;
  const double dy = y2 - y1;
  const double L = std::hypot(dx, dy);
  if (!(L > 0.0)) throw ModelError("beam element of zero length");
  K = local_stiffness(s, L, theory);
  M = local_mass(s, L, theory, kind);
  rotate_in_place(K, dx / L, dy / L);
  rotate_in_place(M, dx / L, dy / L);
}

}  // namespace stiffmap::fem
