#pragma once
#include "mechanism/model.hpp"

namespace stiffmap::mechanism {

// Closed-form inverse kinematics (Eqs. 1-2 / 8-9) of both RSS limbs on the outward branch,
// the passive chain's phi and L_c, every joint and link state. Returns the first geometric
// failure (limbs, branch, crank reach, cursor length) or Reachable, and stores it in
// data.reason. Quantities a failed part cannot define are NaN; read them only when Reachable.
Reason inverse_kinematics(const Model& model, Data& data, const Pose& pose);

// inverse_kinematics() followed by the singularity tests against model.sin_min; the pose
// is in the workspace iff this returns Reachable (also stored in data.reason).
Reason workspace_check(const Model& model, Data& data, const Pose& pose);

// Every link's state (index 1..8) at data's solution: not part of the inverse kinematics, whose
// callers rarely need the links' angles (six atan2).
std::array<LinkState, 9> link_states(const Data& data);

// Residuals of the closure equations (8), (9), (10) at data's solution: |B1-A1|^2 - L2^2,
// |B2-A2|^2 - L4^2, and the slider condition (C6 - B) . e(theta), m^2, m^2, m.
Eigen::Vector3d closure_residuals(const Model& model, const Data& data);

}  // namespace stiffmap::mechanism
