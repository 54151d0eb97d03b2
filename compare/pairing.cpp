#include "compare/pairing.hpp"

#include <algorithm>

namespace stiffmap::compare {
namespace {

// The operation order is that of the pairing as it was in mesh/model.cpp (the golden outputs
// of tests/app compare the map's MAC and share byte for byte): keep it.
template <class R>
void pair_impl(const R& lum, const R& cons, const Eigen::MatrixXd& platform_modes, Pairing& res) {
  constexpr int N = R::dof;
  const int k = static_cast<int>(platform_modes.cols());
  res.platform_share.resize(k);
  res.mac_matrix.resize(N, k);
  res.participation.resize(N, k);
  for (int i = 0; i < k; ++i) {
    const Eigen::Matrix<double, N, 1> phi = platform_modes.col(i).template head<N>();
    res.platform_share[i] = phi.dot(cons.Mx * phi);
    const double ff = phi.dot(lum.Mx * phi);
    for (int l = 0; l < N; ++l) {
      const Eigen::Matrix<double, N, 1> pl = lum.modes.col(l);
      const double num = pl.dot(lum.Mx * phi), ll = pl.dot(lum.Mx * pl);
      res.mac_matrix(l, i) = ll * ff > 0 ? num * num / (ll * ff) : 0.0;
      const double num_c = pl.dot(cons.Mx * phi), ll_c = pl.dot(cons.Mx * pl);
      res.participation(l, i) = ll_c > 0 ? num_c * num_c / ll_c : 0.0;
    }
  }
  // A pair whose shapes at B disagree is no pair, whatever modal mass they share.
  Eigen::Matrix<double, N, Eigen::Dynamic> score = res.participation;
  for (int i = 0; i < k; ++i)
    for (int l = 0; l < N; ++l)
      if (!(res.mac_matrix(l, i) >= kMinMac)) score(l, i) = 0;
  res.matched_to_lumped = pair_modes(score, kMinParticipation);
  res.mac.resize(N);
  for (int l = 0; l < N; ++l)
    res.mac[l] = res.matched_to_lumped[l] >= 0 ? res.mac_matrix(l, res.matched_to_lumped[l]) : 0;
}

}  // namespace

std::vector<int> pair_modes(const Eigen::MatrixXd& score, double min_score) {
  const int rows = static_cast<int>(score.rows()), cols = static_cast<int>(score.cols());
  std::vector<int> match(rows, -1);
  std::vector<bool> used(cols, false);
  for (int assigned = 0; assigned < std::min(rows, cols); ++assigned) {
    int bi = -1, bj = -1;
    double best = -1;
    for (int i = 0; i < rows; ++i) {
      if (match[i] >= 0) continue;
      for (int j = 0; j < cols; ++j)
        if (!used[j] && score(i, j) > best) best = score(i, j), bi = i, bj = j;
    }
    if (best < min_score) break;
    match[bi] = bj;
    used[bj] = true;
  }
  return match;
}

void pair(const lumped::PassiveResult& reading, const lumped::PassiveResult& consistent,
          const Eigen::MatrixXd& fe_platform_modes, Pairing& out) {
  pair_impl(reading, consistent, fe_platform_modes, out);
}

void pair(const lumped::NoPassiveResult& reading, const lumped::NoPassiveResult& consistent,
          const Eigen::MatrixXd& fe_platform_modes, Pairing& out) {
  pair_impl(reading, consistent, fe_platform_modes, out);
}

void pair(const lumped::Data& reading, const lumped::Data& consistent, mechanism::Variant variant,
          const Eigen::MatrixXd& fe_platform_modes, Pairing& out) {
  if (variant == mechanism::Variant::Passive)
    pair(reading.passive, consistent.passive, fe_platform_modes, out);
  else
    pair(reading.no_passive, consistent.no_passive, fe_platform_modes, out);
}

}  // namespace stiffmap::compare
