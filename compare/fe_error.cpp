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

double richardson_rel(double fine, double coarse, int order) {
  if (!std::isfinite(fine) || !std::isfinite(coarse) || fine == 0)
    return std::numeric_limits<double>::quiet_NaN();
  return (coarse - fine) / (std::pow(2.0, order) - 1) / std::abs(fine);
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
