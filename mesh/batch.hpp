#pragma once
// Up to fem::kLanes poses of one variant at once (issue 13; docs/fem.md, "Batched evaluation").
// Each pose is meshed and assembled on its own; then the factorizations, the static solves, the
// Sturm counts, the Lanczos iterations and the certificate of the poses whose systems share one
// pattern run together, one SIMD lane a pose (fem/batch.hpp). A pose of another pattern, and a
// lane that fails, does not converge or whose Sturm count disagrees, is solved by the one-pose
// path, which reports or retries it. A pose's numbers do not depend on the other poses of its
// batch: every lane starts cold and stops at its own convergence.
#include <array>
#include <memory>

#include "fem/batch.hpp"
#include "mesh/model.hpp"

namespace stiffmap::mesh {

static_assert(kBatchLanes == fem::kLanes);
// Whether a map batches this model's poses (kBatchMaxElementsPerLink, docs/fem.md).
bool batched(const Model& model);

struct BatchData {
  BatchData();
  ~BatchData();
  BatchData(BatchData&&) noexcept;
  BatchData& operator=(BatchData&&) noexcept;

  // Lane i's meshes and results, as evaluate's Data.
  std::array<Data, fem::kLanes> lanes;
  struct Work;
  std::unique_ptr<Work> work;
  // Lanes of the last evaluate_batch that the one-pose path solved (for tests and timing).
  fem::LaneMask one_pose = 0;
};

// One variant at poses[0..count) (count <= fem::kLanes; each a Reachable workspace_check), with
// the modes below below_hz[i] (> 0) or Options::modes (0), as evaluate(..., modes_below_hz) at
// each pose: results into data.lanes[i].result(variant).
void evaluate_batch(const Model& model, BatchData& data, const mechanism::Data* const* poses,
                    int count, Variant variant, const double* below_hz);

}  // namespace stiffmap::mesh
