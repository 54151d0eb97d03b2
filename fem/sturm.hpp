#pragma once

#include <memory>

#include "fem/dof_map.hpp"

namespace stiffmap::fem {

// Number of eigenvalues of K x = lambda M x below sigma, by Sylvester's law of inertia: the
// negative pivots D_jj of a simplicial L D L^T of K - sigma M (CHOLMOD, no pivoting). The
// symbolic analysis is kept while the pattern of K and M is unchanged; one numeric
// factorization per count.
class SturmCount {
 public:
  SturmCount();
  ~SturmCount();
  SturmCount(SturmCount&&) noexcept;
  SturmCount& operator=(SturmCount&&) noexcept;

  // -1 when the factorization meets a zero or non-finite pivot (sigma on an eigenvalue to
  // round-off, or no L D L^T without pivoting): the caller moves sigma and counts again.
  int below(const SparseMatrix& K, const SparseMatrix& M, double sigma);
  long analyses() const;
  long factorizations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stiffmap::fem
