#include "mechanism/reason.hpp"

namespace stiffmap::mechanism {

std::string_view to_key(Reason r) {
  switch (r) {
    case Reason::Reachable:
      return "reachable";
    case Reason::RightLimbOpen:
      return "right_limb_open";
    case Reason::LeftLimbOpen:
      return "left_limb_open";
    case Reason::BranchOutside:
      return "branch_outside";
    case Reason::CrankOutOfReach:
      return "crank_out_of_reach";
    case Reason::CursorTooShort:
      return "cursor_too_short";
    case Reason::CursorTooLong:
      return "cursor_too_long";
    case Reason::SingularLimb:
      return "singular_limb";
    case Reason::SingularDistal:
      return "singular_distal";
    case Reason::SingularCrank:
      return "singular_crank";
  }
  return "unknown";
}

std::string_view to_string(Reason r) {
  switch (r) {
    case Reason::Reachable:
      return "the pose is in the workspace";
    case Reason::RightLimbOpen:
      return "the right limb cannot close: B1 is out of reach of links 1 and 2";
    case Reason::LeftLimbOpen:
      return "the left limb cannot close: B2 is out of reach of links 3 and 4";
    case Reason::BranchOutside:
      return "an actuated joint angle q1 or q2 falls outside the branch [0, pi/2]";
    case Reason::CrankOutOfReach:
      return "the passive chain's cranks cannot reach the cursor (|x_B| >= L7)";
    case Reason::CursorTooShort:
      return "the cursor would be shorter than its minimum length";
    case Reason::CursorTooLong:
      return "the cursor would be longer than its maximum length";
    case Reason::SingularLimb:
      return "singular (J_q): a limb is stretched or folded, links 1-2 or 3-4 nearly in line";
    case Reason::SingularDistal:
      return "singular (J_x): the distal links 2 and 4 are nearly parallel";
    case Reason::SingularCrank:
      return "singular: the passive chain's cranks are nearly in line with the coupler (sin phi ~ "
             "0)";
  }
  return "unknown reason";
}

}  // namespace stiffmap::mechanism
