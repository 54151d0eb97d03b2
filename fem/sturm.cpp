#include "fem/sturm.hpp"

#include <Eigen/CholmodSupport>
#include <algorithm>
#include <cmath>

namespace stiffmap::fem {

namespace {

class LdltFactor : public Eigen::CholmodDecomposition<SparseMatrix, Eigen::Lower> {
 public:
  LdltFactor() {
    cholmod().print = 0;
    setMode(Eigen::CholmodLDLt);
    cholmod().final_ll = 0;
  }
  const cholmod_factor* L() const { return m_cholmodFactor; }
};

}  // namespace

struct SturmCount::Impl {
  LdltFactor factor;
  SparseMatrix A;
  bool analysed = false;
  long n_analyses = 0;
  long n_factorizations = 0;
};

SturmCount::SturmCount() : impl_(std::make_unique<Impl>()) {}
SturmCount::~SturmCount() = default;
SturmCount::SturmCount(SturmCount&&) noexcept = default;
SturmCount& SturmCount::operator=(SturmCount&&) noexcept = default;

int SturmCount::below(const SparseMatrix& K, const SparseMatrix& M, double sigma) {
  Impl& d = *impl_;
  if (same_pattern(K, M)) {
    if (!same_pattern(d.A, K)) {
      d.A = K;
      d.analysed = false;
    }
    const double* k = K.valuePtr();
    const double* m = M.valuePtr();
    double* a = d.A.valuePtr();
    for (Eigen::Index i = 0; i < d.A.nonZeros(); ++i) a[i] = k[i] - sigma * m[i];
  } else {
    SparseMatrix A = K - sigma * M;
    A.makeCompressed();
    if (!same_pattern(d.A, A)) d.analysed = false;
    d.A = std::move(A);
  }
  if (!d.analysed) {
    d.factor.analyzePattern(d.A);
    ++d.n_analyses;
    if (d.factor.info() != Eigen::Success) return -1;
    d.analysed = true;
  }
  d.factor.factorize(d.A);
  ++d.n_factorizations;
  if (d.factor.info() != Eigen::Success) return -1;
  const cholmod_factor* L = d.factor.L();
  if (L->is_super || L->is_ll) return -1;
  const int* p = static_cast<const int*>(L->p);
  const double* x = static_cast<const double*>(L->x);
  int negative = 0;
  for (std::size_t j = 0; j < L->n; ++j) {
    const double dj = x[p[j]];
    if (!std::isfinite(dj) || dj == 0.0) return -1;
    negative += dj < 0.0;
  }
  return negative;
}

long SturmCount::analyses() const { return impl_->n_analyses; }
long SturmCount::factorizations() const { return impl_->n_factorizations; }

}  // namespace stiffmap::fem
