#pragma once

#include <Eigen/SparseCore>
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "fem/model.hpp"

namespace stiffmap::fem {

using SparseMatrix = Eigen::SparseMatrix<double>;  // column major, int indices

// Same size and the same compressed sparsity pattern (a symbolic analysis of one serves both).
inline bool same_pattern(const SparseMatrix& a, const SparseMatrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a.nonZeros() == b.nonZeros() &&
         a.isCompressed() && b.isCompressed() &&
         std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1, b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr());
}

// Maps the full DOF vector u (3 per node) to the independent unknowns q: u = T q.
// Built once per topology; update() only rewrites the values of T (pose-dependent slider
// directions and rigid-body offsets), never its sparsity pattern.
//
// Extended DOFs: the 3 n full DOFs followed by one slide unknown per slider. Each extended DOF
// is free (a column of T), fixed (a zero row) or a slave (a linear combination of others).
class DofMap {
 public:
  DofMap() = default;
  explicit DofMap(const Model& model);

  // Recomputes the values of Tt = T^T (stored column major: column e is row e of T).
  void update(const Model& model, SparseMatrix& Tt) const;
  // Tt with its final pattern and current values.
  const SparseMatrix& initial_Tt() const { return Tt0_; }

  int num_full() const { return n_full_; }
  int num_reduced() const { return n_reduced_; }
  // Reduced index of a full DOF, or -1 if fixed or slave.
  int reduced_index(int full_dof) const { return reduced_[full_dof]; }
  bool is_fixed(int full_dof) const { return kind_[full_dof] == Kind::Fixed; }
  bool is_slave(int full_dof) const { return kind_[full_dof] == Kind::Slave; }
  // "node 3 u_y", "slide of slider 1".
  std::string reduced_name(int reduced) const;
  static std::string full_name(int full_dof);
  std::uint64_t topology_version() const { return version_; }

 private:
  enum class Kind : std::uint8_t { Free, Fixed, Slave };
  struct Op {
    int dst;   // position in vals_ of the slave row entry
    int src;   // position in vals_ of the master row entry
    int slot;  // coefficient
  };
  std::vector<Kind> kind_;
  std::vector<int> reduced_;     // extended -> reduced, -1 if not free
  std::vector<int> ext_of_red_;  // reduced -> extended
  std::vector<int> row_ptr_;     // CSR of the extended T rows
  std::vector<int> slave_rows_;  // slave extended DOFs in dependency order
  std::vector<Op> ops_;
  mutable std::vector<double> vals_;
  mutable std::vector<double> coef_;
  // First coefficient slot of each MPC, pin, slider and rigid body (in Model order).
  std::vector<int> mpc_slot_, pin_slot_, slider_slot_, rigid_slot_;
  SparseMatrix Tt0_;
  int n_full_ = 0;
  int n_reduced_ = 0;
  std::uint64_t version_ = 0;

  void fill_coefficients(const Model& model) const;
};

}  // namespace stiffmap::fem
