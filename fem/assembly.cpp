#include "fem/assembly.hpp"

#include <algorithm>

#include "fem/status.hpp"

namespace stiffmap::fem {

namespace {

int value_index(const SparseMatrix& A, int row, int col) {
  const int* begin = A.innerIndexPtr() + A.outerIndexPtr()[col];
  const int* end = A.innerIndexPtr() + A.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  if (it == end || *it != row) throw ModelError("internal: entry missing from sparsity pattern");
  return static_cast<int>(it - A.innerIndexPtr());
}

SparseMatrix ones_like(const SparseMatrix& A) {
  SparseMatrix B = A;
  std::fill(B.valuePtr(), B.valuePtr() + B.nonZeros(), 1.0);
  return B;
}

}  // namespace

Assembler::Assembler(const Model& model) {
  const int n = model.num_dofs();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(36 * model.beams().size() + n);
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 0.0);
  auto element_dofs = [&](const Beam& b) {
    std::array<int, 6> d{};
    for (int k = 0; k < 3; ++k) {
      d[k] = kDofsPerNode * b.n1 + k;
      d[3 + k] = kDofsPerNode * b.n2 + k;
    }
    return d;
  };
  for (const Beam& b : model.beams()) {
    const auto d = element_dofs(b);
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) t.emplace_back(d[i], d[j], 0.0);
  }
  pattern_.resize(n, n);
  pattern_.setFromTriplets(t.begin(), t.end());
  pattern_.makeCompressed();
  for (const Beam& b : model.beams()) {
    const auto d = element_dofs(b);
    std::array<int, 36> pos{};
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) pos[6 * j + i] = value_index(pattern_, d[i], d[j]);
    beam_pos_.push_back(pos);
  }
  diag_pos_.resize(n);
  for (int i = 0; i < n; ++i) diag_pos_[i] = value_index(pattern_, i, i);
}

void Assembler::assemble(const Model& model, SparseMatrix& K, SparseMatrix& M) const {
  double* kv = K.valuePtr();
  double* mv = M.valuePtr();
  std::fill(kv, kv + K.nonZeros(), 0.0);
  std::fill(mv, mv + M.nonZeros(), 0.0);
  const auto& nodes = model.nodes();
  Matrix6 ke, me;
  for (std::size_t e = 0; e < model.beams().size(); ++e) {
    const Beam& b = model.beams()[e];
    const Node& p = nodes[b.n1];
    const Node& q = nodes[b.n2];
    beam_matrices(model.sections()[b.section], b.theory, model.mass_kind, p.x, p.y, q.x, q.y, ke,
                  me);
    const auto& pos = beam_pos_[e];
    for (int k = 0; k < 36; ++k) {
      kv[pos[k]] += ke.data()[k];
      mv[pos[k]] += me.data()[k];
    }
  }
  for (const PointMass& m : model.point_masses()) {
    mv[diag_pos_[kDofsPerNode * m.node]] += m.m;
    mv[diag_pos_[kDofsPerNode * m.node + 1]] += m.m;
    mv[diag_pos_[kDofsPerNode * m.node + 2]] += m.J;
  }
  for (const GroundSpring& s : model.ground_springs()) {
    kv[diag_pos_[kDofsPerNode * s.node]] += s.kx;
    kv[diag_pos_[kDofsPerNode * s.node + 1]] += s.ky;
    kv[diag_pos_[kDofsPerNode * s.node + 2]] += s.kr;
  }
}

SparseMatrix product_pattern(const SparseMatrix& A, const SparseMatrix& B, bool with_diagonal) {
  SparseMatrix C = ones_like(A) * ones_like(B);
  if (with_diagonal) {
    SparseMatrix I(C.rows(), C.cols());
    I.setIdentity();
    C += I;
  }
  C.makeCompressed();
  std::fill(C.valuePtr(), C.valuePtr() + C.nonZeros(), 0.0);
  return C;
}

}  // namespace stiffmap::fem
