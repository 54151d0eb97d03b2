#pragma once

#include <Eigen/Core>

#include "fem/cholesky.hpp"
#include "fem/system.hpp"

namespace stiffmap::fem {

// K_r q = T^T F for several load cases (columns of F), then U = T q at every full DOF.
// factorize() reuses the symbolic analysis while the pattern of K_r is unchanged, which is
// always the case for one System.
class StaticSolver {
 public:
  explicit StaticSolver(CholeskyOptions options = {});

  // On a mechanism the message names the free motion (largest components of the null vector).
  Status factorize(const System& system);
  // F: num_full x cases (loads on full DOFs), U: num_full x cases.
  Status solve(const System& system, const Eigen::Ref<const Eigen::MatrixXd>& F,
               Eigen::Ref<Eigen::MatrixXd> U);
  // factorize() then solve().
  Status compute(const System& system, const Eigen::Ref<const Eigen::MatrixXd>& F,
                 Eigen::Ref<Eigen::MatrixXd> U);

  // max over the load cases of the last solve() of ||K_r q - f_r|| / ||f_r|| (reduced; 0 for a
  // zero load), K_r q by System::stiffness_product; compared with kStaticResidualBound by the
  // caller.
  double relative_residual(const System& system);

  // One step of iterative refinement after each solve, with the residual of
  // System::stiffness_product (on by default; docs/fem.md, "Precision").
  void set_refinement(bool on) { refine_ = on; }

  const Cholesky& cholesky() const { return chol_; }
  const Eigen::MatrixXd& reduced_solution() const { return qr_; }

 private:
  Cholesky chol_;
  Eigen::MatrixXd fr_, qr_, uf_, ku_, rr_, dq_;
  bool refine_ = true;
};

}  // namespace stiffmap::fem
