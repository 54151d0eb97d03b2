#pragma once
#include "fem/element.hpp"

namespace stiffmap::mesh {

enum class MemberModel { Rigid, Beam };

// Elements of one member at most: above, one pose's solve takes seconds and gigabytes (10^4
// elements per link: 4.6 s and 0.5 GB a pose; 10^5: minutes).
inline constexpr int kMaxElementsPerMember = 10000;
// Meshes of at most this many elements a link are solved in batches of poses (mesh/batch.hpp):
// above it, the lanes' memory grows by fem::kLanes and the factor no longer fits in cache.
inline constexpr int kBatchMaxElementsPerLink = 64;
inline constexpr int kBatchLanes = 8;  // fem::kLanes

struct Options {
  int elements_per_link = 8;
  double element_length = 0;  // m; > 0 overrides elements_per_link (ceil(length / this))
  fem::BeamTheory element = fem::BeamTheory::EulerBernoulli;
  fem::MassKind mass = fem::MassKind::Consistent;
  MemberModel cursor = MemberModel::Rigid;
  MemberModel platform = MemberModel::Rigid;
  int modes = 6;
  bool static_mass = false;  // Result::static_mass (the Guyan reduction onto B)
  // > 0: instead of `modes`, every mode below this frequency (Hz; counted by the Sturm sequence
  // of K_r - (2 pi f)^2 M_r at each pose), at least 3 and, when modes_max > 0, at most modes_max.
  double modes_below_hz = 0;
  int modes_max = 12;
  // The Sturm count and residual checks of every solve (Result::certificate); off only to
  // measure their cost.
  bool certify = true;
  // The natural-form refinement of the static solve and the Rayleigh-quotient eigenvalues
  // (docs/fem.md, "Precision"); off only to measure their cost and effect.
  bool refine = true;
};

}  // namespace stiffmap::mesh
