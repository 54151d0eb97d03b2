#include "mechanism/kinematics.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace stiffmap::mechanism {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Elbow-out root of |d - l1 (cos q, sin q)| = l2, in (-pi, pi]; NaN when the limb cannot close.
double outward_root(const Vec2& d, double l1, double l2) {
  const double D = d.norm();
  const double K = (D * D + l1 * l1 - l2 * l2) / (2 * l1);
  if (!(D > 0) || std::abs(K) > D) return kNaN;
  double q = std::atan2(d.y(), d.x()) - std::acos(std::min(1.0, std::max(-1.0, K / D)));
  if (q <= -std::numbers::pi) q += 2 * std::numbers::pi;
  return q;
}

LinkState bar(const Vec2& a, const Vec2& b) {
  const Vec2 u = b - a;
  return {0.5 * (a + b), std::atan2(u.y(), u.x())};
}

}  // namespace

Reason inverse_kinematics(const Model& m, Data& d, const Pose& pose) {
  d.pose = pose;
  Joints& j = d.joints;
  d.cth = std::cos(pose.theta);
  d.sth = std::sin(pose.theta);
  const Vec2 e(d.cth, d.sth);
  j.O1 = m.O1;
  j.O2 = m.O2;
  j.P7 = m.P7;
  j.P8 = m.P8;
  j.B = Vec2(pose.x, pose.y);
  j.B1 = j.B + m.L5 * e;
  j.B2 = j.B - m.L5 * e;

  const Vec2 d1 = j.B1 - m.O1;
  const Vec2 d2(-(j.B2.x() - m.O2.x()), j.B2.y() - m.O2.y());  // left limb, mirrored
  d.q1 = outward_root(d1, m.L1, m.L2);
  d.q2 = outward_root(d2, m.L3, m.L4);
  d.c1 = std::cos(d.q1);
  d.s1 = std::sin(d.q1);
  d.c2 = std::cos(d.q2);
  d.s2 = std::sin(d.q2);
  j.A1 = m.O1 + m.L1 * Vec2(d.c1, d.s1);
  j.A2 = m.O2 + m.L3 * Vec2(-d.c2, d.s2);

  // Slider: C6 on the cursor line, (C6 - B) . e = 0, with C6 = (L7 cos phi, yP + L7 sin phi).
  const double s = pose.x * e.x() + (pose.y - m.yP) * e.y();
  const double psi = std::abs(s) <= m.L7 ? std::acos(s / m.L7) : kNaN;
  d.phi = pose.theta + psi;
  d.cphi = std::cos(d.phi);
  d.sphi = std::sin(d.phi);
  j.C6 = Vec2(m.L7 * d.cphi, m.yP + m.L7 * d.sphi);
  j.C7 = m.P7 + m.L7 * Vec2(d.cphi, d.sphi);
  j.C8 = m.P8 + m.L8 * Vec2(d.cphi, d.sphi);
  d.cursor_length = (j.C6.x() - pose.x) * e.y() + (pose.y - j.C6.y()) * e.x();

  const Vec2 u1 = j.A1 - j.O1, u2 = j.B1 - j.A1, u3 = j.A2 - j.O2, u4 = j.B2 - j.A2;
  d.sin_right = std::abs(cross(u1, u2)) / (m.L1 * m.L2);
  d.sin_left = std::abs(cross(u3, u4)) / (m.L3 * m.L4);
  d.sin_distal = std::abs(cross(u2, u4)) / (m.L2 * m.L4);
  d.spsi = std::sin(psi);
  d.sin_crank = std::min(std::abs(d.spsi), std::abs(d.sphi));

  const auto on_branch = [](double q) { return q >= 0 && q <= std::numbers::pi / 2; };
  Reason r = Reason::Reachable;
  if (std::isnan(d.q1))
    r = Reason::RightLimbOpen;
  else if (std::isnan(d.q2))
    r = Reason::LeftLimbOpen;
  else if (!on_branch(d.q1) || !on_branch(d.q2))
    r = Reason::BranchOutside;
  else if (std::isnan(psi))
    r = Reason::CrankOutOfReach;
  else if (d.cursor_length < m.params.cursor_min)
    r = Reason::CursorTooShort;
  else if (d.cursor_length > m.params.cursor_max)
    r = Reason::CursorTooLong;
  d.reason = r;
  return r;
}

Reason workspace_check(const Model& m, Data& d, const Pose& pose) {
  Reason r = inverse_kinematics(m, d, pose);
  if (r != Reason::Reachable) return r;
  if (d.sin_right < m.sin_min || d.sin_left < m.sin_min)
    r = Reason::SingularLimb;
  else if (d.sin_distal < m.sin_min)
    r = Reason::SingularDistal;
  else if (d.sin_crank < m.sin_min)
    r = Reason::SingularCrank;
  d.reason = r;
  return r;
}

std::array<LinkState, 9> link_states(const Data& d) {
  const Joints& j = d.joints;
  std::array<LinkState, 9> link{};
  link[1] = bar(j.O1, j.A1);
  link[2] = bar(j.A1, j.B1);
  link[3] = bar(j.O2, j.A2);
  link[4] = bar(j.A2, j.B2);
  link[5] = {j.B, d.pose.theta};
  link[6] = {j.C6, 0.0};
  link[7] = bar(j.P7, j.C7);
  link[8] = bar(j.P8, j.C8);
  return link;
}

Eigen::Vector3d closure_residuals(const Model& m, const Data& d) {
  const Joints& j = d.joints;
  const Vec2 e(std::cos(d.pose.theta), std::sin(d.pose.theta));
  return {(j.B1 - j.A1).squaredNorm() - m.L2 * m.L2, (j.B2 - j.A2).squaredNorm() - m.L4 * m.L4,
          (j.C6 - j.B).dot(e)};
}

}  // namespace stiffmap::mechanism
