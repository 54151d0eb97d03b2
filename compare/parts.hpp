#pragma once
// The parts of the mechanism a mode's kinetic energy is told apart by: which link vibrates.
#include <array>

#include "compare/evaluate.hpp"

namespace stiffmap::compare {

inline constexpr int kPartCount = 9;
inline constexpr int kPlatformPart = 8;  // "platform": its elements, or the rigid one's mass

// "l1" … "l4", "l7", "l8", "coupler", "cursor", "platform": stable keys for JSON and CSV.
const char* part_key(int part);
// "link 1" … "crank 8", "coupler", "cursor", "platform": for people.
const char* part_name(int part);

// The share of FE mode j's kinetic energy in each part (the platform's includes a rigid
// platform's point mass); sums to 1 up to round-off. Zeros when the FE was not computed.
std::array<double, kPartCount> part_shares(const VariantResult& fe, int j);

// The part holding the largest share of FE mode j's kinetic energy.
int dominant_part(const std::array<double, kPartCount>& shares);

// The least MAC with which a mode of the previous pose is followed to this one.
inline constexpr double kMinFollowMac = 0.5;

// Mass-weighted MAC of mode i of `a` and mode j of `b` (their mode_shapes, on the same mesh
// topology): (phi_a^T M phi_b)^2 / ((phi_a^T M phi_a)(phi_b^T M phi_b)), the cross term with the
// mean of the two poses' mass matrices. NaN when the shapes are not comparable.
double shape_mac(const VariantResult& a, int i, const VariantResult& b, int j);

// Follows the lowest FE mode from the previous pose of a grid line to this one: its continuation
// is this pose's mode of highest MAC with it (shape_mac; where the topologies differ, e.g. a beam
// cursor's element count changed, the mode whose kinetic energy is distributed alike,
// compare::match_modes). Sets each FE variant's lowest_changed to 0 when the continuation is this
// pose's lowest mode, 1 when it is another mode or none reaches kMinFollowMac, NaN when either
// pose has no FE result.
void track_lowest_mode(const PoseRecord& previous, PoseRecord& current);

// Frees the mode shapes of a record once no other pose is compared with it.
void drop_mode_shapes(PoseRecord& record);

}  // namespace stiffmap::compare
