#include "fem/cholesky.hpp"

#include <Eigen/CholmodSupport>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace stiffmap::fem {

namespace {

using Decomposition = Eigen::CholmodDecomposition<SparseMatrix, Eigen::Lower>;

// Exposes the cholmod_factor held by Eigen's wrapper, for the pivots and cholmod_solve2.
class Factor : public Decomposition {
 public:
  explicit Factor(CholmodMode mode) {
    cholmod().print = 0;
    switch (mode) {
      case CholmodMode::Simplicial:
        setMode(Eigen::CholmodSimplicialLLt);
        break;
      case CholmodMode::Supernodal:
        setMode(Eigen::CholmodSupernodalLLt);
        break;
      case CholmodMode::Auto:
        setMode(Eigen::CholmodAuto);
        break;
    }
    cholmod().final_ll = 1;
  }
  ~Factor() {
    cholmod_free_dense(&x_, &cholmod());
    cholmod_free_dense(&y_, &cholmod());
    cholmod_free_dense(&e_, &cholmod());
  }
  Factor(const Factor&) = delete;
  Factor& operator=(const Factor&) = delete;

  cholmod_factor* L() const { return m_cholmodFactor; }

  // Pivot d_k (of L L^T or L D L^T) in factor order k, with perm[k] its original index.
  template <typename F>
  void for_each_pivot(F&& f) const {
    const cholmod_factor* L = m_cholmodFactor;
    const int* perm = static_cast<const int*>(L->Perm);
    const double* x = static_cast<const double*>(L->x);
    auto orig = [&](int k) { return perm ? perm[k] : k; };
    if (L->is_super) {
      const int* super = static_cast<const int*>(L->super);
      const int* pi = static_cast<const int*>(L->pi);
      const int* px = static_cast<const int*>(L->px);
      for (std::size_t s = 0; s < L->nsuper; ++s) {
        const int nrow = pi[s + 1] - pi[s];
        for (int k = super[s]; k < super[s + 1]; ++k) {
          const double l = x[px[s] + (k - super[s]) * nrow + (k - super[s])];
          f(k, orig(k), l * l);
        }
      }
    } else {
      const int* p = static_cast<const int*>(L->p);
      for (std::size_t k = 0; k < L->n; ++k) {
        const double l = x[p[k]];
        f(static_cast<int>(k), orig(static_cast<int>(k)), L->is_ll ? l * l : l);
      }
    }
  }

  void solve_raw(const double* b, double* out, int ncols, int sys = CHOLMOD_A) const {
    cholmod_dense B;
    B.nrow = L()->n;
    B.ncol = static_cast<std::size_t>(ncols);
    B.nzmax = B.nrow * B.ncol;
    B.d = B.nrow;
    B.x = const_cast<double*>(b);
    B.z = nullptr;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    cholmod_solve2(sys, L(), &B, nullptr, &x_, nullptr, &y_, &e_,
                   &const_cast<Factor*>(this)->cholmod());
    const double* r = static_cast<const double*>(x_->x);
    std::copy(r, r + B.nzmax, out);
  }

 private:
  mutable cholmod_dense* x_ = nullptr;
  mutable cholmod_dense* y_ = nullptr;
  mutable cholmod_dense* e_ = nullptr;
};

}  // namespace

struct Cholesky::Impl {
  CholeskyOptions options;
  Factor factor;
  std::vector<int> outer, inner;  // pattern of the analysed matrix
  Eigen::VectorXd diag;
  Eigen::VectorXd null;
  bool analysed = false;
  bool ok = false;
  double min_ratio = 0.0;
  long n_analyses = 0;
  long n_factorizations = 0;

  explicit Impl(CholeskyOptions o) : options(o), factor(o.mode) {}

  bool same_pattern(const SparseMatrix& A) const {
    if (!analysed || A.rows() != static_cast<Eigen::Index>(outer.size()) - 1) return false;
    if (!std::equal(outer.begin(), outer.end(), A.outerIndexPtr())) return false;
    return std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
  }

  void analyse(const SparseMatrix& A) {
    factor.analyzePattern(A);
    outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.cols() + 1);
    inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
    diag.resize(A.rows());
    analysed = factor.info() == Eigen::Success;
    ++n_analyses;
  }

  // Inverse iteration on A + eps D, D = diag(A): converges to the (near) null space of A.
  void compute_null_vector(const SparseMatrix& A) {
    null.resize(0);
    const int n = static_cast<int>(A.rows());
    SparseMatrix R = A;
    const double scale = diag.cwiseAbs().maxCoeff();
    for (int j = 0; j < n; ++j)
      R.coeffRef(j, j) += 1e-9 * std::max(std::abs(diag[j]), 1e-12 * scale);
    Decomposition d;
    d.setMode(Eigen::CholmodSimplicialLLt);
    d.cholmod().print = 0;
    d.compute(R);
    if (d.info() != Eigen::Success) return;
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i)
      v[i] = 1.0 + 0.1 * std::sin(1.0 + i);  // generic, not orthogonal to any mode
    for (int it = 0; it < 4; ++it) {
      v = d.solve(v);
      v /= v.norm();
    }
    null = v;
  }

  Status factorize(const SparseMatrix& A) {
    ok = false;
    if (A.rows() != A.cols() || !A.isCompressed())
      return Status::failure(StatusCode::InvalidArgument,
                             "Cholesky: matrix must be square and compressed");
    if (A.rows() == 0)
      return Status::failure(StatusCode::InvalidArgument, "Cholesky: empty matrix");
    if (!same_pattern(A)) analyse(A);
    if (!analysed)
      return Status::failure(StatusCode::NumericalIssue, "CHOLMOD symbolic analysis failed");
    const int n = static_cast<int>(A.rows());
    for (int j = 0; j < n; ++j) {
      const int* b = A.innerIndexPtr() + A.outerIndexPtr()[j];
      const int* e = A.innerIndexPtr() + A.outerIndexPtr()[j + 1];
      const int* it = std::lower_bound(b, e, j);
      diag[j] = (it != e && *it == j) ? A.valuePtr()[it - A.innerIndexPtr()] : 0.0;
    }
    factor.factorize(A);
    ++n_factorizations;
    int weakest = -1;
    if (factor.info() == Eigen::Success) {
      min_ratio = INFINITY;
      factor.for_each_pivot([&](int, int j, double d) {
        const double r = diag[j] > 0.0 ? d / diag[j] : -INFINITY;
        if (r < min_ratio) {
          min_ratio = r;
          weakest = j;
        }
      });
      if (std::isfinite(min_ratio) && min_ratio >= options.pivot_tolerance) {
        ok = true;
        null.resize(0);
        return Status::success();
      }
    } else {
      const cholmod_factor* L = factor.L();
      const int* perm = static_cast<const int*>(L->Perm);
      const int k = static_cast<int>(L->minor);
      weakest = (k < n) ? (perm ? perm[k] : k) : -1;
      min_ratio = -INFINITY;
    }
    compute_null_vector(A);
    const std::string where =
        weakest >= 0 ? " (weakest pivot at reduced DOF " + std::to_string(weakest) + ")" : "";
    if (null.size() == 0)
      return Status::failure(StatusCode::NotPositiveDefinite,
                             "matrix is not positive definite (negative stiffness?)" + where);
    return Status::failure(StatusCode::Mechanism, "matrix is singular: mechanism" + where);
  }
};

Cholesky::Cholesky(CholeskyOptions options) : impl_(std::make_unique<Impl>(options)) {}
Cholesky::~Cholesky() = default;
Cholesky::Cholesky(Cholesky&&) noexcept = default;
Cholesky& Cholesky::operator=(Cholesky&&) noexcept = default;

Status Cholesky::factorize(const SparseMatrix& A) { return impl_->factorize(A); }
bool Cholesky::factorized() const { return impl_->ok; }

Status Cholesky::solve(const Eigen::Ref<const Eigen::MatrixXd>& B,
                       Eigen::Ref<Eigen::MatrixXd> X) const {
  if (!impl_->ok)
    return Status::failure(StatusCode::InvalidArgument, "Cholesky::solve without a factorization");
  if (B.rows() != size() || X.rows() != size() || X.cols() != B.cols())
    return Status::failure(StatusCode::InvalidArgument, "Cholesky::solve: size mismatch");
  if (B.cols() == 0) return Status::success();
  if (B.outerStride() == B.rows() && X.outerStride() == X.rows()) {
    impl_->factor.solve_raw(B.data(), X.data(), static_cast<int>(B.cols()));
  } else {
    const Eigen::MatrixXd b = B;
    Eigen::MatrixXd x(B.rows(), B.cols());
    impl_->factor.solve_raw(b.data(), x.data(), static_cast<int>(B.cols()));
    X = x;
  }
  if (impl_->factor.cholmod().status < CHOLMOD_OK || !X.allFinite())
    return Status::failure(StatusCode::NumericalIssue, "CHOLMOD solve failed");
  return Status::success();
}

void Cholesky::solve(const double* b, double* x) const { impl_->factor.solve_raw(b, x, 1); }

void Cholesky::solve_part(Part part, const double* b, double* x) const {
  const cholmod_factor* L = impl_->factor.L();
  if (L->is_super || !L->is_ll || L->itype != CHOLMOD_INT || L->xtype != CHOLMOD_REAL) {
    static constexpr int sys[4] = {CHOLMOD_L, CHOLMOD_Lt, CHOLMOD_P, CHOLMOD_Pt};
    impl_->factor.solve_raw(b, x, 1, sys[static_cast<int>(part)]);
    return;
  }
  // Simplicial LL^T: column j holds L_jj first, then its off-diagonal entries. Done here rather
  // than by cholmod_solve2, whose per-call setup dominates at a few hundred DOF.
  const int n = static_cast<int>(L->n);
  const int* perm = static_cast<const int*>(L->Perm);
  const int* p = static_cast<const int*>(L->p);
  const int* nz = static_cast<const int*>(L->nz);
  const int* li = static_cast<const int*>(L->i);
  const double* lx = static_cast<const double*>(L->x);
  switch (part) {
    case Part::L:
      if (x != b) std::copy(b, b + n, x);
      for (int j = 0; j < n; ++j) {
        const double xj = x[j] / lx[p[j]];
        x[j] = xj;
        for (int k = p[j] + 1, e = p[j] + nz[j]; k < e; ++k) x[li[k]] -= lx[k] * xj;
      }
      break;
    case Part::Lt:
      if (x != b) std::copy(b, b + n, x);
      for (int j = n - 1; j >= 0; --j) {
        double s = x[j];
        for (int k = p[j] + 1, e = p[j] + nz[j]; k < e; ++k) s -= lx[k] * x[li[k]];
        x[j] = s / lx[p[j]];
      }
      break;
    case Part::P:
      for (int k = 0; k < n; ++k) x[k] = b[perm ? perm[k] : k];
      break;
    case Part::Pt:
      for (int k = 0; k < n; ++k) x[perm ? perm[k] : k] = b[k];
      break;
  }
}

const Eigen::VectorXd& Cholesky::null_vector() const { return impl_->null; }
int Cholesky::size() const { return static_cast<int>(impl_->diag.size()); }
double Cholesky::min_pivot_ratio() const { return impl_->min_ratio; }
long Cholesky::analyses() const { return impl_->n_analyses; }
long Cholesky::factorizations() const { return impl_->n_factorizations; }

}  // namespace stiffmap::fem
