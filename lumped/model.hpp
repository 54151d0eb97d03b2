#pragma once
// The paper's lumped-parameter model (Section 2.2-2.3, MODEL.md), in both variants:
// "passive" (x = (x_B, y_B, theta_B), q_ext = (q1, q2, L1, L3, L2, L4, q3), links 1-8) and
// "no_passive" (theta_B held, x = (x_B, y_B), q_ext without q3, links 1-5).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>

#include "lumped/options.hpp"
#include "mechanism/kinematics.hpp"
#include "mechanism/model.hpp"
#include "mechanism/variant.hpp"

namespace stiffmap::lumped {

using mechanism::Variant;

// Everything one variant computes at a pose, fixed-size: evaluating allocates nothing.
// SI; the pose vector is (x_B m, y_B m[, theta_B rad]), loads (F_x N, F_y N[, M_z N m]).
template <int N, int Q>
struct Result {
  using MatN = Eigen::Matrix<double, N, N>;
  using VecN = Eigen::Matrix<double, N, 1>;
  static constexpr int dof = N;
  static constexpr int actuators = Q;

  // Entries that are zero at every pose stay as constructed: evaluating writes the others.
  MatN Jx = MatN::Zero();                                       // df/dx (Eq. 12), rows f1, f2[, f3]
  Eigen::Matrix<double, N, Q> Jqext = decltype(Jqext)::Zero();  // -df/dq_ext (Eq. 11, 13-16)
  Eigen::Matrix<double, N, Q> Jprime = decltype(Jprime)::Zero();  // J' = Jx^-1 Jqext (Eq. 4)
  Eigen::Matrix<double, Q, 1> kq;  // diagonal of K_q (Eq. 19): N m/rad or N/m
  MatN compliance;                 // K_x^-1 = J' K_q^-1 J'^T
  MatN stiffness;                  // K_x (Eq. 7)
  MatN J = MatN::Zero();           // q_dot = J x_dot (Eq. 27), q = (q1, q2[, q3])
  // Link i (1..8; 6-8 only with the passive chain, others zero): (v_x, v_y, omega_z) of its
  // centre of mass per unit pose rate (Eqs. 32-39 in the robust form of MODEL.md).
  std::array<Eigen::Matrix<double, 3, N>, 9> Cx = zero_links();
  MatN Mx;              // Eq. 29
  VecN deflection;      // compliance * (the model's load)
  VecN frequencies_hz;  // ascending (Eq. 40)
  MatN modes;           // columns, M_x-normalised, in the order of frequencies_hz

 private:
  static std::array<Eigen::Matrix<double, 3, N>, 9> zero_links() {
    std::array<Eigen::Matrix<double, 3, N>, 9> c;
    for (auto& m : c) m.setZero();
    return c;
  }
};

using PassiveResult = Result<3, 7>;
using NoPassiveResult = Result<2, 6>;

class Model {
 public:
  explicit Model(const mechanism::Params& p, const Options& options = {});

  const mechanism::Model mech;
  const Options options;
  const Eigen::Vector3d load;             // (F_x N, F_y N, M_z N m) at B, from Params
  const std::array<double, 6> inverse_k;  // 1 / mech.k
};

struct Data {
  mechanism::Data mech;
  double k7 = 0;  // N m/rad, Eq. 20 at this pose
  PassiveResult passive;
  NoPassiveResult no_passive;
};

// workspace_check() of the pose, then both variants when it is Reachable (otherwise the
// results are left untouched). Returns the reason.
mechanism::Reason evaluate(const Model& model, Data& data, const mechanism::Pose& pose);
// Both variants on data.mech, which must hold a Reachable pose (the caller's inverse kinematics
// copied in, e.g. from mechanism::workspace_check, or the Pose overload's): what they share (J_x's
// and J_qext's limb rows, J_x's (x_B, y_B) block inverted, J, the actuators' compliance, the links'
// velocities and links 1-5's inertia in x_B and y_B) is computed once. Each variant's results
// equal those of evaluating it alone, bit for bit.
void evaluate(const Model& model, Data& data);
// One variant on data.mech, which must hold a Reachable pose.
void evaluate(const Model& model, Data& data, Variant variant);
// One variant at a pose whose inverse kinematics the caller has solved (`pose` Reachable):
// copied into data.mech (no heap memory), then evaluated.
void evaluate(const Model& model, Data& data, const mechanism::Data& pose, Variant variant);

// Deflection at B under any load (see Result for units).
inline Eigen::Vector3d deflection(const PassiveResult& r, const Eigen::Vector3d& load) {
  return r.compliance * load;
}
inline Eigen::Vector2d deflection(const NoPassiveResult& r, const Eigen::Vector2d& load) {
  return r.compliance * load;
}

// dphi/dx of the passive chain: (dphi/dx_B, dphi/dy_B, dphi/dtheta_B), rad/m, rad/m, -.
// Consistent: from the slider condition; Paper: the theta column dropped (Eqs. 37-39).
Eigen::RowVector3d phi_rate(const mechanism::Model& model, const mechanism::Data& data,
                            PassiveInertia reading);

}  // namespace stiffmap::lumped
