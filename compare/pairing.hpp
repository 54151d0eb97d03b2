#pragma once
// FE modes against lumped modes at one pose (docs/mesh.md, "Modes, MAC, share and pairing"):
// the M_x-weighted MAC, the participation that pairs them, and each FE mode's share of motion
// at B. The FE model (mesh/) knows nothing of the lumped one; this is where they meet.
#include <Eigen/Core>
#include <vector>

#include "lumped/model.hpp"
#include "mechanism/variant.hpp"

namespace stiffmap::compare {

// Greedy pairing by descending score (Pairing::participation), each FE mode (column) used at
// most once, pairs scoring below min_score left out: for each lumped mode (row) the FE mode
// paired with it, or -1.
std::vector<int> pair_modes(const Eigen::MatrixXd& score, double min_score = 0.0);

// A lumped mode is paired only with an FE mode carrying more than half of its modal mass: since
// the participations of one lumped mode over all FE modes sum to about 1, at most one FE mode
// can, and a lumped mode whose counterpart lies above the k computed modes stays unpaired (-1)
// instead of being given a wrong one.
inline constexpr double kMinParticipation = 0.5;

// Nor with an FE mode whose motion at B has a MAC (in the caller's reading) below this with the
// lumped mode's: the lumped mode is then reported unpaired rather than compared with a mode of
// another shape (docs/mesh.md, "Modes, energy per member, MAC, share and pairing").
inline constexpr double kMinMac = 0.8;

// One variant at one pose, N = pose_dofs(variant) lumped modes against k FE modes.
struct Pairing {
  Eigen::MatrixXd mac_matrix;  // N x k: lumped mode i vs FE mode j, M_x-weighted
  // N x k: (phi_L,i^T M_c phi_B,j)^2 / (phi_L,i^T M_c phi_L,i), M_c the consistent reading's M_x:
  // FE mode j's modal mass along lumped mode i; the pairing score (MAC alone cannot tell a local
  // link mode whose small motion at B happens to point along a lumped mode from the global mode,
  // docs/mesh.md). M_c, not the caller's M_x: the FE modes are normalised in the FE's mass, whose
  // rigid-link part is M_c, so that one lumped mode's participations sum to at most about 1.
  Eigen::MatrixXd participation;
  // N: FE mode paired with lumped mode i (participation > kMinParticipation, MAC >= kMinMac), -1
  // if none.
  std::vector<int> matched_to_lumped;
  std::vector<double> mac;             // N: MAC of that pair (0 if none)
  std::vector<double> platform_share;  // k: phi_B^T M_x(consistent) phi_B, ~1 global, ~0 local
};

// `reading`: the lumped result in the caller's reading (its modes and M_x weight the MAC and
// the participation); `consistent`: the lumped result at the same pose in the consistent reading
// (its M_x gives the platform share); `fe_platform_modes`: 3 x k, B's motion in each
// M-normalised FE mode (mesh::Result::platform_modes; only the first N rows are read).
void pair(const lumped::PassiveResult& reading, const lumped::PassiveResult& consistent,
          const Eigen::MatrixXd& fe_platform_modes, Pairing& out);
void pair(const lumped::NoPassiveResult& reading, const lumped::NoPassiveResult& consistent,
          const Eigen::MatrixXd& fe_platform_modes, Pairing& out);
// The same from both variants' lumped data, for `variant`.
void pair(const lumped::Data& reading, const lumped::Data& consistent, mechanism::Variant variant,
          const Eigen::MatrixXd& fe_platform_modes, Pairing& out);

}  // namespace stiffmap::compare
