#pragma once
// The two variants of the mechanism (MODEL.md): with the passive chain (links 6-8, the pose is
// (x_B, y_B, theta_B)) and without it (theta_B held, the pose is (x_B, y_B)). Shared by the
// lumped and the finite-element models.

namespace stiffmap::mechanism {

enum class Variant { Passive, NoPassive };

// Pose coordinates of a variant: 3 with the passive chain, 2 without.
inline int pose_dofs(Variant v) { return v == Variant::Passive ? 3 : 2; }
inline const char* name(Variant v) { return v == Variant::Passive ? "passive" : "no_passive"; }

}  // namespace stiffmap::mechanism
