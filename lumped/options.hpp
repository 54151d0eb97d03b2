#pragma once

namespace stiffmap::lumped {

// How the passive chain's links 6-8 move with the platform (MODEL.md, "Passive-chain inertia").
enum class PassiveInertia {
  Paper,       // Eqs. 37-39 as printed: driven by x_B rate alone
  Consistent,  // with the cursor's lever term L_c * theta_B rate
};

struct Options {
  PassiveInertia passive_inertia = PassiveInertia::Paper;
};

}  // namespace stiffmap::lumped
