#pragma once

#include <Eigen/Core>
#include <memory>

#include "fem/dof_map.hpp"
#include "fem/status.hpp"

namespace stiffmap::fem {

enum class CholmodMode {
  Simplicial,  // up-looking LL^T; fastest for the small banded systems of planar frames
  Supernodal,  // BLAS-3 blocks; pays off only for large or dense-ish factors
  Auto,        // CHOLMOD chooses from the flop count of the symbolic analysis
};

struct CholeskyOptions {
  CholmodMode mode = CholmodMode::Simplicial;
  // A pivot d_j of L L^T smaller than pivot_tolerance * A_jj is treated as zero: the matrix is
  // singular (a mechanism) rather than merely ill-conditioned. See docs/fem.md.
  double pivot_tolerance = 1e-11;
};

// Sparse Cholesky of a symmetric positive definite matrix (lower triangle read) through
// Eigen's CHOLMOD wrapper. The symbolic analysis is kept and reused for as long as the
// sparsity pattern of the matrix passed to factorize() does not change.
class Cholesky {
 public:
  explicit Cholesky(CholeskyOptions options = {});
  ~Cholesky();
  Cholesky(Cholesky&&) noexcept;
  Cholesky& operator=(Cholesky&&) noexcept;

  // Numeric factorization; symbolic analysis first if the pattern is new. On failure the
  // status says whether A is singular (Mechanism) or has negative stiffness, and names the
  // reduced index of the weakest pivot in the message.
  Status factorize(const SparseMatrix& A);
  bool factorized() const;

  // X = A^{-1} B for several right-hand sides at once.
  Status solve(const Eigen::Ref<const Eigen::MatrixXd>& B, Eigen::Ref<Eigen::MatrixXd> X) const;
  // x = A^{-1} b for one vector of size(); reuses CHOLMOD workspace, no allocation.
  void solve(const double* b, double* x) const;

  // Parts of A^{-1} = P^T L^{-T} L^{-1} P (P A P^T = L L^T): x = L^{-1} b, L^{-T} b, P b, P^T b.
  // No allocation; x may alias b for L and Lt only.
  enum class Part { L, Lt, P, Pt };
  void solve_part(Part part, const double* b, double* x) const;

  // Approximate null vector of the last matrix that failed to factorize (inverse iteration on
  // A + eps diag(A)); empty if none or if A + eps diag(A) is itself indefinite.
  const Eigen::VectorXd& null_vector() const;

  int size() const;
  double min_pivot_ratio() const;  // min_j d_j / A_jj of the last successful factorization
  long analyses() const;           // symbolic analyses performed so far
  long factorizations() const;     // numeric factorizations performed so far

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stiffmap::fem
