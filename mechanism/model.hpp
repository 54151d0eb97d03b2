#pragma once
// The mechanism shared by the lumped and the finite-element models (MODEL.md), split the
// Pinocchio way: an immutable Model built once from Params, and a Data holding everything
// one pose computes, preallocated so that pose after pose allocates nothing.
#include <Eigen/Core>
#include <array>

#include "mechanism/params.hpp"
#include "mechanism/reason.hpp"

namespace stiffmap::mechanism {

using Vec2 = Eigen::Vector2d;

// Platform pose: B and the platform angle theta (0 = horizontal), m and rad.
struct Pose {
  double x = 0;
  double y = 0;
  double theta = 0;
};

class Model {
 public:
  // Validates p (std::invalid_argument), and requires L7 = L8 (a parallelogram).
  explicit Model(const Params& p);

  const Params params;
  // Geometry, m: L5 and L6 are half-lengths (Table 1).
  const double L0, L1, L2, L3, L4, L5, L6, L7, L8, yP;
  const Vec2 O1, O2, P7, P8;
  // Uniform bars: mass, kg; centre-of-mass distance from the proximal joint r_i, m; I_z about
  // the centre of mass, kg m^2 (m l^2 / 12 with l the whole length). Index 1..8.
  const std::array<double, 9> mass, r, Iz;
  // Virtual actuators k1..k6 (Eq. 19) of q_ext = (q1, q2, L1, L3, L2, L4): N m/rad, N m/rad,
  // then N/m; k1 and k2 include the actuator's torsional stiffness in series.
  const std::array<double, 6> k;
  // 1/k7 = k7_a cos^2(phi)/sin^2(phi) + k7_b / sin^2(phi) + k7_c  (Eq. 20 as corrected), rad/(N m).
  const double k7_a, k7_b, k7_c;
  const double sin_min;

  // k7 (N m/rad) at crank angle phi.
  double k7(double phi) const;
  double k7(double sin_phi, double cos_phi) const;  // the same from sin and cos of phi
};

// Every joint of a pose (MODEL.md): the FE mesher places its nodes here. m.
struct Joints {
  Vec2 O1, O2;  // actuated base joints
  Vec2 A1, A2;  // elbows
  Vec2 B, B1, B2;
  Vec2 P7, P8;  // fixed side of the parallelogram
  Vec2 C7, C8;  // crank tips
  Vec2 C6;      // coupler centre = the cursor's top (prismatic joint)
};

// Centre of mass (m) and angle of the link's axis from x (rad); link 5 is the platform
// (centre B), link 6 the coupler (angle 0).
struct LinkState {
  Vec2 com = Vec2::Zero();
  double angle = 0;
};

struct Data {
  Pose pose;
  double q1 = 0, q2 = 0;     // rad, actuated joints on the branch [0, pi/2]
  double phi = 0;            // rad, crank angle from x, in (theta, theta + pi)
  double cursor_length = 0;  // m, L_c from B to C6
  // cos and sin of q1, q2, phi and theta, and sin(phi - theta), as the inverse kinematics
  // computed them (the lumped model reuses them: the same numbers, no second evaluation).
  double c1 = 1, s1 = 0, c2 = 1, s2 = 0, cphi = 1, sphi = 0, cth = 1, sth = 0, spsi = 0;
  Joints joints;
  // Singularity measures, |sin| of transmission angles (-).
  double sin_right = 0;   // link 1 vs link 2
  double sin_left = 0;    // link 3 vs link 4
  double sin_distal = 0;  // link 2 vs link 4
  double sin_crank = 0;   // min(|sin phi|, |sin(phi - theta)|): crank vs coupler, vs cursor normal
  Reason reason = Reason::Reachable;
};

}  // namespace stiffmap::mechanism
