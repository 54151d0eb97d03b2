#pragma once
#include <cstdint>
#include <string_view>

namespace stiffmap::mechanism {

// Why a pose is outside the workspace, in the order workspace_check() tests them: the first
// that applies is reported.
enum class Reason : std::uint8_t {
  Reachable,
  RightLimbOpen,    // |B1 - O1| outside [|L1 - L2|, L1 + L2]
  LeftLimbOpen,     // |B2 - O2| outside [|L3 - L4|, L3 + L4]
  BranchOutside,    // the outward root q1 or q2 leaves [0, pi/2]
  CrankOutOfReach,  // the cursor line misses the cranks' circle: |x_C6| > L7
  CursorTooShort,   // L_c < cursor_min
  CursorTooLong,    // L_c > cursor_max
  SingularLimb,     // J_q: a limb stretched or folded, |sin(link 1 or 3, link 2 or 4)| < tol
  SingularDistal,   // J_x: links 2 and 4 parallel, |sin(link 2, link 4)| < tol
  SingularCrank,    // the cranks in line with the coupler (or the cursor normal), sin < tol
};

inline constexpr int kReasonCount = 10;

// A short identifier ("right_limb_open"), stable for JSON and colour legends.
std::string_view to_key(Reason r);
// A sentence for people ("the right limb cannot close: ...").
std::string_view to_string(Reason r);

}  // namespace stiffmap::mechanism
