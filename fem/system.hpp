#pragma once

#include <Eigen/Core>
#include <string>

#include "fem/assembly.hpp"
#include "fem/dof_map.hpp"
#include "fem/model.hpp"

namespace stiffmap::fem {

// Per-topology workspace (the "Data" of a Model): full K and M, the constraint matrix T, the
// reduced K_r = T^T K T and M_r = T^T M T, all with patterns fixed at construction. update()
// recomputes every value for the model's current configuration without allocating. One per
// thread.
class System {
 public:
  explicit System(const Model& model);

  void update(const Model& model);

  const SparseMatrix& K() const { return K_; }
  const SparseMatrix& M() const { return M_; }
  const SparseMatrix& T() const { return T_; }  // full x reduced
  const SparseMatrix& Kr() const { return Kr_; }
  const SparseMatrix& Mr() const { return Mr_; }
  const DofMap& dof_map() const { return dofs_; }
  int num_full() const { return dofs_.num_full(); }
  int num_reduced() const { return dofs_.num_reduced(); }

  // f_r = T^T f (loads on slave DOFs are carried to their masters; loads on fixed DOFs vanish).
  void reduce(const Eigen::Ref<const Eigen::MatrixXd>& f, Eigen::Ref<Eigen::MatrixXd> fr) const;
  // u = T q: displacements or mode shapes at every node.
  void expand(const Eigen::Ref<const Eigen::MatrixXd>& q, Eigen::Ref<Eigen::MatrixXd> u) const;
  // F = K U for full-DOF columns, element by element from the element deformations (elongation,
  // end rotations relative to the chord) plus the ground springs: K U in exact arithmetic, but
  // its rounding is relative to the deformations instead of |K| |U|, so the nearly rigid motion
  // of a stiff member on a fine mesh keeps its accuracy (docs/fem.md, "Precision").
  void stiffness_product(const Eigen::Ref<const Eigen::MatrixXd>& U,
                         Eigen::Ref<Eigen::MatrixXd> F) const;
  // u^T K u as a sum of element strain energies and spring energies (non-negative terms).
  double strain_energy(const Eigen::Ref<const Eigen::VectorXd>& u) const;

  // The largest components of a reduced vector, e.g. "node 4 u_y (+1.00), node 5 u_y (+0.50)".
  std::string describe(const Eigen::VectorXd& q) const;

 private:
  Assembler assembler_;
  DofMap dofs_;
  // One term T_ia K_ij T_jb of K_r(a, b) = sum_ij T_ia K_ij T_jb (same for M: shared patterns).
  struct Term {
    int dst;  // value index in Kr_ / Mr_
    int src;  // value index in K_ / M_
    int ta;   // value index in Tt_ of T_ia
    int tb;   // value index in Tt_ of T_jb
  };
  // Element in natural form: axial ea, end moments [kaa kab; kab kaa] on the end rotations
  // relative to the chord; c, s the direction, d1, d2 the first full DOF of each node.
  struct Natural {
    int d1, d2;
    double c, s, inv_L, ea, kaa, kab;
  };
  struct Spring {
    int dof;
    double k;
  };
  SparseMatrix K_, M_, T_, Tt_, Kr_, Mr_;
  std::vector<Natural> natural_;
  std::vector<Spring> springs_;
  std::vector<int> t_from_tt_;  // value index in T_ of each value of Tt_
  std::vector<Term> terms_;
};

}  // namespace stiffmap::fem
