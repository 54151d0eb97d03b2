#include "fem/static_solver.hpp"

#include <algorithm>

namespace stiffmap::fem {

StaticSolver::StaticSolver(CholeskyOptions options) : chol_(options) {}

Status StaticSolver::factorize(const System& system) {
  Status s = chol_.factorize(system.Kr());
  if (s.code == StatusCode::Mechanism) {
    const std::string motion = system.describe(chol_.null_vector());
    if (!motion.empty()) s.message += "; free motion: " + motion;
  }
  return s;
}

Status StaticSolver::solve(const System& system, const Eigen::Ref<const Eigen::MatrixXd>& F,
                           Eigen::Ref<Eigen::MatrixXd> U) {
  if (F.rows() != system.num_full() || U.rows() != system.num_full() || U.cols() != F.cols())
    return Status::failure(StatusCode::InvalidArgument, "StaticSolver::solve: size mismatch");
  fr_.resize(system.num_reduced(), F.cols());
  qr_.resize(system.num_reduced(), F.cols());
  system.reduce(F, fr_);
  Status s = chol_.solve(fr_, qr_);
  if (!s) return s;
  system.expand(qr_, U);
  return s;
}

double StaticSolver::relative_residual(const System& system) {
  double worst = 0;
  r_.resize(system.num_reduced());
  for (Eigen::Index c = 0; c < qr_.cols(); ++c) {
    const double f = fr_.col(c).norm();
    if (!(f > 0.0)) continue;
    r_.noalias() = system.Kr() * qr_.col(c);
    r_ -= fr_.col(c);
    worst = std::max(worst, r_.norm() / f);
  }
  return worst;
}

Status StaticSolver::compute(const System& system, const Eigen::Ref<const Eigen::MatrixXd>& F,
                             Eigen::Ref<Eigen::MatrixXd> U) {
  Status s = factorize(system);
  if (!s) return s;
  return solve(system, F, U);
}

}  // namespace stiffmap::fem
