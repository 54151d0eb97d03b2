#pragma once

#include <Eigen/Core>

namespace stiffmap::fem {

using Matrix6 = Eigen::Matrix<double, 6, 6>;

enum class BeamTheory { EulerBernoulli, Timoshenko };
enum class MassKind { Consistent, Lumped };

// Cross-section and material of a beam, SI units.
struct Section {
  double E = 0.0;               // Young's modulus [Pa]
  double nu = 0.3;              // Poisson's ratio, gives G = E / (2 (1 + nu))
  double A = 0.0;               // area [m^2]
  double I = 0.0;               // second moment of area about the bending axis [m^4]
  double rho = 0.0;             // density [kg/m^3]
  double kappa = 5.0 / 6.0;     // shear coefficient (Timoshenko only)
  bool rotary_inertia = false;  // add rho I to the mass (classical Euler–Bernoulli omits it)

  double G() const { return E / (2.0 * (1.0 + nu)); }
};

// Local element DOF order: [u1, v1, th1, u2, v2, th2], u along the axis node1 -> node2.

// Shear parameter Phi = 12 E I / (kappa G A L^2); zero for Euler–Bernoulli.
double shear_parameter(const Section& s, double L, BeamTheory theory);

Matrix6 local_stiffness(const Section& s, double L, BeamTheory theory);
Matrix6 local_mass(const Section& s, double L, BeamTheory theory, MassKind kind);

// Rotation from global (x, y, rz) to local element DOFs: u_local = R u_global.
Matrix6 rotation(double cos_a, double sin_a);

// Global stiffness and mass of the element between (x1, y1) and (x2, y2).
void beam_matrices(const Section& s, BeamTheory theory, MassKind kind, double x1, double y1,
                   double x2, double y2, Matrix6& K, Matrix6& M);

}  // namespace stiffmap::fem
