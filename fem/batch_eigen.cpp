#include <Spectra/Util/SimpleRandom.h>

#include <Eigen/Jacobi>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "fem/batch.hpp"
#include "fem/batch_kernels.hpp"

namespace stiffmap::fem {

namespace batch_detail {

namespace {

void sort_lane(TridiagonalLanes& t, int l) {
  auto D = [&](int i) -> double& { return t.diag[i * kLanes + l]; };
  auto R = [&](int i) -> double& { return t.last[i * kLanes + l]; };
  for (int i = 0; i + 1 < t.m; ++i) {
    int m = i;
    for (int j = i + 1; j < t.m; ++j)
      if (D(j) < D(m)) m = j;
    if (m == i) continue;
    std::swap(D(i), D(m));
    std::swap(R(i), R(m));
    t.swaps[l].emplace_back(i, m);
  }
}

// The top of Eigen's loop for lane l: deflation, the unreduced block at the end, the shift.
void scan_lane(TridiagonalLanes& t, int l) {
  auto D = [&](int i) -> double& { return t.diag[i * kLanes + l]; };
  auto E = [&](int i) -> double& { return t.sub[i * kLanes + l]; };
  int& start = t.start[l];
  int& end = t.end[l];
  if (end > 0) {
    const double zero = std::numeric_limits<double>::min();
    const double precision_inv = 1.0 / std::numeric_limits<double>::epsilon();
    for (int i = start; i < end; ++i) {
      if (std::abs(E(i)) < zero) {
        E(i) = 0.0;
      } else {
        const double scaled = precision_inv * E(i);
        if (scaled * scaled <= std::abs(D(i)) + std::abs(D(i + 1))) E(i) = 0.0;
      }
    }
    while (end > 0 && E(end - 1) == 0.0) end--;
  }
  if (end <= 0) {
    sort_lane(t, l);
    t.phase[l] = TridiagonalLanes::Phase::Done;
    return;
  }
  if (++t.iter[l] > 30 * t.m) {  // SelfAdjointEigenSolver::m_maxIterations * n
    t.phase[l] = TridiagonalLanes::Phase::Failed;
    return;
  }
  start = end - 1;
  while (start > 0 && E(start - 1) != 0) start--;
  const double td = (D(end - 1) - D(end)) * 0.5;
  const double e = E(end - 1);
  double mu = D(end);
  if (td == 0.0) {
    mu -= std::abs(e);
  } else if (e != 0.0) {
    const double e2 = e * e;
    const double h = Eigen::numext::hypot(td, e);
    if (e2 == 0.0)
      mu -= e / ((td + (td > 0.0 ? h : -h)) / e);
    else
      mu -= e2 / (td + (td > 0.0 ? h : -h));
  }
  t.x[l] = D(start) - mu;
  t.z[l] = E(start);
  t.k[l] = start;
  t.phase[l] = TridiagonalLanes::Phase::Sweep;
}

}  // namespace

void solve_tridiagonal_lanes(TridiagonalLanes& t, LaneMask lanes) {
  using Phase = TridiagonalLanes::Phase;
  lanes &= kAllLanes;
  for (int l = 0; l < kLanes; ++l) {
    t.phase[l] = (lanes >> l & 1) ? Phase::Scan : Phase::Done;
    if (!(lanes >> l & 1)) continue;
    t.start[l] = 0;
    t.end[l] = t.m - 1;
    t.iter[l] = 0;
    t.swaps[l].clear();
    for (int i = 0; i < t.m; ++i) t.last[i * kLanes + l] = i == t.m - 1 ? 1.0 : 0.0;
  }
  const auto& kern = kernels();
  LaneMask alive = lanes, run = 0;
  int tick = 0;
  for (;;) {
    // A lane whose sweep has ended starts the next one (or ends) before the next rotation.
    for (LaneMask idle = alive & ~run; idle; idle &= idle - 1) {
      const int l = std::countr_zero(idle);
      t.phase[l] = Phase::Scan;
      scan_lane(t, l);
      if (t.phase[l] != Phase::Sweep)
        alive &= ~(LaneMask{1} << l);
      else if (t.k[l] < t.end[l] && t.z[l] != 0.0)
        run |= LaneMask{1} << l;
    }
    if (!run) {
      if (!alive) break;
      continue;
    }
    const std::size_t need = static_cast<std::size_t>(tick + 1) * kLanes;
    if (t.log_k.size() < need) {
      const std::size_t size = std::max<std::size_t>(2 * t.log_k.size(), 4 * t.m * t.m * kLanes);
      t.log_k.resize(std::max(size, need));
      t.log_c.resize(std::max(size, need));
      t.log_s.resize(std::max(size, need));
    }
    run = kern.rotate_lanes(t, run, tick);
  }
  t.ticks = tick;
}

void tridiagonal_vectors(const TridiagonalLanes& t, int l, double* q) {
  const int m = t.m;
  std::fill(q, q + static_cast<std::ptrdiff_t>(m) * m, 0.0);
  for (int i = 0; i < m; ++i) q[i * m + i] = 1.0;
  const auto& kern = kernels();
  for (int tick = 0; tick < t.ticks; ++tick) {
    const int k = t.log_k[tick * kLanes + l];
    if (k >= 0)
      kern.rotate(m, q + k * m, q + (k + 1) * m, t.log_c[tick * kLanes + l],
                  t.log_s[tick * kLanes + l]);
  }
  for (const auto& [i, j] : t.swaps[l]) std::swap_ranges(q + i * m, q + (i + 1) * m, q + j * m);
}

}  // namespace batch_detail

using batch_detail::Buffer;
using batch_detail::kernels;
using batch_detail::solve_tridiagonal_lanes;
using batch_detail::tridiagonal_vectors;
using batch_detail::TridiagonalLanes;

namespace {

std::size_t idx(int i, int l) { return static_cast<std::size_t>(i) * kLanes + l; }

// Per-thread workspace of batch_lanczos, grown as needed: no allocation once warm.
struct LanczosWork {
  Buffer V, w, a, b, x, alpha, beta, h, qr_diag, qr_sub, qr_last;
  batch_detail::LowerTriangle mass;
  Eigen::VectorXd random;
  batch_detail::TridiagonalLanes qr;
  PerLane<Eigen::VectorXd> tdiag, last;
  PerLane<Eigen::MatrixXd> S;
  PerLane<std::vector<int>> order;
  PerLane<Eigen::MatrixXd> Y;
  PerLane<Eigen::VectorXd> theta;
};

void grow(Buffer& b, std::size_t size) {
  if (b.size() < size) b.resize(size);
}

// EigenSolver's finish(): ascending order, the largest component of each shape positive.
void finish(Eigen::VectorXd& values, Eigen::MatrixXd& shapes) {
  const Eigen::Index k = values.size();
  std::vector<int> order(k);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b]; });
  Eigen::VectorXd v(k);
  Eigen::MatrixXd s(shapes.rows(), k);
  for (Eigen::Index j = 0; j < k; ++j) {
    v[j] = values[order[j]];
    s.col(j) = shapes.col(order[j]);
    Eigen::Index i = 0;
    s.col(j).cwiseAbs().maxCoeff(&i);
    if (s(i, j) < 0.0) s.col(j) *= -1.0;
  }
  values = std::move(v);
  shapes = std::move(s);
}

double lane_norm(const double* x, int n, int l) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += x[idx(i, l)] * x[idx(i, l)];
  return std::sqrt(s);
}

}  // namespace

void batch_lanczos(const BatchLdlt& factor, const SparseMatrix& pattern, const double* m_values,
                   const BatchEigenOptions& options, BatchModes& out) {
  const int n = factor.size();
  const auto& kern = kernels();
  out.converged = 0;
  for (int l = 0; l < kLanes; ++l) {
    out.eigenvalues[l].resize(0);
    out.shapes[l].resize(0, 0);
    out.operations[l] = 0;
  }
  if (n == 0 || pattern.rows() != n) return;
  PerLane<int> num{}, ncv{}, max_dim{}, steps{};
  LaneMask active = 0;
  int dim = 0;
  for (int l = 0; l < kLanes; ++l) {
    const int k = options.num_modes[l];
    if (k < 1 || k > n) continue;
    const int c = std::min(n, options.ncv > 0 ? options.ncv : std::max(2 * k + 1, k + 8));
    if (c <= k) continue;  // EigenSolver would take the dense path
    num[l] = k;
    ncv[l] = c;
    max_dim[l] = std::min(n, 2 * c);
    active |= LaneMask{1} << l;
    dim = std::max(dim, max_dim[l]);
  }
  if (!active) return;

  static thread_local LanczosWork ws;
  const std::size_t nl = static_cast<std::size_t>(n) * kLanes;
  grow(ws.V, nl * dim);
  for (Buffer* b : {&ws.w, &ws.a, &ws.b, &ws.x}) grow(*b, nl);
  for (Buffer* b : {&ws.alpha, &ws.beta, &ws.h}) grow(*b, static_cast<std::size_t>(dim) * kLanes);
  if (ws.random.size() != n) {
    Spectra::SimpleRandom<double> rng(0);
    ws.random = rng.random_vec(n);
    ws.random /= ws.random.norm();
  }
  const Eigen::VectorXd& random = ws.random;
  double* V = ws.V.data();
  double* w = ws.w.data();
  double* a = ws.a.data();
  double* b = ws.b.data();
  ws.mass.split(pattern);
  ws.mass.gather(m_values);
  auto mass = [&](const double* x, double* y) {
    kern.symv(n, ws.mass.outer.data(), ws.mass.inner.data(), ws.mass.diag.data(),
              ws.mass.values.data(), x, y, 1);
  };

  // The start vector, in V_0: y0 = L_c^{-1} P M x0 plus 1e-3 |y0| of the random vector (warm),
  // or the random vector (cold), as EigenSolver::solve_lanczos.
  LaneMask warm = 0;
  if (options.start) {
    for (int l = 0; l < kLanes; ++l) {
      bool finite = true;
      double s = 0;
      for (int i = 0; i < n; ++i) {
        const double v = options.start[idx(i, l)];
        finite = finite && std::isfinite(v);
        s += v * v;
      }
      if (finite && s > 0.0) warm |= LaneMask{1} << l;
    }
  }
  if (warm) {
    mass(options.start, a);
    factor.half_solve(a, V);
  }
  for (int l = 0; l < kLanes; ++l) {
    if (warm >> l & 1) {
      const double scale = 1e-3 * lane_norm(V, n, l);
      for (int i = 0; i < n; ++i) V[idx(i, l)] += scale * random[i];
    } else {
      for (int i = 0; i < n; ++i) V[idx(i, l)] = random[i];
    }
    const double norm = lane_norm(V, n, l);
    if (!(norm > 0.0) || !std::isfinite(norm)) active &= ~(LaneMask{1} << l);
    const bool on = active >> l & 1;
    for (int i = 0; i < n; ++i) V[idx(i, l)] = on ? V[idx(i, l)] / norm : 0.0;
  }

  const double eps = std::numeric_limits<double>::epsilon();
  const double eps23 = std::pow(eps, 2.0 / 3.0);
  const double breakdown = eps * std::sqrt(static_cast<double>(n));
  PerLane<int> found_at{};  // m at convergence
  LaneMask pending = 0;     // converged, shapes still to compute
  double w_norm[kLanes], al[kLanes];
  for (int j = 0; active && j < dim; ++j) {
    const double* Vj = V + j * nl;
    factor.half_solve_t(Vj, a);
    mass(a, b);
    factor.half_solve(b, w);
    for (int l = 0; l < kLanes; ++l) steps[l] += active >> l & 1;
    kern.dot(n, w, w, w_norm);
    kern.dot(n, Vj, w, al);
    kern.axpy(n, al, Vj, w);
    if (j > 0) kern.axpy(n, ws.beta.data() + idx(j - 1, 0), V + (j - 1) * nl, w);
    kern.orthogonalize(n, j + 1, V, w, ws.h.data());
    double* alpha_j = ws.alpha.data() + idx(j, 0);
    double* beta_j = ws.beta.data() + idx(j, 0);
    kern.dot(n, w, w, beta_j);
    for (int l = 0; l < kLanes; ++l) {
      alpha_j[l] = al[l] + ws.h[idx(j, l)];
      beta_j[l] = std::sqrt(beta_j[l]);
      w_norm[l] = std::sqrt(w_norm[l]);
    }
    const int m = j + 1;
    // The convergence test of the lanes due for one, their tridiagonal eigen solves at once.
    LaneMask due = 0;
    for (int l = 0; l < kLanes; ++l)
      if ((active >> l & 1) && m >= ncv[l] && ((m - ncv[l]) % 2 == 0 || m == max_dim[l]))
        due |= LaneMask{1} << l;
    TridiagonalLanes& lanes = ws.qr;
    if (due) {
      const std::size_t rows = static_cast<std::size_t>(m) * kLanes;
      grow(ws.qr_diag, rows);
      grow(ws.qr_sub, rows);
      grow(ws.qr_last, rows);
      std::copy_n(ws.alpha.data(), rows, ws.qr_diag.data());
      std::copy_n(ws.beta.data(), rows, ws.qr_sub.data());
      lanes.m = m;
      lanes.diag = ws.qr_diag.data();
      lanes.sub = ws.qr_sub.data();
      lanes.last = ws.qr_last.data();
      solve_tridiagonal_lanes(lanes, due);
    }
    LaneMask converged = 0;
    for (int l = 0; l < kLanes; ++l) {
      if (!(due >> l & 1)) continue;
      if (lanes.phase[l] != TridiagonalLanes::Phase::Done) {
        active &= ~(LaneMask{1} << l);
        continue;
      }
      const int k = num[l];
      Eigen::VectorXd& theta = ws.tdiag[l];
      theta.resize(m);
      ws.last[l].resize(m);
      for (int i = 0; i < m; ++i) {
        theta[i] = ws.qr_diag[idx(i, l)];
        ws.last[l][i] = ws.qr_last[idx(i, l)];
      }
      std::vector<int>& order = ws.order[l];
      order.resize(m);
      std::iota(order.begin(), order.end(), 0);
      std::partial_sort(order.begin(), order.begin() + k, order.end(),
                        [&](int x, int y) { return std::abs(theta[x]) > std::abs(theta[y]); });
      bool ok = true;
      for (int i = 0; i < k && ok; ++i) {
        const double t = theta[order[i]];
        ok = std::abs(ws.last[l][order[i]]) * beta_j[l] <
             options.tolerance * std::max(eps23, std::abs(t));
      }
      if (ok) converged |= LaneMask{1} << l;
    }
    // Once per lane: the eigenvectors, the logged rotations replayed (the QR steps' matrix).
    for (int l = 0; l < kLanes; ++l) {
      if (!(converged >> l & 1)) continue;
      active &= ~(LaneMask{1} << l);
      const int k = num[l];
      ws.S[l].resize(m, m);
      tridiagonal_vectors(lanes, l, ws.S[l].data());
      ws.Y[l].resize(m, k);
      ws.theta[l].resize(k);
      for (int i = 0; i < k; ++i) {
        ws.Y[l].col(i) = ws.S[l].col(ws.order[l][i]);
        ws.theta[l][i] = ws.tdiag[l][ws.order[l][i]];
      }
      found_at[l] = m;
      pending |= LaneMask{1} << l;
    }
    for (int l = 0; l < kLanes; ++l)
      if ((active >> l & 1) && (m == max_dim[l] || !(beta_j[l] > breakdown * w_norm[l])))
        active &= ~(LaneMask{1} << l);
    if (m == dim) break;
    // The next basis vector; a lane that has stopped gets zeros, so its later products are zero.
    double on[kLanes];
    for (int l = 0; l < kLanes; ++l) on[l] = active >> l & 1;
    kern.divide_masked(n, w, beta_j, on, V + m * nl);
  }

  // Shapes x = P^T L_c^{-T} V Y / sqrt(theta), mode by mode for all converged lanes at once.
  int kmax = 0;
  for (int l = 0; l < kLanes; ++l) {
    if (!(pending >> l & 1)) continue;
    kmax = std::max(kmax, num[l]);
    out.eigenvalues[l].resize(num[l]);
    out.shapes[l].resize(n, num[l]);
  }
  const PerLane<double>& sigma = factor.shifts();
  double* x = ws.x.data();
  for (int i = 0; i < kmax; ++i) {
    std::fill(x, x + nl, 0.0);
    int cols = 0;
    for (int l = 0; l < kLanes; ++l)
      if ((pending >> l & 1) && i < num[l]) cols = std::max(cols, found_at[l]);
    for (int c = 0; c < cols; ++c) {
      // Lane l adds its own V_c Y(c, i) for c < its m only: its bits do not see the others'.
      double y[kLanes], on[kLanes];
      for (int l = 0; l < kLanes; ++l) {
        on[l] = (pending >> l & 1) && i < num[l] && c < found_at[l];
        y[l] = on[l] ? ws.Y[l](c, i) : 0.0;
      }
      kern.accumulate_masked(n, V + c * nl, y, on, x);
    }
    factor.half_solve_t(x, b);
    for (int l = 0; l < kLanes; ++l) {
      if (!(pending >> l & 1) || i >= num[l]) continue;
      const double t = ws.theta[l][i];
      const double root = std::sqrt(t);
      for (int r = 0; r < n; ++r) out.shapes[l](r, i) = b[idx(r, l)] / root;
      out.eigenvalues[l][i] = sigma[l] + 1.0 / t;
    }
  }
  for (int l = 0; l < kLanes; ++l) {
    out.operations[l] = steps[l];
    if (!(pending >> l & 1)) continue;
    if (!out.eigenvalues[l].allFinite() || !out.shapes[l].allFinite()) {
      out.eigenvalues[l].resize(0);
      out.shapes[l].resize(0, 0);
      continue;
    }
    finish(out.eigenvalues[l], out.shapes[l]);
    out.converged |= LaneMask{1} << l;
  }
}

void batch_certify(const SparseMatrix& pattern, const double* k_values, const double* m_values,
                   const BatchModes& modes, LaneMask lanes, double sturm_margin, BatchLdlt& sturm,
                   PerLane<Certificate>& out) {
  const int n = static_cast<int>(pattern.rows());
  int kmax = 0;
  for (int l = 0; l < kLanes; ++l) {
    const Eigen::Index k = modes.eigenvalues[l].size();
    if (!(lanes >> l & 1)) continue;
    if (k == 0 || modes.shapes[l].rows() != n || modes.shapes[l].cols() != k) {
      lanes &= ~(LaneMask{1} << l);  // nothing to certify
      continue;
    }
    kmax = std::max(kmax, static_cast<int>(k));
  }
  lanes &= kAllLanes;
  if (!lanes || n == 0) return;
  const std::size_t nl = static_cast<std::size_t>(n) * kLanes;
  static thread_local Buffer X, KX, MX;
  grow(X, nl * kmax);
  grow(KX, nl * kmax);
  grow(MX, nl * kmax);
  std::fill(X.begin(), X.begin() + static_cast<std::ptrdiff_t>(nl * kmax), 0.0);
  for (int l = 0; l < kLanes; ++l) {
    if (!(lanes >> l & 1)) continue;
    const Eigen::MatrixXd& s = modes.shapes[l];
    for (int j = 0; j < s.cols(); ++j)
      for (int i = 0; i < n; ++i) X[j * nl + idx(i, l)] = s(i, j);
  }
  batch_symv(pattern, k_values, X.data(), KX.data(), kmax);
  batch_symv(pattern, m_values, X.data(), MX.data(), kmax);

  // sigma = 0 (K_l factorizes by Cholesky): no eigenvalue is "zero", as EigenSolver::certify.
  PerLane<double> s{};
  for (int l = 0; l < kLanes; ++l) {
    if (!(lanes >> l & 1)) continue;
    const Eigen::VectorXd& lambda = modes.eigenvalues[l];
    const int k = static_cast<int>(lambda.size());
    Certificate c;
    c.expected = k;
    c.retries = 0;
    c.mode_residual = 0;
    c.found = -1;
    out[l] = c;
  }
  for (int j = 0; j < kmax; ++j) {
    double lambda[kLanes], kx[kLanes] = {}, r[kLanes] = {};
    for (int l = 0; l < kLanes; ++l)
      lambda[l] = (lanes >> l & 1) && j < modes.eigenvalues[l].size() ? modes.eigenvalues[l][j] : 0;
    const double* kv = KX.data() + j * nl;
    const double* mv = MX.data() + j * nl;
    for (int i = 0; i < n; ++i)
      for (int l = 0; l < kLanes; ++l) {
        const double e = kv[idx(i, l)] - lambda[l] * mv[idx(i, l)];
        kx[l] += kv[idx(i, l)] * kv[idx(i, l)];
        r[l] += e * e;
      }
    for (int l = 0; l < kLanes; ++l)
      if ((lanes >> l & 1) && j < modes.eigenvalues[l].size())
        out[l].mode_residual = std::max(out[l].mode_residual, std::sqrt(r[l]) / std::sqrt(kx[l]));
  }
  if (!sturm.analyze(pattern)) {
    for (int l = 0; l < kLanes; ++l)
      if (lanes >> l & 1) out[l].status = Certification::CountFailed;
    return;
  }
  LaneMask counting = lanes;
  for (int p = 0; p < 4 && counting; ++p) {
    for (int l = 0; l < kLanes; ++l) {
      if (!(counting >> l & 1)) continue;
      const double top = modes.eigenvalues[l][modes.eigenvalues[l].size() - 1];
      const double gap = std::abs(top) > 0.0 ? sturm_margin * std::abs(top) : 0.0;
      s[l] = top + gap * (1 << p);
      out[l].sigma = s[l];
    }
    sturm.factorize(k_values, m_values, s.data(), counting);
    const PerLane<int> found = sturm.negative_pivots();
    for (int l = 0; l < kLanes; ++l) {
      if (!(counting >> l & 1)) continue;
      out[l].found = found[l];
      if (found[l] >= 0) counting &= ~(LaneMask{1} << l);
    }
  }
  for (int l = 0; l < kLanes; ++l) {
    if (!(lanes >> l & 1)) continue;
    Certificate& c = out[l];
    if (c.found == c.expected && c.mode_residual <= kModeResidualBound)
      c.status = Certification::Certified;
    else
      c.status = c.found < 0             ? Certification::CountFailed
                 : c.found != c.expected ? Certification::CountMismatch
                                         : Certification::Residual;
  }
}

}  // namespace stiffmap::fem
