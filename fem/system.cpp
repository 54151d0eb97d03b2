#include "fem/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "fem/status.hpp"

namespace stiffmap::fem {

System::System(const Model& model) : assembler_(model), dofs_(model) {
  K_ = assembler_.pattern();
  M_ = assembler_.pattern();
  Tt_ = dofs_.initial_Tt();
  // T = Tt^T with a map between value arrays: transpose the value indices themselves.
  SparseMatrix idx = Tt_;
  std::iota(idx.valuePtr(), idx.valuePtr() + idx.nonZeros(), 1.0);
  T_ = SparseMatrix(idx.transpose());
  T_.makeCompressed();
  if (T_.nonZeros() != Tt_.nonZeros()) throw ModelError("internal: T pattern mismatch");
  t_from_tt_.resize(T_.nonZeros());
  for (int k = 0; k < T_.nonZeros(); ++k) t_from_tt_[static_cast<int>(T_.valuePtr()[k]) - 1] = k;
  Kr_ = product_pattern(Tt_, product_pattern(K_, T_, false), true);
  Mr_ = Kr_;
  // Flat list of the products T_ia K_ij T_jb: the reduction is then a single pass, fused for
  // K and M, instead of two sparse-sparse products per matrix.
  const int* kp = K_.outerIndexPtr();
  const int* ki = K_.innerIndexPtr();
  const int* tp = Tt_.outerIndexPtr();  // column e of Tt = row e of T
  const int* ti = Tt_.innerIndexPtr();
  for (int j = 0; j < K_.cols(); ++j)
    for (int q = kp[j]; q < kp[j + 1]; ++q) {
      const int i = ki[q];
      for (int pa = tp[i]; pa < tp[i + 1]; ++pa)
        for (int pb = tp[j]; pb < tp[j + 1]; ++pb) {
          const int a = ti[pa], b = ti[pb];
          const int* begin = Kr_.innerIndexPtr() + Kr_.outerIndexPtr()[b];
          const int* end = Kr_.innerIndexPtr() + Kr_.outerIndexPtr()[b + 1];
          const int* it = std::lower_bound(begin, end, a);
          if (it == end || *it != a) throw ModelError("internal: K_r pattern incomplete");
          terms_.push_back({static_cast<int>(it - Kr_.innerIndexPtr()), q, pa, pb});
        }
    }
  std::sort(terms_.begin(), terms_.end(),
            [](const Term& x, const Term& y) { return x.dst < y.dst; });
  update(model);
}

void System::update(const Model& model) {
  if (model.topology_version() != dofs_.topology_version())
    throw ModelError("System used with a model of a different topology");
  assembler_.assemble(model, K_, M_);
  dofs_.update(model, Tt_);
  const double* tt = Tt_.valuePtr();
  double* t = T_.valuePtr();
  for (std::size_t k = 0; k < t_from_tt_.size(); ++k) t[t_from_tt_[k]] = tt[k];
  const double* k = K_.valuePtr();
  const double* m = M_.valuePtr();
  double* kr = Kr_.valuePtr();
  double* mr = Mr_.valuePtr();
  std::fill(kr, kr + Kr_.nonZeros(), 0.0);
  std::fill(mr, mr + Mr_.nonZeros(), 0.0);
  for (const Term& t : terms_) {
    const double w = tt[t.ta] * tt[t.tb];
    kr[t.dst] += w * k[t.src];
    mr[t.dst] += w * m[t.src];
  }
}

void System::reduce(const Eigen::Ref<const Eigen::MatrixXd>& f,
                    Eigen::Ref<Eigen::MatrixXd> fr) const {
  fr.noalias() = Tt_ * f;
}

void System::expand(const Eigen::Ref<const Eigen::MatrixXd>& q,
                    Eigen::Ref<Eigen::MatrixXd> u) const {
  u.noalias() = T_ * q;
}

std::string System::describe(const Eigen::VectorXd& q) const {
  if (q.size() != num_reduced() || q.size() == 0) return {};
  Eigen::Index imax = 0;
  const double amax = q.cwiseAbs().maxCoeff(&imax);
  if (!(amax > 0.0)) return {};
  std::vector<int> order(q.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return std::abs(q[a]) > std::abs(q[b]); });
  std::string out;
  for (std::size_t k = 0; k < order.size() && k < 8; ++k) {
    const double v = q[order[k]] / q[imax];
    if (std::abs(v) < 0.1) break;
    char buf[32];
    std::snprintf(buf, sizeof buf, " (%+.2f)", v);
    if (!out.empty()) out += ", ";
    out += dofs_.reduced_name(order[k]) + buf;
  }
  return out;
}

}  // namespace stiffmap::fem
