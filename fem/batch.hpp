#pragma once
// Many systems of one sparsity pattern at once (issue 13; docs/fem.md, "Batched evaluation").
// Structure of arrays: value i of lane l is at [i * kLanes + l], one SIMD lane a system. The
// ordering and the symbolic analysis are CHOLMOD's; the numeric LDL^T, the solves and the Lanczos
// iteration are written here, because no installed library factors many same-pattern matrices
// at once. Every lane runs its own control flow (a lane that has converged stops), so a lane's
// numbers do not depend on the other lanes of its batch.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "fem/certificate.hpp"
#include "fem/dof_map.hpp"

namespace stiffmap::fem {

inline constexpr int kLanes = 8;
using LaneMask = std::uint32_t;  // bit l set: lane l takes part
inline constexpr LaneMask kAllLanes = (LaneMask{1} << kLanes) - 1;

template <class T>
using PerLane = std::array<T, kLanes>;

// The instruction set of the batched kernels on this machine: "avx512", "avx2" or "generic",
// chosen at the first call; STIFFMAP_SIMD=avx2 or generic forces a lower one (tests compare them).
const char* batch_isa();
// Switches every batched kernel of the process to `isa` ("avx512", "avx2", "generic"), for tests
// and benchmarks comparing them; false (nothing changed) if this machine cannot run it.
bool set_batch_isa(const char* isa);

// LDL^T of the kLanes matrices A_l = K_l - sigma_l M_l, K_l and M_l symmetric with one pattern
// (lower triangle of `pattern`, compressed; values in the pattern's value order).
class BatchLdlt {
 public:
  BatchLdlt();
  ~BatchLdlt();
  BatchLdlt(BatchLdlt&&) noexcept;
  BatchLdlt& operator=(BatchLdlt&&) noexcept;
  BatchLdlt(const BatchLdlt&);  // the symbolic analysis is shared, the numbers copied

  // CHOLMOD's ordering and simplicial symbolic analysis of the pattern; false if it fails.
  // Kept (nothing done) while the pattern is the same.
  bool analyze(const SparseMatrix& pattern);
  bool analyzed() const;
  int size() const;
  long factor_nonzeros() const;  // of L, diagonal included

  // k, m: nnz x kLanes values (m null: A_l = K_l); sigma: kLanes shifts (null: all 0). Lanes
  // outside `lanes` are left as they were.
  void factorize(const double* k, const double* m, const double* sigma, LaneMask lanes = kAllLanes);
  // After factorize, per lane: the count of negative pivots d_j (eigenvalues of K x = l M x
  // below sigma, Sylvester), -1 on a zero or non-finite pivot.
  PerLane<int> negative_pivots() const;
  // Per lane: min_j d_j / A_jj, the pivot test of fem::Cholesky (CholeskyOptions).
  PerLane<double> min_pivot_ratio() const;

  // n x kLanes vectors. x = A^{-1} b (x may alias b).
  void solve(const double* b, double* x) const;
  // The standard form of A^{-1} M for A = P^T L D L^T P positive definite:
  // y = D^{-1/2} L^{-1} P b, and x = P^T L^{-T} D^{-1/2} y (each may alias its input).
  void half_solve(const double* b, double* y) const;
  void half_solve_t(const double* y, double* x) const;
  // CHOLMOD's fill-reducing permutation: row k of P A P^T is row perm[k] of A (null before
  // analyze). The solves share one workspace: one thread at a time per object.
  const int* permutation() const;
  // The sigma_l of the last factorization of each lane (0 where M was null).
  const PerLane<double>& shifts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// y = A x for the kLanes symmetric matrices given by the lower triangle of `pattern` and SoA
// `values`; x, y: n x kLanes, `cols` such vectors one after another (n * kLanes apart).
void batch_symv(const SparseMatrix& pattern, const double* values, const double* x, double* y,
                int cols = 1);

struct BatchEigenOptions {
  PerLane<int> num_modes{};  // 0: the lane is not solved
  int ncv = 0;               // as EigenOptions: 0 -> min(n, max(2 k + 1, k + 8)) for each lane
  double tolerance = 1e-10;  // EigenOptions::tolerance
  // n x kLanes start vectors in x space (a warm start, as EigenSolver's sum of previous modes,
  // plus the same 1e-3 random component), or null: the cold start of EigenSolver's own Lanczos.
  const double* start = nullptr;
};

struct BatchModes {
  PerLane<Eigen::VectorXd> eigenvalues;  // ascending, sigma + 1/theta (no Rayleigh quotient)
  PerLane<Eigen::MatrixXd> shapes;       // n x k, M-normalised as EigenSolver's (1/sqrt(theta))
  PerLane<long> operations{};
  LaneMask converged = 0;  // lanes whose Lanczos converged (the others: solve them one by one)
};

// Lowest modes of K_l x = lambda M_l x for each lane, `factor` holding K_l (sigma 0, positive
// definite), by the algorithm of EigenSolver's StandardLanczos (full reorthogonalization, the
// convergence test at ncv and every second step after, the basis up to min(n, 2 ncv)).
void batch_lanczos(const BatchLdlt& factor, const SparseMatrix& pattern, const double* m_values,
                   const BatchEigenOptions& options, BatchModes& out);

// The certificate of EigenSolver (mode residuals ||K x - lambda M x|| / ||K x|| and the Sturm
// count of K - s M at s = lambda_k (1 + margin), the gap doubled up to 3 times on a zero pivot)
// for the lanes in `lanes`; `sturm` is a BatchLdlt of the pattern used as workspace. No retries:
// a lane that is not certified is redone by the one-system path.
void batch_certify(const SparseMatrix& pattern, const double* k_values, const double* m_values,
                   const BatchModes& modes, LaneMask lanes, double sturm_margin, BatchLdlt& sturm,
                   PerLane<Certificate>& out);

}  // namespace stiffmap::fem
