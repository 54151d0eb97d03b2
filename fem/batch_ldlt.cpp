#include <Eigen/CholmodSupport>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string_view>

#include "fem/batch.hpp"
#include "fem/batch_kernels.hpp"

namespace stiffmap::fem {

namespace batch_detail {

namespace {

// One value of every lane. Kernels load into these, work lane by lane and store back: the
// lane loops then vectorise (one zmm, two ymm or four xmm), and every lane sees the same IEEE
// operations in the same order whatever the width (no contraction: -ffp-contract=off).
struct Lanes {
  double v[kLanes];
};

// Moves of a value of every lane: by memcpy for AVX-512 (one zmm move); element by element (E)
// for AVX2 and x86-64, where GCC expands a 64-byte memcpy as 16-byte moves through the stack that
// the wider loads after it cannot forward from.
template <bool E>
[[gnu::always_inline]] inline Lanes load(const double* p) {
  Lanes r;
  if constexpr (E) {
    for (int l = 0; l < kLanes; ++l) r.v[l] = p[l];
  } else {
    std::memcpy(&r, p, sizeof r);
  }
  return r;
}
template <bool E>
[[gnu::always_inline]] inline void store(double* p, const Lanes& r) {
  if constexpr (E) {
    for (int l = 0; l < kLanes; ++l) p[l] = r.v[l];
  } else {
    std::memcpy(p, &r, sizeof r);
  }
}
[[gnu::always_inline]] inline const double* at(const double* p, int i) {
  return p + static_cast<std::ptrdiff_t>(i) * kLanes;
}
[[gnu::always_inline]] inline double* at(double* p, int i) {
  return p + static_cast<std::ptrdiff_t>(i) * kLanes;
}

template <bool E>
[[gnu::always_inline]] inline void factorize_body(const Schedule& s, const double* kv,
                                                  const double* mv, const double* sigma, double* lx,
                                                  double* d, double* adiag, double* sqrt_d,
                                                  double* y) {
  Lanes sg{};
  if (sigma) sg = load<E>(sigma);
  const int* a_beg = s.a_beg.data();
  const int* a_row = s.a_row.data();
  const int* a_src = s.a_src.data();
  const int* l_beg = s.l_beg.data();
  const int* l_row = s.l_row.data();
  const int* r_beg = s.r_beg.data();
  const int* r_col = s.r_col.data();
  const int* r_pos = s.r_pos.data();
  for (int k = 0; k < s.n; ++k) {
    for (int t = a_beg[k]; t < a_beg[k + 1]; ++t) {
      Lanes a = load<E>(at(kv, a_src[t]));
      if (mv) {
        const Lanes m = load<E>(at(mv, a_src[t]));
        for (int l = 0; l < kLanes; ++l) a.v[l] = a.v[l] - sg.v[l] * m.v[l];
      }
      store<E>(at(y, a_row[t]), a);
    }
    Lanes dk = load<E>(at(y, k));
    store<E>(at(adiag, k), dk);  // 0 where C_kk is not stored: y is zero outside the pattern
    store<E>(at(y, k), Lanes{});
    for (int e = r_beg[k]; e < r_beg[k + 1]; ++e) {
      const int i = r_col[e];
      const int pos = r_pos[e];
      const Lanes yi = load<E>(at(y, i));
      store<E>(at(y, i), Lanes{});
      for (int p = l_beg[i]; p < pos; ++p) {
        double* yr = at(y, l_row[p]);
        Lanes v = load<E>(yr);
        const Lanes lp = load<E>(at(lx, p));
        for (int l = 0; l < kLanes; ++l) v.v[l] -= lp.v[l] * yi.v[l];
        store<E>(yr, v);
      }
      const Lanes di = load<E>(at(d, i));
      Lanes lki;
      for (int l = 0; l < kLanes; ++l) {
        lki.v[l] = yi.v[l] / di.v[l];
        dk.v[l] -= lki.v[l] * yi.v[l];
      }
      store<E>(at(lx, pos), lki);
    }
    store<E>(at(d, k), dk);
    Lanes sq;
    for (int l = 0; l < kLanes; ++l) sq.v[l] = std::sqrt(dk.v[l]);
    store<E>(at(sqrt_d, k), sq);
  }
}

// By rows of L (y_k -= L(k, i) y_i accumulated in registers), not by columns: no chain of
// stores and reloads of one y_r.
template <bool E>
[[gnu::always_inline]] inline void forward_body(const Schedule& s, const double* lx, double* y) {
  const int* r_beg = s.r_beg.data();
  const int* r_col = s.r_col.data();
  const int* r_pos = s.r_pos.data();
  for (int k = 0; k < s.n; ++k) {
    Lanes a{}, b{};
    int e = r_beg[k];
    for (; e + 1 < r_beg[k + 1]; e += 2) {
      const Lanes v0 = load<E>(at(y, r_col[e])), v1 = load<E>(at(y, r_col[e + 1]));
      const Lanes l0 = load<E>(at(lx, r_pos[e])), l1 = load<E>(at(lx, r_pos[e + 1]));
      for (int l = 0; l < kLanes; ++l) {
        a.v[l] += l0.v[l] * v0.v[l];
        b.v[l] += l1.v[l] * v1.v[l];
      }
    }
    if (e < r_beg[k + 1]) {
      const Lanes v0 = load<E>(at(y, r_col[e])), l0 = load<E>(at(lx, r_pos[e]));
      for (int l = 0; l < kLanes; ++l) a.v[l] += l0.v[l] * v0.v[l];
    }
    Lanes yk = load<E>(at(y, k));
    for (int l = 0; l < kLanes; ++l) yk.v[l] -= a.v[l] + b.v[l];
    store<E>(at(y, k), yk);
  }
}

// Sums of several terms go to two accumulators, even and odd terms: half the chain of
// dependent additions (the order is fixed, the same on every ISA and in every lane).
template <bool E>
[[gnu::always_inline]] inline void backward_body(const Schedule& s, const double* lx, double* y) {
  const int* l_beg = s.l_beg.data();
  const int* l_row = s.l_row.data();
  for (int j = s.n - 1; j >= 0; --j) {
    Lanes a{}, b{};
    int p = l_beg[j];
    for (; p + 1 < l_beg[j + 1]; p += 2) {
      const Lanes v0 = load<E>(at(y, l_row[p])), v1 = load<E>(at(y, l_row[p + 1]));
      const Lanes l0 = load<E>(at(lx, p)), l1 = load<E>(at(lx, p + 1));
      for (int l = 0; l < kLanes; ++l) {
        a.v[l] += l0.v[l] * v0.v[l];
        b.v[l] += l1.v[l] * v1.v[l];
      }
    }
    if (p < l_beg[j + 1]) {
      const Lanes v0 = load<E>(at(y, l_row[p])), l0 = load<E>(at(lx, p));
      for (int l = 0; l < kLanes; ++l) a.v[l] += l0.v[l] * v0.v[l];
    }
    Lanes yj = load<E>(at(y, j));
    for (int l = 0; l < kLanes; ++l) yj.v[l] -= a.v[l] + b.v[l];
    store<E>(at(y, j), yj);
  }
}

template <bool E>
[[gnu::always_inline]] inline void divide_body(int n, const double* d, double* y) {
  for (int i = 0; i < n; ++i) {
    Lanes v = load<E>(at(y, i));
    const Lanes di = load<E>(at(d, i));
    for (int l = 0; l < kLanes; ++l) v.v[l] /= di.v[l];
    store<E>(at(y, i), v);
  }
}

template <bool E>
[[gnu::always_inline]] inline void gather_body(int n, const int* perm, const double* b, double* y) {
  for (int k = 0; k < n; ++k) store<E>(at(y, k), load<E>(at(b, perm[k])));
}

template <bool E>
[[gnu::always_inline]] inline void scatter_body(int n, const int* perm, const double* y,
                                                double* x) {
  for (int k = 0; k < n; ++k) store<E>(at(x, perm[k]), load<E>(at(y, k)));
}

// y_j = A_jj x_j + sum over the neighbours i of j of A_ij x_i, in registers (LowerTriangle's
// rows of both triangles, values from the lower one); NC vectors at once share the loads of A.
template <bool E, int NC>
[[gnu::always_inline]] inline void symv_block(int n, const int* outer, const int* inner,
                                              const double* diag, const double* values,
                                              const double* x, double* y, std::ptrdiff_t stride) {
  for (int j = 0; j < n; ++j) {
    const Lanes a = load<E>(at(diag, j));
    Lanes yj[NC];
    for (int c = 0; c < NC; ++c) {
      const Lanes xj = load<E>(at(x + c * stride, j));
      for (int l = 0; l < kLanes; ++l) yj[c].v[l] = a.v[l] * xj.v[l];
    }
    Lanes odd[NC] = {};
    int p = outer[j];
    for (; p + 1 < outer[j + 1]; p += 2) {
      const Lanes a0 = load<E>(at(values, p)), a1 = load<E>(at(values, p + 1));
      const int i0 = inner[p], i1 = inner[p + 1];
      for (int c = 0; c < NC; ++c) {
        const Lanes x0 = load<E>(at(x + c * stride, i0)), x1 = load<E>(at(x + c * stride, i1));
        for (int l = 0; l < kLanes; ++l) {
          yj[c].v[l] += a0.v[l] * x0.v[l];
          odd[c].v[l] += a1.v[l] * x1.v[l];
        }
      }
    }
    if (p < outer[j + 1]) {
      const Lanes a0 = load<E>(at(values, p));
      for (int c = 0; c < NC; ++c) {
        const Lanes x0 = load<E>(at(x + c * stride, inner[p]));
        for (int l = 0; l < kLanes; ++l) yj[c].v[l] += a0.v[l] * x0.v[l];
      }
    }
    for (int c = 0; c < NC; ++c) {
      for (int l = 0; l < kLanes; ++l) yj[c].v[l] += odd[c].v[l];
      store<E>(at(y + c * stride, j), yj[c]);
    }
  }
}

template <bool E>
[[gnu::always_inline]] inline void symv_body(int n, const int* outer, const int* inner,
                                             const double* diag, const double* values,
                                             const double* x, double* y, int cols) {
  const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(n) * kLanes;
  int c = 0;
  for (; c + 4 <= cols; c += 4)
    symv_block<E, 4>(n, outer, inner, diag, values, x + c * stride, y + c * stride, stride);
  for (; c + 2 <= cols; c += 2)
    symv_block<E, 2>(n, outer, inner, diag, values, x + c * stride, y + c * stride, stride);
  for (; c < cols; ++c)
    symv_block<E, 1>(n, outer, inner, diag, values, x + c * stride, y + c * stride, stride);
}

template <bool E>
[[gnu::always_inline]] inline void dot_body(int n, const double* a, const double* b, double* out) {
  Lanes s0{}, s1{};
  int i = 0;
  for (; i + 1 < n; i += 2) {
    const Lanes x0 = load<E>(at(a, i)), z0 = load<E>(at(b, i));
    const Lanes x1 = load<E>(at(a, i + 1)), z1 = load<E>(at(b, i + 1));
    for (int l = 0; l < kLanes; ++l) {
      s0.v[l] += x0.v[l] * z0.v[l];
      s1.v[l] += x1.v[l] * z1.v[l];
    }
  }
  if (i < n) {
    const Lanes x0 = load<E>(at(a, i)), z0 = load<E>(at(b, i));
    for (int l = 0; l < kLanes; ++l) s0.v[l] += x0.v[l] * z0.v[l];
  }
  for (int l = 0; l < kLanes; ++l) s0.v[l] += s1.v[l];
  store<E>(out, s0);
}

template <bool E>
[[gnu::always_inline]] inline void axpy_body(int n, const double* alpha, const double* x,
                                             double* y) {
  const Lanes al = load<E>(alpha);
  for (int i = 0; i < n; ++i) {
    const Lanes xi = load<E>(at(x, i));
    Lanes yi = load<E>(at(y, i));
    for (int l = 0; l < kLanes; ++l) yi.v[l] -= al.v[l] * xi.v[l];
    store<E>(at(y, i), yi);
  }
}

// h_c = V_c . w four columns at a time (four independent sums sharing the loads of w), then
// w -= V_c h_c column after column, four at a time. Named accumulators, not arrays: GCC keeps
// these in registers.
template <bool E>
[[gnu::always_inline]] inline void orthogonalize_body(int n, int cols, const double* V, double* w,
                                                      double* h) {
  const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(n) * kLanes;
  int c = 0;
  for (; c + 4 <= cols; c += 4) {
    const double* v0 = V + c * stride;
    const double* v1 = v0 + stride;
    const double* v2 = v1 + stride;
    const double* v3 = v2 + stride;
    Lanes s0{}, s1{}, s2{}, s3{};
    for (int i = 0; i < n; ++i) {
      const Lanes wi = load<E>(at(w, i));
      const Lanes a0 = load<E>(at(v0, i)), a1 = load<E>(at(v1, i)), a2 = load<E>(at(v2, i)),
                  a3 = load<E>(at(v3, i));
      for (int l = 0; l < kLanes; ++l) {
        s0.v[l] += a0.v[l] * wi.v[l];
        s1.v[l] += a1.v[l] * wi.v[l];
        s2.v[l] += a2.v[l] * wi.v[l];
        s3.v[l] += a3.v[l] * wi.v[l];
      }
    }
    store<E>(at(h, c), s0);
    store<E>(at(h, c + 1), s1);
    store<E>(at(h, c + 2), s2);
    store<E>(at(h, c + 3), s3);
  }
  for (; c < cols; ++c) dot_body<E>(n, V + c * stride, w, at(h, c));
  c = 0;
  for (; c + 4 <= cols; c += 4) {
    const double* v0 = V + c * stride;
    const double* v1 = v0 + stride;
    const double* v2 = v1 + stride;
    const double* v3 = v2 + stride;
    const Lanes h0 = load<E>(at(h, c)), h1 = load<E>(at(h, c + 1)), h2 = load<E>(at(h, c + 2)),
                h3 = load<E>(at(h, c + 3));
    for (int i = 0; i < n; ++i) {
      Lanes wi = load<E>(at(w, i));
      const Lanes a0 = load<E>(at(v0, i)), a1 = load<E>(at(v1, i)), a2 = load<E>(at(v2, i)),
                  a3 = load<E>(at(v3, i));
      for (int l = 0; l < kLanes; ++l) {
        wi.v[l] -= a0.v[l] * h0.v[l];
        wi.v[l] -= a1.v[l] * h1.v[l];
        wi.v[l] -= a2.v[l] * h2.v[l];
        wi.v[l] -= a3.v[l] * h3.v[l];
      }
      store<E>(at(w, i), wi);
    }
  }
  for (; c < cols; ++c) axpy_body<E>(n, at(h, c), V + c * stride, w);
}

// Lane selections as bit masks: a compare-and-select per lane would become branches.
struct Bits {
  std::uint64_t v[kLanes];
};

[[gnu::always_inline]] inline Bits mask_of(const double* on) {
  Bits m;
  for (int l = 0; l < kLanes; ++l) m.v[l] = on[l] != 0.0 ? ~std::uint64_t{0} : 0;
  return m;
}

[[gnu::always_inline]] inline Bits bits(const Lanes& x) {
  Bits b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

[[gnu::always_inline]] inline Lanes lanes(const Bits& b) {
  Lanes x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

template <bool E>
[[gnu::always_inline]] inline void divide_masked_body(int n, const double* w, const double* beta,
                                                      const double* on, double* out) {
  const Bits m = mask_of(on);
  const Lanes b = load<E>(beta);
  Lanes safe;
  for (int l = 0; l < kLanes; ++l) safe.v[l] = on[l] != 0.0 ? b.v[l] : 1.0;
  for (int i = 0; i < n; ++i) {
    const Lanes wi = load<E>(at(w, i));
    Lanes q;
    for (int l = 0; l < kLanes; ++l) q.v[l] = wi.v[l] / safe.v[l];
    Bits r = bits(q);
    for (int l = 0; l < kLanes; ++l) r.v[l] &= m.v[l];
    store<E>(at(out, i), lanes(r));
  }
}

template <bool E>
[[gnu::always_inline]] inline void accumulate_masked_body(int n, const double* v, const double* y,
                                                          const double* on, double* x) {
  const Bits m = mask_of(on);
  const Lanes c = load<E>(y);
  for (int i = 0; i < n; ++i) {
    const Lanes vi = load<E>(at(v, i));
    const Lanes xi = load<E>(at(x, i));
    Lanes sum;
    for (int l = 0; l < kLanes; ++l) sum.v[l] = xi.v[l] + vi.v[l] * c.v[l];
    const Bits sb = bits(sum), xb = bits(xi);
    Bits r;
    for (int l = 0; l < kLanes; ++l) r.v[l] = (sb.v[l] & m.v[l]) | (xb.v[l] & ~m.v[l]);
    store<E>(at(x, i), lanes(r));
  }
}

template <bool E>
[[gnu::always_inline]] inline void rotate_body(int n, double* a, double* b, double c, double s) {
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    const Lanes x = load<E>(a + i), y = load<E>(b + i);
    Lanes u, v;
    for (int l = 0; l < kLanes; ++l) {
      u.v[l] = c * x.v[l] + (-s) * y.v[l];
      v.v[l] = -(-s) * x.v[l] + c * y.v[l];
    }
    store<E>(a + i, u);
    store<E>(b + i, v);
  }
  for (; i < n; ++i) {
    const double x = a[i], y = b[i];
    a[i] = c * x + (-s) * y;
    b[i] = -(-s) * x + c * y;
  }
}

// One implicit QR step's rotation in every lane: Eigen's makeGivens(x, z) with z != 0 (its
// p == 0 case gives the bits of its |p| <= |q| case), tridiagonal_qr_step's bulge chase, and
// applyOnTheRight on the last row.
template <bool E>
[[gnu::always_inline]] inline LaneMask rotate_lanes_body(TridiagonalLanes& t, LaneMask on,
                                                         int& tick) {
  int kk[kLanes], hi[kLanes];
  Lanes x, z, dk, dk1, ek, ekm1, ekp1, rk, rk1;
  for (int l = 0; l < kLanes; ++l) {
    const bool active = on >> l & 1;
    kk[l] = active ? t.k[l] : 0;
    const int lo = active && kk[l] > t.start[l] ? kk[l] - 1 : kk[l];
    hi[l] = active && kk[l] < t.end[l] - 1 ? kk[l] + 1 : kk[l];
    x.v[l] = active ? t.x[l] : 1.0;
    z.v[l] = active ? t.z[l] : 1.0;
    dk.v[l] = t.diag[kk[l] * kLanes + l];
    ek.v[l] = t.sub[kk[l] * kLanes + l];
    ekm1.v[l] = t.sub[lo * kLanes + l];
    rk.v[l] = t.last[kk[l] * kLanes + l];
  }
  const int ticks = static_cast<int>(t.log_k.size() / kLanes);
  for (;;) {
    for (int l = 0; l < kLanes; ++l) {
      dk1.v[l] = t.diag[(kk[l] + 1) * kLanes + l];
      ekp1.v[l] = t.sub[hi[l] * kLanes + l];
      rk1.v[l] = t.last[(kk[l] + 1) * kLanes + l];
    }
    Lanes c, s, nd, nd1, ne, nem1, nz, nep1, nr, nr1;
    for (int l = 0; l < kLanes; ++l) {
      const double p = x.v[l], q = z.v[l];
      const bool big = std::abs(p) > std::abs(q);
      const double tq = (big ? q : p) / (big ? p : q);
      double u = std::sqrt(1.0 + tq * tq);
      u = (big ? p : q) < 0.0 ? -u : u;
      const double r = 1.0 / u;
      c.v[l] = big ? r : tq * r;
      s.v[l] = big ? -(tq * r) : -r;
    }
    for (int l = 0; l < kLanes; ++l) {
      const double cl = c.v[l], sl = s.v[l];
      const double sdk = sl * dk.v[l] + cl * ek.v[l];
      const double dkp1 = sl * ek.v[l] + cl * dk1.v[l];
      nd.v[l] = cl * (cl * dk.v[l] - sl * ek.v[l]) - sl * (cl * ek.v[l] - sl * dk1.v[l]);
      nd1.v[l] = sl * sdk + cl * dkp1;
      ne.v[l] = cl * sdk - sl * dkp1;
      nem1.v[l] = cl * ekm1.v[l] - sl * z.v[l];
      nz.v[l] = -sl * ekp1.v[l];
      nep1.v[l] = cl * ekp1.v[l];
      nr.v[l] = cl * rk.v[l] + (-sl) * rk1.v[l];
      nr1.v[l] = -(-sl) * rk.v[l] + cl * rk1.v[l];
    }
    int* log_k = t.log_k.data() + tick * kLanes;
    double* log_c = t.log_c.data() + tick * kLanes;
    double* log_s = t.log_s.data() + tick * kLanes;
    ++tick;
    LaneMask next = 0;
    for (int l = 0; l < kLanes; ++l) {
      log_k[l] = -1;
      if (!(on >> l & 1)) continue;
      const int k = kk[l];
      log_k[l] = k;
      log_c[l] = c.v[l];
      log_s[l] = s.v[l];
      t.diag[k * kLanes + l] = nd.v[l];
      t.diag[(k + 1) * kLanes + l] = nd1.v[l];
      t.sub[k * kLanes + l] = ne.v[l];
      if (k > t.start[l]) t.sub[(k - 1) * kLanes + l] = nem1.v[l];
      t.x[l] = ne.v[l];
      if (k < t.end[l] - 1) {
        t.z[l] = nz.v[l];
        t.sub[(k + 1) * kLanes + l] = nep1.v[l];
      }
      t.last[k * kLanes + l] = nr.v[l];
      t.last[(k + 1) * kLanes + l] = nr1.v[l];
      t.k[l] = k + 1;
      if (k + 1 < t.end[l] && t.z[l] != 0.0) next |= LaneMask{1} << l;
    }
    // Every sweep goes on: the next rotation's inputs are this one's outputs, kept in registers
    // rather than reloaded from the stores just made.
    if (next != on || tick >= ticks) return next;
    for (int l = 0; l < kLanes; ++l) {
      const bool active = on >> l & 1;
      kk[l] = active ? kk[l] + 1 : 0;
      hi[l] = active && kk[l] < t.end[l] - 1 ? kk[l] + 1 : kk[l];
    }
    dk = nd1;
    ek = nep1;
    ekm1 = ne;
    x = ne;
    z = nz;
    rk = nr1;
  }
}

// The same bodies compiled three times; a table per instruction set.
#define STIFFMAP_BATCH_KERNELS(ATTR, SUFFIX, E)                                                   \
  ATTR void factorize_##SUFFIX(const Schedule& s, const double* k, const double* m,               \
                               const double* sigma, double* lx, double* d, double* adiag,         \
                               double* sqrt_d, double* y) {                                       \
    factorize_body<E>(s, k, m, sigma, lx, d, adiag, sqrt_d, y);                                   \
  }                                                                                               \
  ATTR void forward_##SUFFIX(const Schedule& s, const double* lx, double* y) {                    \
    forward_body<E>(s, lx, y);                                                                    \
  }                                                                                               \
  ATTR void backward_##SUFFIX(const Schedule& s, const double* lx, double* y) {                   \
    backward_body<E>(s, lx, y);                                                                   \
  }                                                                                               \
  ATTR void divide_##SUFFIX(int n, const double* d, double* y) { divide_body<E>(n, d, y); }       \
  ATTR void gather_##SUFFIX(int n, const int* perm, const double* b, double* y) {                 \
    gather_body<E>(n, perm, b, y);                                                                \
  }                                                                                               \
  ATTR void scatter_##SUFFIX(int n, const int* perm, const double* y, double* x) {                \
    scatter_body<E>(n, perm, y, x);                                                               \
  }                                                                                               \
  ATTR void symv_##SUFFIX(int n, const int* outer, const int* inner, const double* diag,          \
                          const double* values, const double* x, double* y, int cols) {           \
    symv_body<E>(n, outer, inner, diag, values, x, y, cols);                                      \
  }                                                                                               \
  ATTR void rotate_##SUFFIX(int n, double* a, double* b, double c, double s) {                    \
    rotate_body<E>(n, a, b, c, s);                                                                \
  }                                                                                               \
  ATTR LaneMask rotate_lanes_##SUFFIX(TridiagonalLanes& t, LaneMask on, int& tick) {              \
    return rotate_lanes_body<E>(t, on, tick);                                                     \
  }                                                                                               \
  ATTR void divide_masked_##SUFFIX(int n, const double* w, const double* beta, const double* on,  \
                                   double* out) {                                                 \
    divide_masked_body<E>(n, w, beta, on, out);                                                   \
  }                                                                                               \
  ATTR void accumulate_masked_##SUFFIX(int n, const double* v, const double* y, const double* on, \
                                       double* x) {                                               \
    accumulate_masked_body<E>(n, v, y, on, x);                                                    \
  }                                                                                               \
  ATTR void dot_##SUFFIX(int n, const double* a, const double* b, double* out) {                  \
    dot_body<E>(n, a, b, out);                                                                    \
  }                                                                                               \
  ATTR void axpy_##SUFFIX(int n, const double* alpha, const double* x, double* y) {               \
    axpy_body<E>(n, alpha, x, y);                                                                 \
  }                                                                                               \
  ATTR void orthogonalize_##SUFFIX(int n, int cols, const double* V, double* w, double* h) {      \
    orthogonalize_body<E>(n, cols, V, w, h);                                                      \
  }                                                                                               \
  constexpr Kernels kernels_##SUFFIX{#SUFFIX,                                                     \
                                     factorize_##SUFFIX,                                          \
                                     forward_##SUFFIX,                                            \
                                     backward_##SUFFIX,                                           \
                                     divide_##SUFFIX,                                             \
                                     gather_##SUFFIX,                                             \
                                     scatter_##SUFFIX,                                            \
                                     symv_##SUFFIX,                                               \
                                     dot_##SUFFIX,                                                \
                                     axpy_##SUFFIX,                                               \
                                     orthogonalize_##SUFFIX,                                      \
                                     divide_masked_##SUFFIX,                                      \
                                     accumulate_masked_##SUFFIX,                                  \
                                     rotate_##SUFFIX,                                             \
                                     rotate_lanes_##SUFFIX};

#if defined(__clang__)
#define STIFFMAP_AVX512 __attribute__((target("avx512f,avx512dq"), min_vector_width(512)))
#define STIFFMAP_AVX2 __attribute__((target("avx2")))
#define STIFFMAP_GENERIC
#else
#define STIFFMAP_AVX512 __attribute__((target("avx512f,avx512dq,prefer-vector-width=512")))
// With element moves GCC would also vectorise the loops over the entries, interleaving 8 entries
// of 8 lanes with permutes: only across the lanes (SLP) there.
#define STIFFMAP_AVX2 __attribute__((target("avx2"), optimize("no-tree-loop-vectorize")))
#define STIFFMAP_GENERIC __attribute__((optimize("no-tree-loop-vectorize")))
#endif
STIFFMAP_BATCH_KERNELS(STIFFMAP_AVX512, avx512, false)
STIFFMAP_BATCH_KERNELS(STIFFMAP_AVX2, avx2, true)
STIFFMAP_BATCH_KERNELS(STIFFMAP_GENERIC, generic, true)
#undef STIFFMAP_GENERIC
#undef STIFFMAP_AVX2
#undef STIFFMAP_AVX512
#undef STIFFMAP_BATCH_KERNELS

bool supported(std::string_view isa) {
  if (isa == "generic") return true;
  __builtin_cpu_init();
  if (isa == "avx2") return __builtin_cpu_supports("avx2");
  if (isa == "avx512")
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return false;
}

const Kernels* by_name(std::string_view isa) {
  if (!supported(isa)) return nullptr;
  if (isa == "avx512") return &kernels_avx512;
  if (isa == "avx2") return &kernels_avx2;
  return &kernels_generic;
}

const Kernels* choose() {
  const Kernels* best = by_name("avx512");
  if (!best) best = by_name("avx2");
  if (!best) best = &kernels_generic;
  if (const char* env = std::getenv("STIFFMAP_SIMD")) {
    const std::string_view want(env);
    // Only downwards: avx512 is never forced on a machine with avx2 only.
    if (want == "generic") best = &kernels_generic;
    if (want == "avx2" && best == &kernels_avx512) best = &kernels_avx2;
    // A diagnostic setting: a value it does not know is said, not silently taken for none.
    if (!want.empty() && want != "generic" && want != "avx2" && want != "avx512")
      std::fprintf(stderr,
                   "stiffmap: STIFFMAP_SIMD=%s is not avx512, avx2 or generic: ignored (the "
                   "batched kernels use %s)\n",
                   env,
                   best == &kernels_avx512 ? "avx512"
                   : best == &kernels_avx2 ? "avx2"
                                           : "generic");
  }
  return best;
}

std::atomic<const Kernels*>& active() {
  static std::atomic<const Kernels*> k{choose()};
  return k;
}

}  // namespace

const Kernels& kernels() { return *active().load(std::memory_order_relaxed); }

}  // namespace batch_detail

using batch_detail::Buffer;
using batch_detail::kernels;
using batch_detail::Schedule;

const char* batch_isa() { return kernels().name; }

bool set_batch_isa(const char* isa) {
  const batch_detail::Kernels* k = isa ? batch_detail::by_name(isa) : nullptr;
  if (!k) return false;
  batch_detail::active().store(k, std::memory_order_relaxed);
  return true;
}

namespace {

// The ordering and symbolic analysis of fem::SturmCount: Eigen's CHOLMOD wrapper, simplicial
// L D L^T, default Common (the ordering does not depend on LL^T / LDL^T: fem::Cholesky's P).
class Analysis : public Eigen::CholmodDecomposition<SparseMatrix, Eigen::Lower> {
 public:
  Analysis() {
    cholmod().print = 0;
    setMode(Eigen::CholmodLDLt);
    cholmod().final_ll = 0;
  }
  const cholmod_factor* L() const { return m_cholmodFactor; }
};

bool same_pattern(const Schedule& s, const SparseMatrix& A) {
  return A.rows() == s.n && A.cols() == s.n && A.isCompressed() &&
         std::equal(s.outer.begin(), s.outer.end(), A.outerIndexPtr()) &&
         static_cast<Eigen::Index>(s.inner.size()) == A.nonZeros() &&
         std::equal(s.inner.begin(), s.inner.end(), A.innerIndexPtr());
}

bool build_schedule(const SparseMatrix& A, Schedule& s) {
  const int n = static_cast<int>(A.rows());
  if (n == 0 || A.cols() != n || !A.isCompressed()) return false;
  Analysis an;
  an.analyzePattern(A);
  if (an.info() != Eigen::Success || !an.L()) return false;
  const cholmod_factor* F = an.L();
  if (F->n != static_cast<std::size_t>(n) || F->itype != CHOLMOD_INT || !F->ColCount) return false;
  s.n = n;
  s.outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + n + 1);
  s.inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
  s.perm.resize(n);
  s.pinv.resize(n);
  const int* perm = static_cast<const int*>(F->Perm);
  for (int k = 0; k < n; ++k) s.perm[k] = perm ? perm[k] : k;
  for (int k = 0; k < n; ++k) s.pinv[s.perm[k]] = k;

  // Upper triangle of C = P A P^T by columns, from the lower triangle of A.
  struct Entry {
    int row, col, src;
  };
  std::vector<Entry> entries;
  s.diag_src.assign(n, -1);
  for (int c = 0; c < n; ++c)
    for (int p = s.outer[c]; p < s.outer[c + 1]; ++p) {
      const int r = s.inner[p];
      if (r < c) continue;
      const int pr = s.pinv[r], pc = s.pinv[c];
      entries.push_back({std::min(pr, pc), std::max(pr, pc), p});
      if (r == c) s.diag_src[pr] = p;
    }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.col != b.col ? a.col < b.col : a.row < b.row;
  });
  s.a_beg.assign(n + 1, 0);
  s.a_row.resize(entries.size());
  s.a_src.resize(entries.size());
  for (std::size_t t = 0; t < entries.size(); ++t) {
    ++s.a_beg[entries[t].col + 1];
    s.a_row[t] = entries[t].row;
    s.a_src[t] = entries[t].src;
  }
  for (int k = 0; k < n; ++k) s.a_beg[k + 1] += s.a_beg[k];

  // CHOLMOD's elimination tree of C; the row patterns are its subtrees (Davis' ldl_symbolic).
  std::vector<int> parent(n);
  cholmod_sparse C{};
  C.nrow = C.ncol = static_cast<std::size_t>(n);
  C.nzmax = entries.size();
  C.p = s.a_beg.data();
  C.i = s.a_row.data();
  C.stype = 1;
  C.itype = CHOLMOD_INT;
  C.xtype = CHOLMOD_PATTERN;
  C.dtype = CHOLMOD_DOUBLE;
  C.sorted = 1;
  C.packed = 1;
  if (!cholmod_etree(&C, parent.data(), &an.cholmod())) return false;

  std::vector<int> flag(n, -1), count(n, 0);
  std::vector<int> row;
  s.r_beg.assign(n + 1, 0);
  s.r_col.clear();
  for (int k = 0; k < n; ++k) {
    flag[k] = k;
    row.clear();
    for (int t = s.a_beg[k]; t < s.a_beg[k + 1]; ++t)
      for (int i = s.a_row[t]; flag[i] != k; i = parent[i]) {
        if (i < 0 || i >= k) return false;
        flag[i] = k;
        row.push_back(i);
      }
    std::sort(row.begin(), row.end());
    for (int i : row) ++count[i];
    s.r_col.insert(s.r_col.end(), row.begin(), row.end());
    s.r_beg[k + 1] = static_cast<int>(s.r_col.size());
  }
  const int* colcount = static_cast<const int*>(F->ColCount);
  for (int j = 0; j < n; ++j)
    if (count[j] + 1 != colcount[j]) return false;  // not CHOLMOD's L
  s.l_beg.assign(n + 1, 0);
  for (int j = 0; j < n; ++j) s.l_beg[j + 1] = s.l_beg[j] + count[j];
  s.l_row.resize(s.l_beg[n]);
  s.r_pos.resize(s.r_col.size());
  std::vector<int> next(s.l_beg.begin(), s.l_beg.end() - 1);
  for (int k = 0; k < n; ++k)
    for (int e = s.r_beg[k]; e < s.r_beg[k + 1]; ++e) {
      const int p = next[s.r_col[e]]++;
      s.l_row[p] = k;
      s.r_pos[e] = p;
    }
  return true;
}

}  // namespace

struct BatchLdlt::Impl {
  std::shared_ptr<const Schedule> s;
  Buffer lx, d, adiag, sqrt_d;
  Buffer lx2, d2, adiag2, sqrt_d2;  // a factorization of some lanes only, before the blend
  Buffer y;                         // zero between calls
  mutable Buffer work;
  PerLane<double> sigma{};
  bool factorized = false;

  void allocate() {
    const std::size_t n = static_cast<std::size_t>(s->n) * kLanes;
    const std::size_t nl = s->l_row.size() * kLanes;
    for (Buffer* b : {&lx, &lx2}) b->assign(nl, 0.0);
    for (Buffer* b : {&d, &adiag, &sqrt_d, &d2, &adiag2, &sqrt_d2, &y, &work}) b->assign(n, 0.0);
    factorized = false;
  }
};

BatchLdlt::BatchLdlt() : impl_(std::make_unique<Impl>()) {}
BatchLdlt::~BatchLdlt() = default;
BatchLdlt::BatchLdlt(BatchLdlt&&) noexcept = default;
BatchLdlt& BatchLdlt::operator=(BatchLdlt&&) noexcept = default;
BatchLdlt::BatchLdlt(const BatchLdlt& o)
    : impl_(std::make_unique<Impl>(o.impl_ ? *o.impl_ : Impl{})) {}

bool BatchLdlt::analyze(const SparseMatrix& pattern) {
  if (!impl_) impl_ = std::make_unique<Impl>();
  if (impl_->s && same_pattern(*impl_->s, pattern)) return true;
  auto s = std::make_shared<Schedule>();
  impl_->s.reset();
  if (!build_schedule(pattern, *s)) return false;
  impl_->s = std::move(s);
  impl_->allocate();
  return true;
}

bool BatchLdlt::analyzed() const { return impl_ && impl_->s; }
int BatchLdlt::size() const { return analyzed() ? impl_->s->n : 0; }
long BatchLdlt::factor_nonzeros() const {
  return analyzed() ? static_cast<long>(impl_->s->l_row.size()) + impl_->s->n : 0;
}

void BatchLdlt::factorize(const double* k, const double* m, const double* sigma, LaneMask lanes) {
  if (!analyzed() || !(lanes & kAllLanes)) return;
  Impl& d = *impl_;
  const Schedule& s = *d.s;
  const auto& kern = kernels();
  for (int l = 0; l < kLanes; ++l)
    if (lanes >> l & 1) d.sigma[l] = (m && sigma) ? sigma[l] : 0.0;
  if ((lanes & kAllLanes) == kAllLanes) {
    kern.factorize(s, k, m, sigma, d.lx.data(), d.d.data(), d.adiag.data(), d.sqrt_d.data(),
                   d.y.data());
  } else {
    kern.factorize(s, k, m, sigma, d.lx2.data(), d.d2.data(), d.adiag2.data(), d.sqrt_d2.data(),
                   d.y.data());
    auto blend = [&](const Buffer& from, Buffer& to) {
      for (std::size_t i = 0; i < to.size(); i += kLanes)
        for (int l = 0; l < kLanes; ++l)
          if (lanes >> l & 1) to[i + l] = from[i + l];
    };
    blend(d.lx2, d.lx);
    blend(d.d2, d.d);
    blend(d.adiag2, d.adiag);
    blend(d.sqrt_d2, d.sqrt_d);
  }
  d.factorized = true;
}

PerLane<int> BatchLdlt::negative_pivots() const {
  PerLane<int> out;
  out.fill(-1);
  if (!analyzed() || !impl_->factorized) return out;
  const Buffer& dv = impl_->d;
  for (int l = 0; l < kLanes; ++l) {
    int neg = 0;
    for (int j = 0; j < impl_->s->n && neg >= 0; ++j) {
      const double dj = dv[static_cast<std::size_t>(j) * kLanes + l];
      if (!std::isfinite(dj) || dj == 0.0)
        neg = -1;
      else
        neg += dj < 0.0;
    }
    out[l] = neg;
  }
  return out;
}

PerLane<double> BatchLdlt::min_pivot_ratio() const {
  PerLane<double> out;
  out.fill(-INFINITY);
  if (!analyzed() || !impl_->factorized) return out;
  for (int l = 0; l < kLanes; ++l) {
    double r_min = INFINITY;
    for (int j = 0; j < impl_->s->n; ++j) {
      const std::size_t i = static_cast<std::size_t>(j) * kLanes + l;
      const double dj = impl_->d[i], ajj = impl_->adiag[i];
      const double r = (ajj > 0.0 && std::isfinite(dj)) ? dj / ajj : -INFINITY;
      r_min = std::min(r_min, r);
    }
    out[l] = r_min;
  }
  return out;
}

void BatchLdlt::solve(const double* b, double* x) const {
  const Impl& d = *impl_;
  const Schedule& s = *d.s;
  const auto& kern = kernels();
  double* w = d.work.data();
  kern.gather(s.n, s.perm.data(), b, w);
  kern.forward(s, d.lx.data(), w);
  kern.divide(s.n, d.d.data(), w);
  kern.backward(s, d.lx.data(), w);
  kern.scatter(s.n, s.perm.data(), w, x);
}

void BatchLdlt::half_solve(const double* b, double* y) const {
  const Impl& d = *impl_;
  const Schedule& s = *d.s;
  const auto& kern = kernels();
  double* w = d.work.data();
  kern.gather(s.n, s.perm.data(), b, w);
  kern.forward(s, d.lx.data(), w);
  kern.divide(s.n, d.sqrt_d.data(), w);
  std::copy(w, w + static_cast<std::size_t>(s.n) * kLanes, y);
}

void BatchLdlt::half_solve_t(const double* y, double* x) const {
  const Impl& d = *impl_;
  const Schedule& s = *d.s;
  const auto& kern = kernels();
  double* w = d.work.data();
  std::copy(y, y + static_cast<std::size_t>(s.n) * kLanes, w);
  kern.divide(s.n, d.sqrt_d.data(), w);
  kern.backward(s, d.lx.data(), w);
  kern.scatter(s.n, s.perm.data(), w, x);
}

const int* BatchLdlt::permutation() const { return analyzed() ? impl_->s->perm.data() : nullptr; }
const PerLane<double>& BatchLdlt::shifts() const { return impl_->sigma; }

void batch_detail::LowerTriangle::split(const SparseMatrix& pattern) {
  const int rows = static_cast<int>(pattern.rows());
  const int* po = pattern.outerIndexPtr();
  const int* pi = pattern.innerIndexPtr();
  const auto nnz = static_cast<std::size_t>(pattern.nonZeros());
  if (rows == n && pattern.isCompressed() && pattern_inner.size() == nnz &&
      std::equal(pattern_outer.begin(), pattern_outer.end(), po) &&
      std::equal(pattern_inner.begin(), pattern_inner.end(), pi))
    return;
  n = rows;
  pattern_outer.assign(po, po + n + 1);
  pattern_inner.assign(pi, pi + nnz);
  diag_src.assign(n, -1);
  // Row j of A from its lower triangle: A_ij (i > j) in column j, A_ji (i < j) in column i.
  std::vector<std::vector<std::pair<int, int>>> row(n);
  for (int j = 0; j < n; ++j)
    for (int p = po[j]; p < po[j + 1]; ++p) {
      const int i = pi[p];
      if (i == j) diag_src[j] = p;
      if (i <= j) continue;
      row[j].emplace_back(i, p);
      row[i].emplace_back(j, p);
    }
  outer.assign(n + 1, 0);
  inner.clear();
  src.clear();
  for (int j = 0; j < n; ++j) {
    std::sort(row[j].begin(), row[j].end());
    for (const auto& [i, p] : row[j]) {
      inner.push_back(i);
      src.push_back(p);
    }
    outer[j + 1] = static_cast<int>(inner.size());
  }
  diag.assign(static_cast<std::size_t>(n) * kLanes, 0.0);
  values.assign(src.size() * kLanes, 0.0);
}

void batch_detail::LowerTriangle::gather(const double* pattern_values) {
  auto copy = [&](int from, double* to) {
    const double* f = pattern_values + static_cast<std::size_t>(from) * kLanes;
    for (int l = 0; l < kLanes; ++l) to[l] = f[l];
  };
  for (int j = 0; j < n; ++j)
    if (diag_src[j] >= 0) copy(diag_src[j], diag.data() + static_cast<std::size_t>(j) * kLanes);
  for (std::size_t p = 0; p < src.size(); ++p) copy(src[p], values.data() + p * kLanes);
}

void batch_symv(const SparseMatrix& pattern, const double* values, const double* x, double* y,
                int cols) {
  static thread_local batch_detail::LowerTriangle lower;
  lower.split(pattern);
  lower.gather(values);
  kernels().symv(lower.n, lower.outer.data(), lower.inner.data(), lower.diag.data(),
                 lower.values.data(), x, y, cols);
}

}  // namespace stiffmap::fem
