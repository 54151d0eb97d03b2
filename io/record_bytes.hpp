#pragma once
// A pose record as bytes and back, whole and exact: how a grid line computed on another MPI rank
// reaches rank 0's statistics and figures typed, as if computed there (docs/cluster.md).
#include "compare/evaluate.hpp"
#include "io/bytes.hpp"

namespace stiffmap::io {

void write_record(ByteWriter& w, const compare::PoseRecord& p);
// Throws std::runtime_error for bytes cut short or of another layout.
compare::PoseRecord read_record(ByteReader& r);

}  // namespace stiffmap::io
