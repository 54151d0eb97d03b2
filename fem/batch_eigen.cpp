#include <Spectra/Util/SimpleRandom.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "fem/batch.hpp"
#include "fem/batch_kernels.hpp"

namespace stiffmap::fem {

using batch_detail::Buffer;
using batch_detail::kernels;

namespace {

std::size_t idx(int i, int l) { return static_cast<std::size_t>(i) * kLanes + l; }

// Per-thread workspace of batch_lanczos, grown as needed: no allocation once warm.
struct LanczosWork {
  Buffer V, w, a, b, x, alpha, beta, h;
  Eigen::VectorXd random;
  Eigen::VectorXd diag, sub;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> tridiag;
  std::vector<int> order;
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
  const int* outer = pattern.outerIndexPtr();
  const int* inner = pattern.innerIndexPtr();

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
    kern.symv(n, outer, inner, m_values, options.start, a);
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
    kern.symv(n, outer, inner, m_values, a, b);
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
    for (int l = 0; l < kLanes; ++l) {
      if (!(active >> l & 1)) continue;
      const int k = num[l];
      if (m >= ncv[l] && ((m - ncv[l]) % 2 == 0 || m == max_dim[l])) {
        ws.diag.resize(m);
        ws.sub.resize(m - 1);
        for (int i = 0; i < m; ++i) ws.diag[i] = ws.alpha[idx(i, l)];
        for (int i = 0; i + 1 < m; ++i) ws.sub[i] = ws.beta[idx(i, l)];
        ws.tridiag.computeFromTridiagonal(ws.diag, ws.sub, Eigen::ComputeEigenvectors);
        if (ws.tridiag.info() != Eigen::Success) {
          active &= ~(LaneMask{1} << l);
          continue;
        }
        const Eigen::VectorXd& theta = ws.tridiag.eigenvalues();
        const Eigen::MatrixXd& S = ws.tridiag.eigenvectors();
        std::vector<int>& order = ws.order;
        order.resize(m);
        std::iota(order.begin(), order.end(), 0);
        std::partial_sort(order.begin(), order.begin() + k, order.end(),
                          [&](int x, int y) { return std::abs(theta[x]) > std::abs(theta[y]); });
        bool converged = true;
        for (int i = 0; i < k && converged; ++i) {
          const double t = theta[order[i]];
          converged = std::abs(S(m - 1, order[i])) * beta_j[l] <
                      options.tolerance * std::max(eps23, std::abs(t));
        }
        if (converged) {
          ws.Y[l].resize(m, k);
          ws.theta[l].resize(k);
          for (int i = 0; i < k; ++i) {
            ws.Y[l].col(i) = S.col(order[i]);
            ws.theta[l][i] = theta[order[i]];
          }
          found_at[l] = m;
          pending |= LaneMask{1} << l;
          active &= ~(LaneMask{1} << l);
          continue;
        }
      }
      if (m == max_dim[l] || !(beta_j[l] > breakdown * w_norm[l])) active &= ~(LaneMask{1} << l);
    }
    if (m == dim) break;
    // The next basis vector; a lane that has stopped gets zeros, so its later products are zero.
    double* next = V + m * nl;
    for (int i = 0; i < n; ++i)
      for (int l = 0; l < kLanes; ++l)
        next[idx(i, l)] = (active >> l & 1) ? w[idx(i, l)] / beta_j[l] : 0.0;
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
      double y[kLanes];
      bool on[kLanes];
      for (int l = 0; l < kLanes; ++l) {
        on[l] = (pending >> l & 1) && i < num[l] && c < found_at[l];
        y[l] = on[l] ? ws.Y[l](c, i) : 0.0;
      }
      const double* Vc = V + c * nl;
      for (int r = 0; r < n; ++r)
        for (int l = 0; l < kLanes; ++l) {
          const double v = x[idx(r, l)] + Vc[idx(r, l)] * y[l];
          x[idx(r, l)] = on[l] ? v : x[idx(r, l)];
        }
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
    for (int j = 0; j < k; ++j) {
      double kx = 0, r = 0;
      for (int i = 0; i < n; ++i) {
        const double kv = KX[j * nl + idx(i, l)], mv = MX[j * nl + idx(i, l)];
        const double e = kv - lambda[j] * mv;
        kx += kv * kv;
        r += e * e;
      }
      c.mode_residual = std::max(c.mode_residual, std::sqrt(r) / std::sqrt(kx));
    }
    c.found = -1;
    out[l] = c;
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
