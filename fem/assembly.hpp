#pragma once

#include <array>
#include <vector>

#include "fem/dof_map.hpp"
#include "fem/model.hpp"

namespace stiffmap::fem {

// Sparsity pattern of the full K and M (shared: both couple the same DOFs) and, per element,
// the positions of its 36 entries in the value array. Built once per topology; assemble()
// writes values only.
class Assembler {
 public:
  Assembler() = default;
  explicit Assembler(const Model& model);

  // K and M must come from pattern(); their values are overwritten.
  void assemble(const Model& model, SparseMatrix& K, SparseMatrix& M) const;
  const SparseMatrix& pattern() const { return pattern_; }

 private:
  SparseMatrix pattern_;
  std::vector<std::array<int, 36>> beam_pos_;  // column-major 6x6 -> value index
  std::vector<int> diag_pos_;
};

// Structural pattern of A B plus the diagonal (values zero).
SparseMatrix product_pattern(const SparseMatrix& A, const SparseMatrix& B, bool with_diagonal);

}  // namespace stiffmap::fem
