#pragma once
// Physical parameters of the 2RSS+PPaP mechanism, SI units throughout.
// Built from the configuration (compare/config.hpp); see ../shared/docs/MODEL.md.
#include <array>
#include <limits>

namespace stiffmap::mechanism {

struct Link {
  double length = 0;   // m; for links 5 and 6 the half-length L5, L6 as in Table 1
  double mass = 0;     // kg
  double area = 0;     // m^2
  double inertia = 0;  // m^4, second moment of area about the bending axis
};

struct Params {
  double L0 = 0;                 // m, half the distance O2-O1
  std::array<Link, 9> link{};    // index 1..8 as in the paper; index 0 unused
  Link cursor{};                 // section of a flexible cursor (length varies, mass 0)
  double E = 0;                  // Pa
  double poisson = 0;            // -
  double shear_coefficient = 0;  // -, Timoshenko shear correction factor
  double yP = 0;                 // m, height of the passive chain's fixed side
  double cursor_min = 0;         // m
  double cursor_max = 0;         // m
  double actuator_stiffness = std::numeric_limits<double>::infinity();  // N m/rad
  double singular_sin_min = 0;  // -, smallest |sin| of a transmission angle accepted
  double load_fx = 0;           // N, at B
  double load_fy = 0;           // N, at B
  double load_mz = 0;           // N m, at B
};

}  // namespace stiffmap::mechanism

namespace stiffmap::mechanism {

// Table 1 of the paper plus MODEL.md's assumed values, in SI. The configuration's
// compiled-in defaults (compare/config.cpp) must equal this; tests check it.
Params table1();

// Throws std::invalid_argument naming the offending member when a length, mass, area,
// second moment or modulus is not positive and finite, when cursor_min >= cursor_max, when
// singular_sin_min is outside [0, 1), or when yP or the load is not finite.
void validate(const Params& p);

}  // namespace stiffmap::mechanism
