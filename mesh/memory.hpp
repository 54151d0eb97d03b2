#pragma once
// What one FE evaluator of the mechanism holds (meshes, matrices, factorization and modes of both
// variants), about, with n elements a member: measured 58 MB at 4, 167 MB at 1000 and 667 MB at
// 10^4 (`stiffmap point`, peak RSS, 2026-12-15). Up to kBatchMaxElementsPerLink a map's evaluator
// holds kBatchLanes poses' meshes at once (mesh/batch.hpp).
#include "mesh/options.hpp"

namespace stiffmap::mesh {

inline double evaluator_bytes(double elements_per_member) {
  const double lanes = elements_per_member <= kBatchMaxElementsPerLink ? kBatchLanes : 1;
  return 58e6 + 61e3 * elements_per_member * lanes;
}

}  // namespace stiffmap::mesh
