#include "compare/fe_error.hpp"

#include <cmath>
#include <limits>

namespace stiffmap::compare {

bool half_mesh(const mesh::Options& fine, mesh::Options& half) {
  half = fine;
  if (fine.element_length > 0) {
    half.element_length = 2 * fine.element_length;
    return true;
  }
  if (fine.elements_per_link < 2) return false;
  half.elements_per_link = fine.elements_per_link / 2;
  return true;
}

int frequency_order(const mesh::Options& o) { return o.mass == fem::MassKind::Lumped ? 2 : 4; }

double richardson_rel(double fine, double coarse, double order) {
  if (!std::isfinite(fine) || !std::isfinite(coarse) || fine == 0)
    return std::numeric_limits<double>::quiet_NaN();
  return (coarse - fine) / (std::pow(2.0, order) - 1) / std::abs(fine);
}

double estimated_order(double fine, double half, double quarter, int order) {
  if (!std::isfinite(fine) || !std::isfinite(half) || !std::isfinite(quarter)) return order;
  const double d1 = half - fine, d2 = quarter - half;
  // Differences within a few hundred ulps of the value are round-off, not discretisation.
  const double floor = 1e-13 * std::abs(fine);
  if (std::abs(d1) <= floor || std::abs(d2) <= floor || (d1 > 0) != (d2 > 0)) return order;
  const double p = std::log2(d2 / d1);
  return p >= 0.5 * order && p <= order ? p : order;
}

DiscretisationError estimate_discretisation_error(const mesh::Result& fine,
                                                  const mesh::Result& half,
                                                  const mesh::Result* quarter, int order,
                                                  double L5) {
  DiscretisationError out;
  const std::size_t k = fine.frequencies_hz.size();
  out.frequency_rel.assign(k, std::numeric_limits<double>::quiet_NaN());
  const auto usable = [](const mesh::Result& r) {
    return r.status.ok() &&
           (r.certificate.certified() || r.certificate.status == fem::Certification::NotChecked);
  };
  if (!usable(half)) return out;
  const auto match =
      match_modes(fine.member_energy, fine.frequencies_hz, half.member_energy, half.frequencies_hz);
  std::vector<int> match_quarter;
  if (quarter && usable(*quarter))
    match_quarter = match_modes(half.member_energy, half.frequencies_hz, quarter->member_energy,
                                quarter->frequencies_hz);
  for (std::size_t j = 0; j < k && j < match.size(); ++j) {
    if (match[j] < 0) continue;
    const std::size_t h = static_cast<std::size_t>(match[j]);
    double p = order;
    if (h < match_quarter.size() && match_quarter[h] >= 0)
      p = estimated_order(fine.frequencies_hz[j], half.frequencies_hz[h],
                          quarter->frequencies_hz[static_cast<std::size_t>(match_quarter[h])],
                          order);
    out.frequency_rel[j] = richardson_rel(fine.frequencies_hz[j], half.frequencies_hz[h], p);
  }
  const auto size = [L5](const Eigen::Vector3d& d) {
    return Eigen::Vector3d(d(0), d(1), L5 * d(2)).norm();
  };
  out.deflection_rel = richardson_rel(size(fine.deflection), size(half.deflection), order);
  return out;
}

std::vector<int> match_modes(const Eigen::MatrixXd& fine, const std::vector<double>& fine_hz,
                             const Eigen::MatrixXd& coarse, const std::vector<double>& coarse_hz,
                             double min_overlap) {
  const std::size_t nf =
      std::min<std::size_t>(static_cast<std::size_t>(fine.cols()), fine_hz.size());
  const std::size_t nc =
      std::min<std::size_t>(static_cast<std::size_t>(coarse.cols()), coarse_hz.size());
  std::vector<int> match(nf, -1);
  if (fine.rows() != coarse.rows()) return match;
  const auto overlap = [&](std::size_t i, std::size_t j) {
    return fine.col(static_cast<Eigen::Index>(i))
        .cwiseMax(0)
        .cwiseProduct(coarse.col(static_cast<Eigen::Index>(j)).cwiseMax(0))
        .cwiseSqrt()
        .sum();
  };
  std::vector<char> taken(nc, 0);
  for (std::size_t round = 0; round < std::min(nf, nc); ++round) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t bi = nf, bj = nc;
    for (std::size_t i = 0; i < nf; ++i) {
      if (match[i] >= 0) continue;
      for (std::size_t j = 0; j < nc; ++j) {
        if (taken[j] || overlap(i, j) < min_overlap) continue;
        const double d = std::abs(std::log(coarse_hz[j] / fine_hz[i]));
        if (d < best) best = d, bi = i, bj = j;
      }
    }
    if (bi == nf) break;
    match[bi] = static_cast<int>(bj);
    taken[bj] = 1;
  }
  // Modes alike in energy (a near-degenerate pair of link modes mixes differently on each mesh)
  // are paired in frequency order, so that no two pairs cross.
  for (bool swapped = true; swapped;) {
    swapped = false;
    for (std::size_t i = 0; i < nf; ++i)
      for (std::size_t k = i + 1; k < nf; ++k) {
        const int a = match[i], b = match[k];
        if (a < 0 || b < 0 || a < b) continue;
        if (overlap(i, static_cast<std::size_t>(b)) < min_overlap ||
            overlap(k, static_cast<std::size_t>(a)) < min_overlap)
          continue;
        std::swap(match[i], match[k]);
        swapped = true;
      }
  }
  return match;
}

}  // namespace stiffmap::compare
