#pragma once
// What one FE evaluator of the mechanism holds (meshes, matrices, factorization and modes of both
// variants), about, with n elements a member: measured 58 MB at 4, 167 MB at 1000 and 667 MB at
// 10^4 (`stiffmap point`, peak RSS, 2026-12-15). Up to kBatchMaxElementsPerLink a map's evaluator
// holds kBatchLanes poses' meshes and the batches' SoA work at once (mesh/batch.hpp): a map at 64
// elements a link peaked at 125 MB batched and 72 MB pose by pose (2026-12-18).
#include "mesh/options.hpp"

namespace stiffmap::mesh {

inline double evaluator_bytes(double elements_per_member) {
  const double batch_per_element = elements_per_member <= kBatchMaxElementsPerLink ? 1e6 : 0;
  return 58e6 + (61e3 + batch_per_element) * elements_per_member;
}

}  // namespace stiffmap::mesh
