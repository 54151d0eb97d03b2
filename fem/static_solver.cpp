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
  if (!refine_) return s;
  // One step of iterative refinement with the residual of the natural-form product: the solve
  // then answers the discrete problem rather than its K_r rounded to double (docs/fem.md).
  ku_.resize(system.num_full(), F.cols());
  system.stiffness_product(U, ku_);
  ku_ = F - ku_;
  rr_.resize(system.num_reduced(), F.cols());
  dq_.resize(system.num_reduced(), F.cols());
  system.reduce(ku_, rr_);
  s = chol_.solve(rr_, dq_);
  if (!s) return s;
  qr_ += dq_;
  system.expand(qr_, U);
  return s;
}

double StaticSolver::relative_residual(const System& system) {
  double worst = 0;
  uf_.resize(system.num_full(), qr_.cols());
  ku_.resize(system.num_full(), qr_.cols());
  rr_.resize(system.num_reduced(), qr_.cols());
  system.expand(qr_, uf_);
  system.stiffness_product(uf_, ku_);
  system.reduce(ku_, rr_);
  for (Eigen::Index c = 0; c < qr_.cols(); ++c) {
    const double f = fr_.col(c).norm();
    if (!(f > 0.0)) continue;
    worst = std::max(worst, (rr_.col(c) - fr_.col(c)).norm() / f);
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
