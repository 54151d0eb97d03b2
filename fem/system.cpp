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
  KT_ = product_pattern(K_, T_, false);
  MT_ = KT_;
  Kr_ = product_pattern(Tt_, KT_, true);
  Mr_ = Kr_;
  work_full_ = Eigen::VectorXd::Zero(num_full());
  work_red_ = Eigen::VectorXd::Zero(num_reduced());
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
  multiply_into(K_, T_, KT_, work_full_);
  multiply_into(M_, T_, MT_, work_full_);
  multiply_into(Tt_, KT_, Kr_, work_red_);
  multiply_into(Tt_, MT_, Mr_, work_red_);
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
