#include "lumped/model.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

namespace stiffmap::lumped {
namespace {

using mechanism::Vec2;

// What both variants share at a pose: the limbs' rows of J_x and J_qext, J_x's (x_B, y_B) block
// inverted, J' and the rows of J in x_B and y_B, the links' velocities in x_B and y_B, and the
// actuators' compliance and links 1-5's inertia in x_B and y_B (J_x's chain row and column do not
// change that block's inverse: [[A, b], [0, 1]]^-1 = [[A^-1, -A^-1 b], [0, 1]]).
struct Shared {
  Vec2 ep, u2, u4;
  double jq[6];                      // J_qext (0,0), (0,2), (0,4), (1,1), (1,3), (1,5)
  double inv[2][2];                  // of J_x's (x_B, y_B) block
  double invdet;                     // 1 / det of that block
  double jp[2][6];                   // J' rows x_B, y_B over q1..L4
  double J[2][2];                    // J rows q1, q2 in x_B, y_B
  double C[2][6][3];                 // [x_B, y_B][link 1-5][v_x, v_y, omega_z]
  double compliance_terms[2][2][6];  // of q1..L4 to the compliance, before symmetrisation
  double compliance[2][2];           // the sum of the first three
  double mass[2][2];                 // of links 1-5, before symmetrisation
};

// Entry (a, b) of a link's C^T diag(m, m, I) C from its columns a and b, in the order of the
// Eigen product it replaces, so that the results stay Eigen's to the bit.
double inertia(const double (&a)[3], const double (&b)[3], double m, double I) {
  return (a[0] * m) * b[0] + (a[1] * m) * b[1] + (a[2] * I) * b[2];
}

// Column c of C_x1..C_x5 (out[1..5]): J1, J2 are J's rows q1, q2 at c; vB, vB1, vB2 the
// velocities of B, B1, B2 per unit rate of pose coordinate c.
void link_column(const mechanism::Model& m, const mechanism::Data& md, const Shared& s, double J1,
                 double J2, const Vec2& vB, const Vec2& vB1, const Vec2& vB2, double (*out)[3]) {
  const Vec2 vA1 = J1 * Vec2(m.L1 * -md.s1, m.L1 * md.c1);
  const Vec2 vA2 = J2 * Vec2(m.L3 * md.s2, m.L3 * md.c2);
  const auto top = [&](double(&o)[3], double a, const Vec2& v, double b, const Vec2& w) {
    o[0] = a * v.x() + b * w.x();
    o[1] = a * v.y() + b * w.y();
  };
  const double a1 = m.r[1] / m.L1, a3 = m.r[3] / m.L3;
  out[1][0] = a1 * vA1.x();
  out[1][1] = a1 * vA1.y();
  out[1][2] = J1;
  top(out[2], 1 - m.r[2] / m.L2, vA1, m.r[2] / m.L2, vB1);
  const Vec2 w2 = vB1 - vA1, w4 = vB2 - vA2;
  out[2][2] = (-s.u2.y() * w2.x() + s.u2.x() * w2.y()) / (m.L2 * m.L2);
  out[3][0] = a3 * vA2.x();
  out[3][1] = a3 * vA2.y();
  out[3][2] = -J2;
  top(out[4], 1 - m.r[4] / m.L4, vA2, m.r[4] / m.L4, vB2);
  out[4][2] = (-s.u4.y() * w4.x() + s.u4.x() * w4.y()) / (m.L4 * m.L4);
  out[5][0] = vB.x();
  out[5][1] = vB.y();
  out[5][2] = 0;
}

void share(const Model& model, const mechanism::Data& md, Shared& s) {
  const mechanism::Model& m = model.mech;
  const mechanism::Joints& j = md.joints;
  const double s1 = md.s1, c1 = md.c1, s2 = md.s2, c2 = md.c2;
  s.ep = Vec2(-md.sth, md.cth);
  s.u2 = j.B1 - j.A1;
  s.u4 = j.B2 - j.A2;
  const Vec2 &u2 = s.u2, &u4 = s.u4;
  const double a00 = 2 * u2.x(), a01 = 2 * u2.y(), a10 = 2 * u4.x(), a11 = 2 * u4.y();
  s.jq[0] = 2 * m.L1 * u2.dot(Vec2(-s1, c1));
  s.jq[1] = 2 * u2.dot(Vec2(c1, s1));
  s.jq[2] = 2 * m.L2;
  s.jq[3] = 2 * m.L3 * u4.dot(Vec2(s2, c2));
  s.jq[4] = 2 * u4.dot(Vec2(-c2, s2));
  s.jq[5] = 2 * m.L4;
  s.invdet = 1 / (a00 * a11 - a10 * a01);
  s.inv[0][0] = a11 * s.invdet;
  s.inv[1][0] = -a10 * s.invdet;
  s.inv[0][1] = -a01 * s.invdet;
  s.inv[1][1] = a00 * s.invdet;
  for (int r = 0; r < 2; ++r)
    for (int q = 0; q < 6; ++q) s.jp[r][q] = s.inv[r][q % 2] * s.jq[q % 2 == 0 ? q / 2 : 3 + q / 2];
  s.J[0][0] = a00 / s.jq[0];
  s.J[0][1] = a01 / s.jq[0];
  s.J[1][0] = a10 / s.jq[3];
  s.J[1][1] = a11 / s.jq[3];
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      double* t = s.compliance_terms[r][c];
      for (int q = 0; q < 6; ++q) t[q] = (s.jp[r][q] * model.inverse_k[q]) * s.jp[c][q];
      s.compliance[r][c] = t[0] + (t[1] + t[2]);
    }
  for (int c = 0; c < 2; ++c) {
    const Vec2 e = c == 0 ? Vec2(1, 0) : Vec2(0, 1);
    link_column(model.mech, md, s, s.J[0][c], s.J[1][c], e, e, e, s.C[c]);
  }
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      double sum = 0;
      for (int i = 1; i <= 5; ++i) sum += inertia(s.C[a][i], s.C[b][i], m.mass[i], m.Iz[i]);
      s.mass[a][b] = sum;
    }
}

// Not inlined: one body for the shared and the one-variant paths, so that Eigen's fixed-size
// products below take the same evaluation paths (and summation orders) in both.
template <int N, int Q>
[[gnu::noinline]] void compute(const Model& model, const mechanism::Data& md, const Shared& s,
                               double k7, Result<N, Q>& res) {
  const mechanism::Model& m = model.mech;
  const Vec2 &ep = s.ep, &u2 = s.u2, &u4 = s.u4;

  auto& Jx = res.Jx;
  Jx(0, 0) = 2 * u2.x();
  Jx(0, 1) = 2 * u2.y();
  Jx(1, 0) = 2 * u4.x();
  Jx(1, 1) = 2 * u4.y();
  auto& Jq = res.Jqext;
  Jq(0, 0) = s.jq[0];
  Jq(0, 2) = s.jq[1];
  Jq(0, 4) = s.jq[2];
  Jq(1, 1) = s.jq[3];
  Jq(1, 3) = s.jq[4];
  Jq(1, 5) = s.jq[5];
  for (int i = 0; i < 6; ++i) res.kq(i) = m.k[i];
  if constexpr (N == 2) {
    for (int r = 0; r < 2; ++r)
      for (int q = 0; q < 6; ++q) res.Jprime(r, q) = s.jp[r][q];
    // Summed as Eigen's fixed-size product does (halves first).
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) {
        const double* t = s.compliance_terms[r][c];
        res.compliance(r, c) = s.compliance[r][c] + (t[3] + (t[4] + t[5]));
      }
  } else {
    Jx(0, 2) = 2 * m.L5 * u2.dot(ep);
    Jx(1, 2) = -2 * m.L5 * u4.dot(ep);
    Jx(2, 2) = 1;
    Jq(2, 6) = 1;
    res.kq(6) = k7;
    // J_x's (x_B, y_B) block and J' there are the shared ones; the rest in Eigen's order, zeros
    // and their signs included.
    const Eigen::Matrix3d Ji = Jx.inverse();
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 7; ++q)
        res.Jprime(r, q) = r < 2 && q < 6
                               ? s.jp[r][q]
                               : Ji(r, 0) * Jq(0, q) + (Ji(r, 1) * Jq(1, q) + Ji(r, 2) * Jq(2, q));
    const double d7 = 1 / k7;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        const bool shared = r < 2 && c < 2;
        double t[7];
        for (int q = 0; q < 6; ++q)
          t[q] = shared ? s.compliance_terms[r][c][q]
                        : (res.Jprime(r, q) * model.inverse_k[q]) * res.Jprime(c, q);
        t[6] = (res.Jprime(r, 6) * d7) * res.Jprime(c, 6);
        const double head = shared ? s.compliance[r][c] : t[0] + (t[1] + t[2]);
        res.compliance(r, c) = head + ((t[3] + t[4]) + (t[5] + t[6]));
      }
  }
  res.compliance = 0.5 * (res.compliance + res.compliance.transpose()).eval();
  res.stiffness = res.compliance.inverse();
  res.stiffness = 0.5 * (res.stiffness + res.stiffness.transpose()).eval();

  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) res.J(r, c) = s.J[r][c];
  for (int c = 0; c < 2; ++c)
    for (int i = 1; i <= 5; ++i)
      for (int k = 0; k < 3; ++k) res.Cx[i](k, c) = s.C[c][i][k];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) res.Mx(a, b) = s.mass[a][b];
  if constexpr (N == 3) {
    res.J(0, 2) = Jx(0, 2) / Jq(0, 0);
    res.J(1, 2) = Jx(1, 2) / Jq(1, 1);
    res.J(2, 2) = 1;
    double col[6][3];
    link_column(m, md, s, res.J(0, 2), res.J(1, 2), Vec2::Zero(), m.L5 * ep, -m.L5 * ep, col);
    col[5][2] = 1;
    const Eigen::RowVector3d phix = phi_rate(m, md, model.options.passive_inertia);
    const Vec2 t(-md.sphi, md.cphi);
    const Vec2 t6 = m.L7 * t, t7 = m.r[7] * t, t8 = m.r[8] * t;
    for (int c = 0; c < 3; ++c) {
      auto& C = res.Cx;
      C[6](0, c) = t6.x() * phix(c);
      C[6](1, c) = t6.y() * phix(c);
      C[7](0, c) = t7.x() * phix(c);
      C[7](1, c) = t7.y() * phix(c);
      C[7](2, c) = phix(c);
      C[8](0, c) = t8.x() * phix(c);
      C[8](1, c) = t8.y() * phix(c);
      C[8](2, c) = phix(c);
    }
    for (int i = 1; i <= 5; ++i)
      for (int k = 0; k < 3; ++k) res.Cx[i](k, 2) = col[i][k];
    const auto column = [&](int i, int a, double(&o)[3]) {
      for (int k = 0; k < 3; ++k) o[k] = res.Cx[i](k, a);
    };
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const bool shared = a < 2 && b < 2;
        double sum = shared ? s.mass[a][b] : 0;
        for (int i = shared ? 6 : 1; i <= 8; ++i) {
          double ca[3], cb[3];
          column(i, a, ca);
          column(i, b, cb);
          sum += inertia(ca, cb, m.mass[i], m.Iz[i]);
        }
        res.Mx(a, b) = sum;
      }
  }
  res.Mx = 0.5 * (res.Mx + res.Mx.transpose()).eval();

  res.deflection = res.compliance * model.load.template head<N>();
  // K phi = lambda M phi as a standard problem in L^-1 K L^-T (M = L L^T), solved in closed
  // form: Eigen's iterative QR costs more than the rest of the model at N = 2, 3.
  using MatN = typename Result<N, Q>::MatN;
  const Eigen::LLT<MatN> llt(res.Mx);
  const MatN Li = MatN(llt.matrixL()).inverse();
  MatN A = Li * res.stiffness * Li.transpose();
  A = 0.5 * (A + A.transpose()).eval();
  Eigen::SelfAdjointEigenSolver<MatN> eig;
  eig.computeDirect(A);
  // Rayleigh quotients: the closed form's roots lose digits when two frequencies are close
  // (1.6e-12 at 1.6 % apart); its vectors are accurate enough that the quotients are not.
  for (int i = 0; i < N; ++i) {
    const auto v = eig.eigenvectors().col(i);
    res.frequencies_hz(i) = std::sqrt(std::max(v.dot(A * v), 0.0)) / (2 * std::numbers::pi);
  }
  res.modes.noalias() = Li.transpose() * eig.eigenvectors();
}

}  // namespace

Model::Model(const mechanism::Params& p, const Options& o)
    : mech(p), options(o), load(p.load_fx, p.load_fy, p.load_mz), inverse_k{1 / mech.k[0],
                                                                            1 / mech.k[1],
                                                                            1 / mech.k[2],
                                                                            1 / mech.k[3],
                                                                            1 / mech.k[4],
                                                                            1 / mech.k[5]} {}

Eigen::RowVector3d phi_rate(const mechanism::Model& m, const mechanism::Data& d,
                            PassiveInertia reading) {
  const double c = d.cth, s = d.sth;
  // Differentiating L7 cos(phi - theta) = x_B cos(theta) + (y_B - yP) sin(theta).
  const double denom = m.L7 * d.spsi;
  Eigen::RowVector3d r(-c / denom, -s / denom, 1 - (-d.pose.x * s + (d.pose.y - m.yP) * c) / denom);
  if (reading == PassiveInertia::Paper) r(2) = 0;
  return r;
}

void evaluate(const Model& model, Data& data) {
  Shared s;
  share(model, data.mech, s);
  data.k7 = model.mech.k7(data.mech.sphi, data.mech.cphi);
  compute(model, data.mech, s, data.k7, data.passive);
  compute(model, data.mech, s, data.k7, data.no_passive);
}

void evaluate(const Model& model, Data& data, Variant variant) {
  Shared s;
  share(model, data.mech, s);
  if (variant == Variant::Passive) {
    data.k7 = model.mech.k7(data.mech.sphi, data.mech.cphi);
    compute(model, data.mech, s, data.k7, data.passive);
  } else {
    compute(model, data.mech, s, data.k7, data.no_passive);
  }
}

void evaluate(const Model& model, Data& data, const mechanism::Data& pose, Variant variant) {
  if (&pose != &data.mech) data.mech = pose;
  evaluate(model, data, variant);
}

mechanism::Reason evaluate(const Model& model, Data& data, const mechanism::Pose& pose) {
  const mechanism::Reason r = mechanism::workspace_check(model.mech, data.mech, pose);
  if (r != mechanism::Reason::Reachable) return r;
  evaluate(model, data);
  return r;
}

}  // namespace stiffmap::lumped
