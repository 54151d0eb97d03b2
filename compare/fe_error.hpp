#pragma once
// The FE's own discretisation error at a pose, estimated by Richardson extrapolation from the
// solve at n elements a link and one at n/2: for a quantity converging as h^p,
//   e(n) = q(n) - q_exact ≈ (q(n/2) - q(n)) / (2^p - 1),
// reported relative to q(n). The order p is the element's (4 for the frequencies of cubic beams
// with consistent mass, 2 with lumped mass): two meshes cannot measure it, and `converge`
// checks it (docs/map.md, "The FE's own error on every pose").
#include <Eigen/Core>
#include <vector>

#include "mesh/options.hpp"

namespace stiffmap::compare {

// The options of the half mesh, or false when there is none (one element a link).
bool half_mesh(const mesh::Options& fine, mesh::Options& half);

// The convergence order of the frequencies for these element options.
int frequency_order(const mesh::Options& o);

// (coarse - fine) / (2^p - 1) / |fine|: the estimated relative error of `fine`.
double richardson_rel(double fine, double coarse, int order);

// For each mode of the fine mesh, its counterpart on the coarse one: among the coarse modes
// whose kinetic energy is distributed over the members alike (Bhattacharyya overlap of the
// columns of member_energy >= min_overlap) the nearest in frequency, greedy on the nearest pair,
// each coarse mode once; -1 when none qualifies (a mode that crossed, or left the computed range).
std::vector<int> match_modes(const Eigen::MatrixXd& fine_energy, const std::vector<double>& fine_hz,
                             const Eigen::MatrixXd& coarse_energy,
                             const std::vector<double>& coarse_hz, double min_overlap = 0.9);

}  // namespace stiffmap::compare
