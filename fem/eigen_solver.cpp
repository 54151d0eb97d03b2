#include "fem/eigen_solver.hpp"

#include <Spectra/SymEigsSolver.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Spectra/Util/SimpleRandom.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>
#include <variant>
#include <vector>

#include "fem/sturm.hpp"

namespace stiffmap::fem {

namespace {

// Spectra OpType concept: y = (K - sigma M)^{-1} x with a CHOLMOD factor kept across shifts
// and across solves (numeric refactorization only).
class ShiftInvertOp {
 public:
  using Scalar = double;

  ShiftInvertOp(Cholesky& chol, SparseMatrix& A) : chol_(chol), A_(A) {}

  void bind(const SparseMatrix& K, const SparseMatrix& M, const Cholesky* factor_of_K) {
    K_ = &K;
    M_ = &M;
    external_ = (factor_of_K && factor_of_K->factorized() && factor_of_K->size() == K.rows())
                    ? factor_of_K
                    : nullptr;
    shared_ = same_pattern(K, M);
    if (shared_ && !same_pattern(A_, K)) A_ = K;
    valid_ = false;
  }

  Eigen::Index rows() const { return K_->rows(); }
  Eigen::Index cols() const { return K_->cols(); }

  void set_shift(double sigma) {
    if (valid_ && sigma == sigma_) return;
    sigma_ = sigma;
    active_ = &chol_;
    if (sigma == 0.0 && external_) {
      active_ = external_;
      status_ = Status::success();
      valid_ = true;
      return;
    }
    if (shared_) {
      const double* k = K_->valuePtr();
      const double* m = M_->valuePtr();
      double* a = A_.valuePtr();
      for (Eigen::Index i = 0; i < A_.nonZeros(); ++i) a[i] = k[i] - sigma * m[i];
    } else {
      A_ = *K_ - sigma * *M_;
      A_.makeCompressed();
    }
    status_ = chol_.factorize(A_);
    valid_ = status_.ok();
  }

  void perform_op(const double* x_in, double* y_out) const { active_->solve(x_in, y_out); }

  const Status& status() const { return status_; }
  const Cholesky& active() const { return *active_; }

 private:
  Cholesky& chol_;
  const Cholesky* external_ = nullptr;
  const Cholesky* active_ = &chol_;
  SparseMatrix& A_;
  const SparseMatrix* K_ = nullptr;
  const SparseMatrix* M_ = nullptr;
  bool shared_ = false;
  bool valid_ = false;
  double sigma_ = 0.0;
  Status status_;
};

// Spectra BOpType concept: y = M x (full symmetric storage).
class MassOp {
 public:
  using Scalar = double;
  explicit MassOp(const SparseMatrix& M) : M_(M) {}
  Eigen::Index rows() const { return M_.rows(); }
  Eigen::Index cols() const { return M_.cols(); }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, M_.cols());
    Eigen::Map<Eigen::VectorXd> y(y_out, M_.rows());
    y.noalias() = M_ * x;
  }

 private:
  const SparseMatrix& M_;
};

// Spectra OpType for the standard form: y = L^{-1} P M P^T L^{-T} x.
class StandardOp {
 public:
  using Scalar = double;
  StandardOp(const Cholesky& chol, const SparseMatrix& M, Eigen::VectorXd& a, Eigen::VectorXd& b)
      : chol_(chol), M_(M), a_(a), b_(b) {}
  Eigen::Index rows() const { return M_.rows(); }
  Eigen::Index cols() const { return M_.cols(); }
  void perform_op(const double* x_in, double* y_out) const {
    chol_.solve_part(Cholesky::Part::Lt, x_in, a_.data());
    chol_.solve_part(Cholesky::Part::Pt, a_.data(), b_.data());
    a_.noalias() = M_ * b_;
    chol_.solve_part(Cholesky::Part::P, a_.data(), b_.data());
    chol_.solve_part(Cholesky::Part::L, b_.data(), y_out);
  }

 private:
  const Cholesky& chol_;
  const SparseMatrix& M_;
  Eigen::VectorXd& a_;
  Eigen::VectorXd& b_;
};

// Ascending order and a deterministic sign (largest component positive).
void finish(Modes& out) {
  const Eigen::Index k = out.eigenvalues.size();
  std::vector<int> order(k);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return out.eigenvalues[a] < out.eigenvalues[b]; });
  Eigen::VectorXd values(k);
  Eigen::MatrixXd shapes(out.shapes.rows(), k);
  for (Eigen::Index j = 0; j < k; ++j) {
    values[j] = out.eigenvalues[order[j]];
    shapes.col(j) = out.shapes.col(order[j]);
    Eigen::Index i = 0;
    shapes.col(j).cwiseAbs().maxCoeff(&i);
    if (shapes(i, j) < 0.0) shapes.col(j) *= -1.0;
  }
  out.eigenvalues = std::move(values);
  out.shapes = std::move(shapes);
}

// Runs one Spectra solve at ncv and, if it does not converge, once more with ncv doubled.
// `attempt` returns the Status of a finished solve, or the number of modes that converged.
template <class Attempt>
Status with_ncv_retry(int n, int k, int ncv, const EigenOptions& options, double sigma,
                      const std::string& what, Attempt attempt) {
  std::ostringstream attempts;
  for (int i = 0; i < 2; ++i) {
    try {
      const std::variant<Status, Eigen::Index> r = attempt(ncv);
      if (const auto* s = std::get_if<Status>(&r)) return *s;
      attempts << (i ? "; " : "") << "ncv=" << ncv << " maxit=" << options.max_iterations
               << " tol=" << options.tolerance << ": " << std::get<Eigen::Index>(r) << " of " << k
               << " converged";
    } catch (const std::exception& e) {
      attempts << (i ? "; " : "") << "ncv=" << ncv << ": " << e.what();
    }
    if (ncv == n) break;
    ncv = std::min(n, 2 * ncv);
  }
  return Status::failure(
      StatusCode::NoConvergence,
      what + " did not converge with sigma=" + std::to_string(sigma) + " (" + attempts.str() + ")");
}

// Spectra's counters into `out`, whose eigenpairs are set; checked, sorted.
template <class Solver>
Status accept(const Solver& eigs, double sigma, Modes& out) {
  out.shift = sigma;
  out.operations = eigs.num_operations();
  out.restarts = eigs.num_iterations();
  if (!out.eigenvalues.allFinite() || !out.shapes.allFinite())
    return Status::failure(StatusCode::NumericalIssue, "EigenSolver: non-finite result");
  finish(out);
  return Status::success();
}

}  // namespace

Eigen::VectorXd Modes::frequencies_hz() const {
  return eigenvalues.cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
}

struct EigenSolver::Impl {
  Cholesky chol;
  SparseMatrix A;
  ShiftInvertOp op;
  Eigen::VectorXd start, work_a, work_b;
  // StandardLanczos workspace, sized once per n.
  Eigen::MatrixXd V, Y, X, MX;
  Eigen::VectorXd alpha, beta, w, h, y0, random;
  unsigned random_seed = 0;
  SturmCount sturm;
  Eigen::MatrixXd deflate;
  Modes extra;
  Eigen::MatrixXd kx_all, mx_all;
  bool mx_current = false;  // mx_all = M_r * the shapes returned (set by certify)
  Eigen::MatrixXd rq_full;  // modes at every full DOF (Rayleigh quotients)
  bool sparse = false;      // the last solve_uncertified used the shift-invert factor below
  double sigma = 0;
  int ncv = 0;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> tridiag;
  std::vector<int> order;
  explicit Impl(CholeskyOptions o) : chol(o), op(chol, A) {}
};

EigenSolver::EigenSolver(CholeskyOptions options) : impl_(std::make_unique<Impl>(options)) {}
EigenSolver::~EigenSolver() = default;
EigenSolver::EigenSolver(EigenSolver&&) noexcept = default;
EigenSolver& EigenSolver::operator=(EigenSolver&&) noexcept = default;
const Cholesky& EigenSolver::cholesky() const { return impl_->chol; }
int EigenSolver::count_below(const SparseMatrix& Kr, const SparseMatrix& Mr, double lambda) {
  return impl_->sturm.below(Kr, Mr, lambda);
}

Status EigenSolver::solve_standard(const Cholesky& chol, const SparseMatrix& Mr,
                                   const EigenOptions& options, double sigma, bool warm, int ncv,
                                   Modes& out) {
  const int n = static_cast<int>(Mr.rows());
  const int k = options.num_modes;
  Impl& d = *impl_;
  d.work_a.resize(n);
  d.work_b.resize(n);
  StandardOp sop(chol, Mr, d.work_a, d.work_b);
  return with_ncv_retry(
      n, k, ncv, options, sigma, "EigenSolver (standard form): Lanczos",
      [&](int ncv) -> std::variant<Status, Eigen::Index> {
        Spectra::SymEigsSolver<StandardOp> eigs(sop, k, ncv);
        if (warm && d.start.allFinite() && d.start.norm() > 0.0) {
          // y0 = C L^T P x0 = L^{-1} P M x0: the start vector mapped to y, one power step ahead.
          Eigen::VectorXd y0(n);
          d.work_a.noalias() = Mr * d.start;
          chol.solve_part(Cholesky::Part::P, d.work_a.data(), d.work_b.data());
          chol.solve_part(Cholesky::Part::L, d.work_b.data(), y0.data());
          eigs.init(y0.data());
        } else {
          eigs.init();
        }
        const Eigen::Index nconv =
            eigs.compute(Spectra::SortRule::LargestMagn, options.max_iterations, options.tolerance);
        if (eigs.info() != Spectra::CompInfo::Successful || nconv < k) return nconv;
        const Eigen::VectorXd nu = eigs.eigenvalues();
        const Eigen::MatrixXd Y = eigs.eigenvectors();
        out.eigenvalues.resize(k);
        out.shapes.resize(n, k);
        for (int j = 0; j < k; ++j) {
          out.eigenvalues[j] = sigma + 1.0 / nu[j];
          chol.solve_part(Cholesky::Part::Lt, Y.col(j).data(), d.work_a.data());
          chol.solve_part(Cholesky::Part::Pt, d.work_a.data(), out.shapes.col(j).data());
          out.shapes.col(j) /= std::sqrt(out.shapes.col(j).dot(Mr * out.shapes.col(j)));
        }
        return accept(eigs, sigma, out);
      });
}

bool EigenSolver::solve_lanczos(const Cholesky& chol, const SparseMatrix& Mr,
                                const EigenOptions& options, double sigma, bool warm, int ncv,
                                Modes& out, const Eigen::MatrixXd* deflate, unsigned seed) {
  const int n = static_cast<int>(Mr.rows());
  const int k = options.num_modes;
  const int free_dim = n - (deflate ? static_cast<int>(deflate->cols()) : 0);
  if (free_dim < k) return false;
  ncv = std::min(ncv, free_dim);
  const int max_dim = std::min(free_dim, 2 * ncv);
  Impl& d = *impl_;
  d.work_a.resize(n);
  d.work_b.resize(n);
  d.w.resize(n);
  d.y0.resize(n);
  d.h.resize(max_dim);
  d.alpha.resize(max_dim);
  d.beta.resize(max_dim);
  d.V.resize(n, max_dim);
  if (d.random.size() != n || d.random_seed != seed) {
    Spectra::SimpleRandom<double> rng(seed);
    d.random = rng.random_vec(n);
    d.random /= d.random.norm();
    d.random_seed = seed;
  }
  const StandardOp sop(chol, Mr, d.work_a, d.work_b);
  if (warm && d.start.allFinite() && d.start.norm() > 0.0) {
    d.work_a.noalias() = Mr * d.start;
    chol.solve_part(Cholesky::Part::P, d.work_a.data(), d.work_b.data());
    chol.solve_part(Cholesky::Part::L, d.work_b.data(), d.y0.data());
    // A generic component, so that a mode absent from the previous pose's modes (one crossing in
    // from above, or decoupled from them) is still in the Krylov space.
    d.y0 += 1e-3 * d.y0.norm() * d.random;
  } else {
    d.y0 = d.random;
  }
  if (deflate) {
    for (int pass = 0; pass < 2; ++pass) d.y0.noalias() -= *deflate * (deflate->transpose() * d.y0);
  }
  const double y0_norm = d.y0.norm();
  if (!(y0_norm > 0.0) || !std::isfinite(y0_norm)) return false;
  d.V.col(0) = d.y0 / y0_norm;
  const double eps23 = std::pow(std::numeric_limits<double>::epsilon(), 2.0 / 3.0);
  long ops = 0;
  for (int j = 0; j < max_dim; ++j) {
    sop.perform_op(d.V.col(j).data(), d.w.data());
    ++ops;
    const double w_norm = d.w.norm();
    // Three-term recurrence, then one classical Gram-Schmidt pass against the whole basis
    // (full reorthogonalization).
    d.alpha[j] = d.V.col(j).dot(d.w);
    d.w -= d.alpha[j] * d.V.col(j);
    if (j > 0) d.w -= d.beta[j - 1] * d.V.col(j - 1);
    const auto Vj = d.V.leftCols(j + 1);
    auto h = d.h.head(j + 1);
    h.noalias() = Vj.transpose() * d.w;
    d.w.noalias() -= Vj * h;
    d.alpha[j] += h[j];
    if (deflate) d.w.noalias() -= *deflate * (deflate->transpose() * d.w);
    d.beta[j] = d.w.norm();
    const int m = j + 1;
    // Checks at ncv, then every second step: one costs about as much as an operator application
    // at 100-200 DOF (O(m^3) tridiagonal eigenvectors).
    if (m >= std::min(ncv, n) && ((m - ncv) % 2 == 0 || m == max_dim)) {
      d.tridiag.computeFromTridiagonal(d.alpha.head(m), d.beta.head(m - 1),
                                       Eigen::ComputeEigenvectors);
      if (d.tridiag.info() != Eigen::Success) return false;
      const Eigen::VectorXd& theta = d.tridiag.eigenvalues();  // ascending
      const Eigen::MatrixXd& S = d.tridiag.eigenvectors();
      // The k largest in magnitude, as Spectra's SortRule::LargestMagn.
      std::vector<int>& order = d.order;
      order.resize(m);
      std::iota(order.begin(), order.end(), 0);
      std::partial_sort(order.begin(), order.begin() + k, order.end(),
                        [&](int a, int b) { return std::abs(theta[a]) > std::abs(theta[b]); });
      bool converged = true;
      for (int i = 0; i < k && converged; ++i) {
        const double t = theta[order[i]];
        converged = std::abs(S(m - 1, order[i])) * d.beta[j] <
                    options.tolerance * std::max(eps23, std::abs(t));
      }
      if (converged) {
        d.Y.resize(m, k);
        out.eigenvalues.resize(k);
        for (int i = 0; i < k; ++i) {
          d.Y.col(i) = S.col(order[i]);
          out.eigenvalues[i] = sigma + 1.0 / theta[order[i]];
        }
        d.X.noalias() = d.V.leftCols(m) * d.Y;
        out.shapes.resize(n, k);
        for (int i = 0; i < k; ++i) {
          chol.solve_part(Cholesky::Part::Lt, d.X.col(i).data(), d.work_a.data());
          chol.solve_part(Cholesky::Part::Pt, d.work_a.data(), out.shapes.col(i).data());
        }
        // x^T M x = y^T C y = theta up to the converged residual (relative tolerance): no M
        // products needed for the normalization.
        for (int i = 0; i < k; ++i) out.shapes.col(i) /= std::sqrt(theta[order[i]]);
        if (!out.eigenvalues.allFinite() || !out.shapes.allFinite()) return false;
        out.shift = sigma;
        out.operations = ops;
        out.restarts = 0;
        out.fallback = false;
        finish(out);
        return true;
      }
    }
    if (m == max_dim) break;
    // Invariant subspace before convergence: Spectra restarts with a new vector; hand over.
    if (!(d.beta[j] > std::numeric_limits<double>::epsilon() * std::sqrt(n) * w_norm)) return false;
    d.V.col(j + 1) = d.w / d.beta[j];
  }
  return false;
}

Status EigenSolver::solve(const SparseMatrix& Kr, const SparseMatrix& Mr,
                          const EigenOptions& options, Modes& out) {
  out.certificate = Certificate{};
  impl_->sparse = false;
  impl_->mx_current = false;
  const Status st = solve_uncertified(Kr, Mr, options, out);
  if (!st.ok() || !options.certify) return st;
  return certify(Kr, Mr, options, impl_->sparse ? &impl_->op.active() : nullptr, impl_->sigma,
                 impl_->ncv, out);
}

Status EigenSolver::solve(const System& system, const EigenOptions& options, Modes& out) {
  const Status st = solve(system.Kr(), system.Mr(), options, out);
  if (!st.ok() || !options.rayleigh_quotient) return st;
  Impl& d = *impl_;
  const int k = static_cast<int>(out.eigenvalues.size());
  if (!d.mx_current || d.mx_all.cols() != k) d.mx_all.noalias() = system.Mr() * out.shapes;
  rayleigh_quotients(system, d.mx_all, d.rq_full, out);
  return st;
}

void rayleigh_quotients(const System& system, const Eigen::MatrixXd& mx, Eigen::MatrixXd& full,
                        Modes& modes) {
  const int k = static_cast<int>(modes.eigenvalues.size());
  full.resize(system.num_full(), k);
  system.expand(modes.shapes, full);
  for (int j = 0; j < k; ++j) {
    const double m = modes.shapes.col(j).dot(mx.col(j));
    if (m > 0.0) modes.eigenvalues[j] = system.strain_energy(full.col(j)) / m;
  }
  for (int j = 1; j < k; ++j)
    for (int i = j; i > 0 && modes.eigenvalues[i] < modes.eigenvalues[i - 1]; --i) {
      std::swap(modes.eigenvalues[i], modes.eigenvalues[i - 1]);
      modes.shapes.col(i).swap(modes.shapes.col(i - 1));
      full.col(i).swap(full.col(i - 1));
    }
}

Status EigenSolver::solve_uncertified(const SparseMatrix& Kr, const SparseMatrix& Mr,
                                      const EigenOptions& options, Modes& out) {
  const int n = static_cast<int>(Kr.rows());
  const int k = options.num_modes;
  out.fallback = false;
  if (Kr.rows() != Kr.cols() || Mr.rows() != n || Mr.cols() != n || k < 1 || k > n)
    return Status::failure(StatusCode::InvalidArgument,
                           "EigenSolver: need square K_r, M_r of equal size and 1 <= k <= n");
  int ncv = options.ncv > 0 ? options.ncv : std::max(2 * k + 1, k + 8);
  ncv = std::min(ncv, n);
  if (n <= options.dense_below || ncv <= k) return solve_dense_eigen(Kr, Mr, k, out);

  ShiftInvertOp& op = impl_->op;
  op.bind(Kr, Mr, options.stiffness_factor);
  std::vector<double> tried;
  double sigma = options.shift;
  if (std::isnan(sigma)) {
    // sigma = 0 if K_r is positive definite (the factor is then that of K_r itself), else a
    // small negative multiple of min_j K_jj / M_jj, an upper bound of the lowest eigenvalue.
    op.set_shift(0.0);
    tried.push_back(0.0);
    if (op.status().ok()) {
      sigma = 0.0;
    } else {
      double bound = INFINITY;
      for (int j = 0; j < n; ++j) {
        const double m = Mr.coeff(j, j);
        if (m > 0.0) bound = std::min(bound, std::abs(Kr.coeff(j, j)) / m);
      }
      if (!std::isfinite(bound) || bound <= 0.0) bound = 1.0;
      for (double f : {1e-8, 1e-6, 1e-4, 1e-2}) {
        sigma = -f * bound;
        op.set_shift(sigma);
        tried.push_back(sigma);
        if (op.status().ok()) break;
      }
    }
  } else {
    op.set_shift(sigma);
    tried.push_back(sigma);
  }
  auto shifts = [&] {
    std::ostringstream s;
    for (std::size_t i = 0; i < tried.size(); ++i) s << (i ? ", " : "") << tried[i];
    return s.str();
  };
  if (!op.status().ok())
    return Status::failure(
        op.status().code,
        "EigenSolver: K - sigma M not factorizable for sigma in {" + shifts() +
            "} (sigma must lie below the lowest eigenvalue): " + op.status().message);

  impl_->sparse = true;
  impl_->sigma = sigma;
  impl_->ncv = ncv;
  const bool warm = options.start && options.start->rows() == n && options.start->cols() > 0;
  if (warm) impl_->start = options.start->rowwise().sum();
  if (options.method == EigenMethod::StandardShiftInvert)
    return solve_standard(op.active(), Mr, options, sigma, warm, ncv, out);
  if (options.method == EigenMethod::StandardLanczos) {
    if (solve_lanczos(op.active(), Mr, options, sigma, warm, ncv, out)) return Status::success();
    const Status st = solve_standard(op.active(), Mr, options, sigma, warm, ncv, out);
    out.fallback = true;
    return st;
  }
  MassOp bop(Mr);
  return with_ncv_retry(
      n, k, ncv, options, sigma, "EigenSolver: Lanczos",
      [&](int ncv) -> std::variant<Status, Eigen::Index> {
        Spectra::SymGEigsShiftSolver<ShiftInvertOp, MassOp, Spectra::GEigsMode::ShiftInvert> eigs(
            op, bop, k, ncv, sigma);
        if (warm && impl_->start.allFinite() && impl_->start.norm() > 0.0)
          eigs.init(impl_->start.data());
        else
          eigs.init();
        const Eigen::Index nconv =
            eigs.compute(Spectra::SortRule::LargestMagn, options.max_iterations, options.tolerance);
        if (!op.status().ok()) return op.status();
        if (eigs.info() != Spectra::CompInfo::Successful || nconv < k) return nconv;
        out.eigenvalues = eigs.eigenvalues();
        out.shapes = eigs.eigenvectors();
        return accept(eigs, sigma, out);
      });
}

Status EigenSolver::certify(const SparseMatrix& Kr, const SparseMatrix& Mr,
                            const EigenOptions& options, const Cholesky* chol, double sigma,
                            int ncv, Modes& out) {
  const int n = static_cast<int>(Kr.rows());
  const int k = static_cast<int>(out.eigenvalues.size());
  Impl& d = *impl_;
  double scale = 0;
  for (int j = 0; j < n && sigma < 0; ++j) {
    const double m = Mr.coeff(j, j);
    if (m > 0.0) scale = std::max(scale, std::abs(Kr.coeff(j, j)) / m);
  }
  // With a negative shift (K_r singular: rigid-body modes, which come out at ~100 eps scale),
  // eigenvalues below `zero` are zero to round-off. With sigma >= 0 K_r - sigma M_r has
  // factorized by Cholesky, so every eigenvalue is above sigma and none is "zero".
  const double zero = sigma < 0 ? 1e3 * std::numeric_limits<double>::epsilon() * scale : 0.0;
  Certificate c;
  c.expected = k;
  for (int attempt = 0;; ++attempt) {
    c.retries = attempt;
    c.mode_residual = 0;
    d.kx_all.noalias() = Kr * out.shapes;
    d.mx_all.noalias() = Mr * out.shapes;
    d.mx_current = true;
    for (int j = 0; j < k; ++j) {
      const double kx = d.kx_all.col(j).norm(), mx = d.mx_all.col(j).norm();
      const double r = (d.kx_all.col(j) - out.eigenvalues[j] * d.mx_all.col(j)).norm();
      c.mode_residual = std::max(c.mode_residual, r / std::max(kx, zero * mx));
    }
    const double top = out.eigenvalues[k - 1];
    const double gap = std::abs(top) > zero ? options.sturm_margin * std::abs(top) : zero;
    c.found = -1;
    for (int p = 0; p < 4 && c.found < 0; ++p) {
      c.sigma = top + gap * (1 << p);
      c.found = d.sturm.below(Kr, Mr, c.sigma);
    }
    if (c.found == k && c.mode_residual <= kModeResidualBound) {
      c.status = Certification::Certified;
      break;
    }
    c.status = c.found < 0    ? Certification::CountFailed
               : c.found != k ? Certification::CountMismatch
                              : Certification::Residual;
    // A residual above its bound or a zero pivot is round-off in K and M: a new solve of the
    // same matrices does not change it.
    if (c.status != Certification::CountMismatch || attempt >= options.retries || !chol) break;
    d.mx_current = false;
    // Redo cold with a larger basis and a new start vector; when modes are missing below s,
    // in the complement of those found (y = L^{-1} P M x spans the same as the operator's
    // eigenvectors), then keep the lowest k of both sets.
    const int ncv_retry = std::min(n, ncv << (attempt + 1));
    const unsigned seed = static_cast<unsigned>(attempt + 1);
    EigenOptions o = options;
    o.start = nullptr;
    bool ok = false;
    if (c.found > k) {
      d.deflate.resize(n, k);
      d.work_a.resize(n);
      for (int j = 0; j < k; ++j) {
        d.work_b.noalias() = Mr * out.shapes.col(j);
        chol->solve_part(Cholesky::Part::P, d.work_b.data(), d.work_a.data());
        chol->solve_part(Cholesky::Part::L, d.work_a.data(), d.deflate.col(j).data());
      }
      d.deflate = Eigen::HouseholderQR<Eigen::MatrixXd>(d.deflate).householderQ() *
                  Eigen::MatrixXd::Identity(n, k);
      const Eigen::MatrixXd deflate = d.deflate;
      ok = solve_lanczos(*chol, Mr, o, sigma, false, ncv_retry, d.extra, &deflate, seed);
      if (ok) {
        const Eigen::Index m = k + d.extra.eigenvalues.size();
        Eigen::VectorXd values(m);
        Eigen::MatrixXd shapes(n, m);
        values << out.eigenvalues, d.extra.eigenvalues;
        shapes << out.shapes, d.extra.shapes;
        std::vector<int> order(m);
        std::iota(order.begin(), order.end(), 0);
        std::sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b]; });
        for (int j = 0; j < k; ++j) {
          out.eigenvalues[j] = values[order[j]];
          out.shapes.col(j) = shapes.col(order[j]);
        }
        out.operations += d.extra.operations;
      }
    }
    if (!ok) {
      const long before = out.operations;
      ok = solve_lanczos(*chol, Mr, o, sigma, false, ncv_retry, out, nullptr, seed);
      if (!ok) ok = solve_standard(*chol, Mr, o, sigma, false, ncv_retry, out).ok();
      out.operations += before;
    }
    if (!ok) break;
  }
  out.certificate = c;
  return Status::success();
}

Status solve_dense_eigen(const SparseMatrix& Kr, const SparseMatrix& Mr, int num_modes,
                         Modes& out) {
  const Eigen::Index n = Kr.rows();
  if (Kr.cols() != n || Mr.rows() != n || Mr.cols() != n || num_modes < 1 || num_modes > n)
    return Status::failure(StatusCode::InvalidArgument,
                           "solve_dense_eigen: need square K_r, M_r of equal size and 1 <= k <= n");
  const Eigen::MatrixXd K = Eigen::MatrixXd(Kr).selfadjointView<Eigen::Lower>();
  const Eigen::MatrixXd M = Eigen::MatrixXd(Mr).selfadjointView<Eigen::Lower>();
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K, M);
  if (es.info() != Eigen::Success)
    return Status::failure(StatusCode::NotPositiveDefinite,
                           "solve_dense_eigen: M is not positive definite or QR did not converge");
  out.eigenvalues = es.eigenvalues().head(num_modes);
  out.shapes = es.eigenvectors().leftCols(num_modes);
  out.shift = 0.0;
  out.operations = 0;
  out.restarts = 0;
  out.fallback = false;
  finish(out);
  return Status::success();
}

}  // namespace stiffmap::fem
