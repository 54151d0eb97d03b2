#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>

#include "fem/certificate.hpp"
#include "fem/cholesky.hpp"
#include "fem/system.hpp"

namespace stiffmap::fem {

enum class EigenMethod {
  // Spectra SymGEigsShiftSolver, ShiftInvert mode: Lanczos in the M inner product.
  GeneralizedShiftInvert,
  // Same shift and factor, reduced to the standard problem L^{-1} P M P^T L^{-T} y = y / (lambda
  // - sigma) with P (K - sigma M) P^T = L L^T, solved by Spectra SymEigsSolver: no M products in
  // the orthogonalization (measured faster, see docs/fem.md).
  StandardShiftInvert,
  // Same standard-form operator and start vector, with the library's own Lanczos (full
  // reorthogonalization, no restart, workspace kept across calls): Spectra's convergence test after
  // ncv steps, the basis then extended up to min(n, 2 ncv). Falls back to StandardShiftInvert
  // (Modes::fallback) on breakdown or if not converged by then. See docs/fem.md.
  StandardLanczos,
};

struct EigenOptions {
  int num_modes = 6;
  EigenMethod method = EigenMethod::GeneralizedShiftInvert;
  // Shift sigma of (K - sigma M)^{-1} M. Default (NaN): 0 when K_r is positive definite, else a
  // small negative value (rigid-body modes); see docs/fem.md.
  double shift = std::numeric_limits<double>::quiet_NaN();
  int ncv = 0;  // Lanczos basis size; 0: min(n, max(2 k + 1, k + 8))
  int max_iterations = 1000;
  double tolerance = 1e-10;  // Spectra's relative Ritz residual tolerance
  // Warm start: previous M-normalised reduced modes (columns) of a model of the same topology;
  // their sum starts the Lanczos process. Ignored if null or of the wrong size.
  const Eigen::MatrixXd* start = nullptr;
  // A factorization of this very K_r (e.g. StaticSolver::cholesky() after factorize()): when the
  // shift is 0 it is used instead of factorizing K_r again. The caller keeps it current.
  const Cholesky* stiffness_factor = nullptr;
  // Systems with at most this many reduced DOFs go to the dense solver.
  int dense_below = 0;
  // After the solve: the mode residuals and the Sturm count of K - s M with s just above the
  // highest eigenvalue returned (Modes::certificate). When the count disagrees the solve is
  // redone cold with twice the basis, at most `retries` times; when modes are missing below s,
  // the redone solve works in the complement of the modes found (deflation). See docs/fem.md.
  bool certify = false;
  int retries = 3;
  // s = lambda_k (1 + sturm_margin); with a negative shift (rigid-body modes) and lambda_k zero
  // to round-off, lambda_k + 1e3 eps max_j K_jj / M_jj. The gap doubles (3 times at most) on
  // a zero pivot.
  double sturm_margin = 1e-6;
  // solve(System&): eigenvalues from the Rayleigh quotients x^T K x / x^T M_r x of the modes
  // with x^T K x summed element by element (docs/fem.md, "Precision").
  bool rayleigh_quotient = true;
};

struct Modes {
  Eigen::VectorXd eigenvalues;  // lambda = omega^2 [rad^2/s^2], ascending
  Eigen::MatrixXd shapes;       // reduced DOFs, columns M_r-orthonormal
  double shift = 0.0;           // sigma actually used (sparse path)
  long operations = 0;          // applications of (K - sigma M)^{-1} M
  long restarts = 0;            // Lanczos restarts
  bool fallback = false;        // StandardLanczos handed over to Spectra
  Certificate certificate;      // EigenOptions::certify

  Eigen::VectorXd frequencies_hz() const;  // sqrt(max(lambda, 0)) / 2 pi
};

// Lowest eigenpairs of K_r x = lambda M_r x by Spectra's SymGEigsShiftSolver in shift-invert
// mode, with (K_r - sigma M_r)^{-1} applied through CHOLMOD (symbolic analysis reused across
// calls while the pattern is unchanged).
class EigenSolver {
 public:
  explicit EigenSolver(CholeskyOptions options = {});
  ~EigenSolver();
  EigenSolver(EigenSolver&&) noexcept;
  EigenSolver& operator=(EigenSolver&&) noexcept;

  Status solve(const SparseMatrix& Kr, const SparseMatrix& Mr, const EigenOptions& options,
               Modes& out);
  // Then, if options.rayleigh_quotient, each eigenvalue is replaced by the Rayleigh quotient of
  // its mode with the strain energy in natural form (System::strain_energy), re-sorted.
  Status solve(const System& system, const EigenOptions& options, Modes& out);
  const Cholesky& cholesky() const;
  // Eigenvalues of K_r x = lambda M_r x below `lambda` (Sturm count, the certificate's L D L^T
  // and symbolic analysis); -1 on a zero or non-finite pivot (lambda on an eigenvalue).
  int count_below(const SparseMatrix& Kr, const SparseMatrix& Mr, double lambda);

 private:
  Status solve_standard(const Cholesky& chol, const SparseMatrix& Mr, const EigenOptions& options,
                        double sigma, bool warm, int ncv, Modes& out);
  // `deflate`: orthonormal columns in the standard form's space (eigenvectors of the operator)
  // that the Krylov space is kept orthogonal to; `seed` of the random start component.
  bool solve_lanczos(const Cholesky& chol, const SparseMatrix& Mr, const EigenOptions& options,
                     double sigma, bool warm, int ncv, Modes& out,
                     const Eigen::MatrixXd* deflate = nullptr, unsigned seed = 0);
  Status solve_uncertified(const SparseMatrix& Kr, const SparseMatrix& Mr,
                           const EigenOptions& options, Modes& out);
  Status certify(const SparseMatrix& Kr, const SparseMatrix& Mr, const EigenOptions& options,
                 const Cholesky* chol, double sigma, int ncv, Modes& out);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// EigenSolver::solve(System&)'s refinement: each eigenvalue replaced by the Rayleigh quotient of
// its mode, x^T K x (System::strain_energy) / x^T M_r x with mx = M_r * modes.shapes, then
// re-sorted; `full` becomes the modes at every full DOF (System::expand), in their new order.
void rayleigh_quotients(const System& system, const Eigen::MatrixXd& mx, Eigen::MatrixXd& full,
                        Modes& modes);

// Dense path (Eigen's GeneralizedSelfAdjointEigenSolver): all eigenpairs, the lowest k kept.
Status solve_dense_eigen(const SparseMatrix& Kr, const SparseMatrix& Mr, int num_modes, Modes& out);

}  // namespace stiffmap::fem
