#pragma once
// The parts of the mechanism a mode's kinetic energy is told apart by: which link vibrates.
#include <array>

#include "compare/evaluate.hpp"

namespace stiffmap::compare {

inline constexpr int kPartCount = 9;

// "l1" … "l4", "l7", "l8", "coupler", "cursor", "platform": stable keys for JSON and CSV.
const char* part_key(int part);
// "link 1" … "crank 8", "coupler", "cursor", "platform": for people.
const char* part_name(int part);

// The share of FE mode j's kinetic energy in each part (the platform's includes a rigid
// platform's point mass); sums to 1 up to round-off. Zeros when the FE was not computed.
std::array<double, kPartCount> part_shares(const VariantResult& fe, int j);

// The part holding the largest share of FE mode j's kinetic energy.
int dominant_part(const std::array<double, kPartCount>& shares);

// Follows the lowest FE mode from the previous pose of a grid line to this one: sets each FE
// variant's lowest_changed to 0 when this pose's lowest mode is the previous pose's lowest
// (matched by where their kinetic energy is, compare::match_modes), 1 when it is another mode or
// none, NaN when either pose has no FE result.
void track_lowest_mode(const PoseRecord& previous, PoseRecord& current);

}  // namespace stiffmap::compare
