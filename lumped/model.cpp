#include "lumped/model.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

namespace stiffmap::lumped {
namespace {

using mechanism::Vec2;

Vec2 perp(const Vec2& u) { return {-u.y(), u.x()}; }

template <int N, int Q>
void compute(const Model& model, Data& data, Result<N, Q>& res) {
  const mechanism::Model& m = model.mech;
  const mechanism::Data& md = data.mech;
  const mechanism::Joints& j = md.joints;
  using RowN = Eigen::Matrix<double, 1, N>;
  using Mat2N = Eigen::Matrix<double, 2, N>;

  const Vec2 ep(-md.sth, md.cth);
  const double s1 = md.s1, c1 = md.c1, s2 = md.s2, c2 = md.c2;
  const Vec2 u2 = j.B1 - j.A1, u4 = j.B2 - j.A2;

  auto& Jx = res.Jx;
  Jx.setZero();
  Jx(0, 0) = 2 * u2.x();
  Jx(0, 1) = 2 * u2.y();
  Jx(1, 0) = 2 * u4.x();
  Jx(1, 1) = 2 * u4.y();
  auto& Jq = res.Jqext;
  Jq.setZero();
  Jq(0, 0) = 2 * m.L1 * u2.dot(Vec2(-s1, c1));
  Jq(0, 2) = 2 * u2.dot(Vec2(c1, s1));
  Jq(0, 4) = 2 * m.L2;
  Jq(1, 1) = 2 * m.L3 * u4.dot(Vec2(s2, c2));
  Jq(1, 3) = 2 * u4.dot(Vec2(-c2, s2));
  Jq(1, 5) = 2 * m.L4;
  for (int i = 0; i < 6; ++i) res.kq(i) = m.k[i];
  if constexpr (N == 3) {
    Jx(0, 2) = 2 * m.L5 * u2.dot(ep);
    Jx(1, 2) = -2 * m.L5 * u4.dot(ep);
    Jx(2, 2) = 1;
    Jq(2, 6) = 1;
    res.kq(6) = data.k7;
  }

  // Closed-form inverses at N = 2, 3: Eigen's triangular solves with blocking cost more than the
  // rest of the model at this size (callgrind); the IK keeps J_x and M_x far from singular.
  res.Jprime.noalias() = Jx.inverse() * Jq;
  res.compliance = res.Jprime * res.kq.cwiseInverse().asDiagonal() * res.Jprime.transpose();
  res.compliance = 0.5 * (res.compliance + res.compliance.transpose()).eval();
  res.stiffness = res.compliance.inverse();
  res.stiffness = 0.5 * (res.stiffness + res.stiffness.transpose()).eval();

  res.J.row(0) = Jx.row(0) / Jq(0, 0);
  res.J.row(1) = Jx.row(1) / Jq(1, 1);
  if constexpr (N == 3) res.J.row(2) = Jx.row(2);

  const RowN J1 = res.J.row(0), J2 = res.J.row(1);
  const Mat2N vA1 = m.L1 * Vec2(-s1, c1) * J1;
  const Mat2N vA2 = m.L3 * Vec2(s2, c2) * J2;
  Mat2N vB = Mat2N::Zero();
  vB(0, 0) = vB(1, 1) = 1;
  Mat2N vB1 = vB, vB2 = vB;
  if constexpr (N == 3) {
    vB1.col(2) = m.L5 * ep;
    vB2.col(2) = -m.L5 * ep;
  }

  for (auto& C : res.Cx) C.setZero();
  auto& C = res.Cx;
  C[1].template topRows<2>() = (m.r[1] / m.L1) * vA1;
  C[1].row(2) = J1;
  C[2].template topRows<2>() = (1 - m.r[2] / m.L2) * vA1 + (m.r[2] / m.L2) * vB1;
  C[2].row(2) = perp(u2).transpose() * (vB1 - vA1) / (m.L2 * m.L2);
  C[3].template topRows<2>() = (m.r[3] / m.L3) * vA2;
  C[3].row(2) = -J2;
  C[4].template topRows<2>() = (1 - m.r[4] / m.L4) * vA2 + (m.r[4] / m.L4) * vB2;
  C[4].row(2) = perp(u4).transpose() * (vB2 - vA2) / (m.L4 * m.L4);
  C[5].template topRows<2>() = vB;
  int links = 5;
  if constexpr (N == 3) {
    C[5](2, 2) = 1;
    const Eigen::RowVector3d phix = phi_rate(m, md, model.options.passive_inertia);
    const Vec2 t(-md.sphi, md.cphi);
    C[6].template topRows<2>() = m.L7 * t * phix;
    C[7].template topRows<2>() = m.r[7] * t * phix;
    C[7].row(2) = phix;
    C[8].template topRows<2>() = m.r[8] * t * phix;
    C[8].row(2) = phix;
    links = 8;
  }

  res.Mx.setZero();
  for (int i = 1; i <= links; ++i) {
    const Eigen::Vector3d Mi(m.mass[i], m.mass[i], m.Iz[i]);
    res.Mx.noalias() += C[i].transpose() * Mi.asDiagonal() * C[i];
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
  Eigen::SelfAdjointEigenSolver<typename Result<N, Q>::MatN> eig;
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
    : mech(p), options(o), load(p.load_fx, p.load_fy, p.load_mz) {}

Eigen::RowVector3d phi_rate(const mechanism::Model& m, const mechanism::Data& d,
                            PassiveInertia reading) {
  const double th = d.pose.theta, c = d.cth, s = d.sth;
  // Differentiating L7 cos(phi - theta) = x_B cos(theta) + (y_B - yP) sin(theta).
  const double denom = m.L7 * std::sin(d.phi - th);
  Eigen::RowVector3d r(-c / denom, -s / denom, 1 - (-d.pose.x * s + (d.pose.y - m.yP) * c) / denom);
  if (reading == PassiveInertia::Paper) r(2) = 0;
  return r;
}

void evaluate(const Model& model, Data& data, Variant variant) {
  if (variant == Variant::Passive) {
    data.k7 = model.mech.k7(data.mech.sphi, data.mech.cphi);
    compute(model, data, data.passive);
  } else {
    compute(model, data, data.no_passive);
  }
}

void evaluate(const Model& model, Data& data, const mechanism::Data& pose, Variant variant) {
  if (&pose != &data.mech) data.mech = pose;
  evaluate(model, data, variant);
}

mechanism::Reason evaluate(const Model& model, Data& data, const mechanism::Pose& pose) {
  const mechanism::Reason r = mechanism::workspace_check(model.mech, data.mech, pose);
  if (r != mechanism::Reason::Reachable) return r;
  evaluate(model, data, Variant::Passive);
  evaluate(model, data, Variant::NoPassive);
  return r;
}

}  // namespace stiffmap::lumped
