#pragma once
// Internal to fem/batch_*.cpp: the symbolic schedule of a BatchLdlt and the SoA kernels, one
// table per instruction set (fem/batch_ldlt.cpp). Vectors are n x kLanes, value i of lane l at
// [i * kLanes + l].
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>
#include <vector>

#include "fem/batch.hpp"

namespace stiffmap::fem::batch_detail {

template <class T>
struct AlignedAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlign); }
  friend bool operator==(const AlignedAllocator&, const AlignedAllocator&) { return true; }
};

using Buffer = std::vector<double, AlignedAllocator<double>>;

// CHOLMOD's ordering and elimination tree turned into flat index lists for an up-looking
// L D L^T (Davis' LDL): row k of L is computed from the columns in its pattern, ascending.
struct Schedule {
  int n = 0;
  std::vector<int> outer, inner;  // the analysed pattern (full storage as given)
  std::vector<int> perm, pinv;    // C = P A P^T: C(i, j) = A(perm[i], perm[j])
  // Column k of the upper triangle of C: rows a_row[t], pattern value index a_src[t], t in
  // [a_beg[k], a_beg[k + 1]).
  std::vector<int> a_beg, a_row, a_src;
  std::vector<int> diag_src;  // value index of C_kk, -1 if not stored
  // Strict lower triangle of L by columns: rows l_row[p], p in [l_beg[j], l_beg[j + 1]).
  std::vector<int> l_beg, l_row;
  // Row k of L: columns r_col[e] ascending, with r_pos[e] the position of L(k, r_col[e]).
  std::vector<int> r_beg, r_col, r_pos;
};

struct TridiagonalLanes;

struct Kernels {
  const char* name;
  // lx, d, adiag (C_kk), sqrt_d: the factor; y: n x kLanes workspace, zero on entry and exit.
  void (*factorize)(const Schedule& s, const double* k, const double* m, const double* sigma,
                    double* lx, double* d, double* adiag, double* sqrt_d, double* y);
  void (*forward)(const Schedule& s, const double* lx, double* y);      // y = L^{-1} y
  void (*backward)(const Schedule& s, const double* lx, double* y);     // y = L^{-T} y
  void (*divide)(int n, const double* d, double* y);                    // y_i /= d_i
  void (*gather)(int n, const int* perm, const double* b, double* y);   // y_k = b_perm[k]
  void (*scatter)(int n, const int* perm, const double* y, double* x);  // x_perm[k] = y_k
  // y = A x for `cols` vectors n * kLanes apart, A given by its diagonal and its off-diagonal
  // rows (LowerTriangle).
  void (*symv)(int n, const int* outer, const int* inner, const double* diag, const double* values,
               const double* x, double* y, int cols);
  void (*dot)(int n, const double* a, const double* b, double* out);     // out_l = sum_i a_il b_il
  void (*axpy)(int n, const double* alpha, const double* x, double* y);  // y -= alpha_l x
  // h_c = V_c . w for c < cols (V_c n * kLanes apart), then w -= sum_c h_c V_c.
  void (*orthogonalize)(int n, int cols, const double* V, double* w, double* h);
  // out = w / beta in the lanes with on_l != 0, 0 in the others.
  void (*divide_masked)(int n, const double* w, const double* beta, const double* on, double* out);
  // x += y_l v in the lanes with on_l != 0; the others keep their bits.
  void (*accumulate_masked)(int n, const double* v, const double* y, const double* on, double* x);
  // Columns a, b of n: Eigen's applyOnTheRight of the Givens rotation (c, s) on them.
  void (*rotate)(int n, double* a, double* b, double c, double s);
  // QR rotations in the lanes of `on` (solve_tridiagonal_lanes), logged from `tick` on (advanced),
  // for as long as every sweep goes on and the log has room; returns the lanes whose sweep does.
  LaneMask (*rotate_lanes)(TridiagonalLanes& t, LaneMask on, int& tick);
};

// A symmetric matrix from the lower triangle of a compressed column pattern (full or lower
// storage): its diagonal, and by rows the off-diagonal entries of both triangles with the values
// of the lower one, gathered from the pattern's SoA values, so that y = A x is a sum in
// registers a row, with no branch on the entries.
struct LowerTriangle {
  int n = 0;
  std::vector<int> pattern_outer, pattern_inner;  // what was split
  std::vector<int> outer, inner, src;             // off-diagonal by rows; src: value index
  std::vector<int> diag_src;                      // value index of A_jj, -1 if not stored
  Buffer diag, values;

  void split(const SparseMatrix& pattern);  // kept while the pattern is the same
  void gather(const double* pattern_values);
};

const Kernels& kernels();

// kLanes tridiagonal eigen problems of one size m in SoA (value i of lane l at [i * kLanes + l]),
// by the steps of Eigen's SelfAdjointEigenSolver::computeFromTridiagonal (the same implicit QR
// steps with Wilkinson shifts, deflation test and sort: the same eigenvalues, bit for bit): the
// shifts and deflation lane by lane, the rotations (nearly all the work) in every lane at once.
// Of the eigenvector matrix only the last row is formed, all the Lanczos convergence test reads
// (a rotation acts on each row alone); the rotations are logged, and replayed on the identity
// they give the whole matrix, again Eigen's bits.
struct TridiagonalLanes {
  enum class Phase : std::uint8_t { Scan, Sweep, Done, Failed };
  int m = 0;
  double* diag = nullptr;  // m x kLanes: in, the diagonals; out, the eigenvalues ascending
  double* sub = nullptr;   // max(m - 1, 1) x kLanes, destroyed
  double* last = nullptr;  // m x kLanes, out: the last rows of the eigenvector matrices
  int start[kLanes] = {}, end[kLanes] = {}, k[kLanes] = {}, iter[kLanes] = {};
  double x[kLanes] = {}, z[kLanes] = {};
  Phase phase[kLanes] = {};
  // The rotations (k, c, s) by tick, kLanes a tick, k = -1 where a lane did not rotate.
  int ticks = 0;
  std::vector<int> log_k;
  std::vector<double> log_c, log_s;
  std::vector<std::pair<int, int>> swaps[kLanes];  // of the final sort
};

// Solves the lanes in `lanes`; the others end Done untouched. Phase Failed: no convergence.
void solve_tridiagonal_lanes(TridiagonalLanes& t, LaneMask lanes);
// The eigenvector matrix of lane l (m x m, column major) from its log.
void tridiagonal_vectors(const TridiagonalLanes& t, int l, double* q);

}  // namespace stiffmap::fem::batch_detail
