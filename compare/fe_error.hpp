#pragma once
// The FE's own discretisation error at a pose, estimated by Richardson extrapolation from the
// solve at n elements a link and one at n/2: for a quantity converging as h^p,
//   e(n) = q(n) - q_exact ≈ (q(n/2) - q(n)) / (2^p - 1),
// reported relative to q(n). A frequency's p is the order observed with a third solve at n/4,
// log2((q(n/4) - q(n/2)) / (q(n/2) - q(n))), where it lies between half the element's order and
// the element's order (4 for cubic beams with consistent mass, 2 with lumped mass); elsewhere,
// and without an n/4 mesh, the element's order (docs/map.md, "The FE's own error on every pose").
#include <Eigen/Core>
#include <limits>
#include <vector>

#include "mesh/model.hpp"
#include "mesh/options.hpp"

namespace stiffmap::compare {

// The options of the half mesh, or false when there is none (one element a link).
bool half_mesh(const mesh::Options& fine, mesh::Options& half);

// The convergence order of the frequencies for these element options.
int frequency_order(const mesh::Options& o);

// (coarse - fine) / (2^p - 1) / |fine|: the estimated relative error of `fine`.
double richardson_rel(double fine, double coarse, double order);

// The order of a quantity solved at n (fine), n/2 (half) and n/4 (quarter) elements a link:
// the observed log2((quarter - half) / (half - fine)) when the two differences have one sign and
// it lies in [order / 2, order]; else `order` (a non-finite input, differences at round-off, a
// sign change, or an observed order outside that band).
double estimated_order(double fine, double half, double quarter, int order);

struct DiscretisationError {
  std::vector<double> frequency_rel;  // per mode of the fine mesh; NaN without a counterpart
  double deflection_rel = std::numeric_limits<double>::quiet_NaN();
};

// The estimate for the fine solve from the half mesh's (and, when not null, the quarter mesh's
// for the observed order): empty (NaN) when the half-mesh solve failed or is not certified (a
// check that failed; with mesh::Options::certify off nothing is checked); the
// element's order where the quarter mesh failed, is not certified or has no counterpart mode.
// The deflection uses the element's order (cubic elements are exact at the nodes: round-off).
DiscretisationError estimate_discretisation_error(const mesh::Result& fine,
                                                  const mesh::Result& half,
                                                  const mesh::Result* quarter, int order,
                                                  double L5);

// For each mode of the fine mesh, its counterpart on the coarse one: among the coarse modes
// whose kinetic energy is distributed over the members alike (Bhattacharyya overlap of the
// columns of member_energy >= min_overlap) the nearest in frequency, greedy on the nearest pair,
// each coarse mode once; -1 when none qualifies (a mode that crossed, or left the computed range).
std::vector<int> match_modes(const Eigen::MatrixXd& fine_energy, const std::vector<double>& fine_hz,
                             const Eigen::MatrixXd& coarse_energy,
                             const std::vector<double>& coarse_hz, double min_overlap = 0.9);

}  // namespace stiffmap::compare
