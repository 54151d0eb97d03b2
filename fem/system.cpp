#include "fem/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "fem/element.hpp"
#include "fem/status.hpp"

namespace stiffmap::fem {

System::System(const Model& model) : assembler_(model), dofs_(model) {
  K_ = assembler_.pattern();
  M_ = assembler_.pattern();
  Tt_ = dofs_.initial_Tt();
  // T = Tt^T with a map between value arrays: transpose the value indices themselves.
  SparseMatrix idx = Tt_;
  std::iota(idx.valuePtr(), idx.valuePtr() + idx.nonZeros(), 1.0);
  T_ = SparseMatrix(idx.transpose());
  T_.makeCompressed();
  if (T_.nonZeros() != Tt_.nonZeros()) throw ModelError("internal: T pattern mismatch");
  t_from_tt_.resize(T_.nonZeros());
  for (int k = 0; k < T_.nonZeros(); ++k) t_from_tt_[static_cast<int>(T_.valuePtr()[k]) - 1] = k;
  Kr_ = product_pattern(Tt_, product_pattern(K_, T_, false), true);
  Mr_ = Kr_;
  // Flat list of the products T_ia K_ij T_jb: the reduction is then a single pass, fused for
  // K and M, instead of two sparse-sparse products per matrix.
  const int* kp = K_.outerIndexPtr();
  const int* ki = K_.innerIndexPtr();
  const int* tp = Tt_.outerIndexPtr();  // column e of Tt = row e of T
  const int* ti = Tt_.innerIndexPtr();
  for (int j = 0; j < K_.cols(); ++j)
    for (int q = kp[j]; q < kp[j + 1]; ++q) {
      const int i = ki[q];
      for (int pa = tp[i]; pa < tp[i + 1]; ++pa)
        for (int pb = tp[j]; pb < tp[j + 1]; ++pb) {
          const int a = ti[pa], b = ti[pb];
          const int* begin = Kr_.innerIndexPtr() + Kr_.outerIndexPtr()[b];
          const int* end = Kr_.innerIndexPtr() + Kr_.outerIndexPtr()[b + 1];
          const int* it = std::lower_bound(begin, end, a);
          if (it == end || *it != a) throw ModelError("internal: K_r pattern incomplete");
          terms_.push_back({static_cast<int>(it - Kr_.innerIndexPtr()), q, pa, pb});
        }
    }
  std::sort(terms_.begin(), terms_.end(),
            [](const Term& x, const Term& y) { return x.dst < y.dst; });
  natural_.resize(model.beams().size());
  springs_.resize(3 * model.ground_springs().size());
  update(model);
}

void System::update(const Model& model) {
  if (model.topology_version() != dofs_.topology_version())
    throw ModelError("System used with a model of a different topology");
  assembler_.assemble(model, K_, M_);
  dofs_.update(model, Tt_);
  const double* tt = Tt_.valuePtr();
  double* t = T_.valuePtr();
  for (std::size_t k = 0; k < t_from_tt_.size(); ++k) t[t_from_tt_[k]] = tt[k];
  const double* k = K_.valuePtr();
  const double* m = M_.valuePtr();
  double* kr = Kr_.valuePtr();
  double* mr = Mr_.valuePtr();
  std::fill(kr, kr + Kr_.nonZeros(), 0.0);
  std::fill(mr, mr + Mr_.nonZeros(), 0.0);
  for (const Term& t : terms_) {
    const double w = tt[t.ta] * tt[t.tb];
    kr[t.dst] += w * k[t.src];
    mr[t.dst] += w * m[t.src];
  }
  for (std::size_t e = 0; e < natural_.size(); ++e) {
    const Beam& b = model.beams()[e];
    const Node& p = model.nodes()[b.n1];
    const Node& q = model.nodes()[b.n2];
    const Section& sec = model.sections()[b.section];
    const double dx = q.x - p.x, dy = q.y - p.y, L = std::hypot(dx, dy);
    const double phi = shear_parameter(sec, L, b.theory);
    const double ei = sec.E * sec.I / ((1.0 + phi) * L);
    natural_[e] = {kDofsPerNode * b.n1, kDofsPerNode * b.n2, dx / L,          dy / L, 1.0 / L,
                   sec.E * sec.A / L,   (4.0 + phi) * ei,    (2.0 - phi) * ei};
  }
  for (std::size_t i = 0; i < model.ground_springs().size(); ++i) {
    const GroundSpring& g = model.ground_springs()[i];
    springs_[3 * i] = {kDofsPerNode * g.node, g.kx};
    springs_[3 * i + 1] = {kDofsPerNode * g.node + 1, g.ky};
    springs_[3 * i + 2] = {kDofsPerNode * g.node + 2, g.kr};
  }
}

void System::stiffness_product(const Eigen::Ref<const Eigen::MatrixXd>& U,
                               Eigen::Ref<Eigen::MatrixXd> F) const {
  F.setZero();
  for (Eigen::Index col = 0; col < U.cols(); ++col) {
    const double* u = U.col(col).data();
    double* f = F.col(col).data();
    for (const Natural& e : natural_) {
      const double du = u[e.d2] - u[e.d1], dv = u[e.d2 + 1] - u[e.d1 + 1];
      const double n = e.ea * (e.c * du + e.s * dv);
      const double psi = (e.c * dv - e.s * du) * e.inv_L;
      const double a = u[e.d1 + 2] - psi, b = u[e.d2 + 2] - psi;
      const double m1 = e.kaa * a + e.kab * b, m2 = e.kab * a + e.kaa * b;
      const double v = (m1 + m2) * e.inv_L;
      const double fx = -e.c * n - e.s * v, fy = -e.s * n + e.c * v;
      f[e.d1] += fx;
      f[e.d1 + 1] += fy;
      f[e.d1 + 2] += m1;
      f[e.d2] -= fx;
      f[e.d2 + 1] -= fy;
      f[e.d2 + 2] += m2;
    }
    for (const Spring& s : springs_) f[s.dof] += s.k * u[s.dof];
  }
}

double System::strain_energy(const Eigen::Ref<const Eigen::VectorXd>& u) const {
  double w = 0;
  for (const Natural& e : natural_) {
    const double du = u[e.d2] - u[e.d1], dv = u[e.d2 + 1] - u[e.d1 + 1];
    const double d = e.c * du + e.s * dv;
    const double psi = (e.c * dv - e.s * du) * e.inv_L;
    const double a = u[e.d1 + 2] - psi, b = u[e.d2 + 2] - psi;
    w += e.ea * d * d + a * (e.kaa * a + e.kab * b) + b * (e.kab * a + e.kaa * b);
  }
  for (const Spring& s : springs_) w += s.k * u[s.dof] * u[s.dof];
  return w;
}

void System::reduce(const Eigen::Ref<const Eigen::MatrixXd>& f,
                    Eigen::Ref<Eigen::MatrixXd> fr) const {
  fr.noalias() = Tt_ * f;
}

void System::expand(const Eigen::Ref<const Eigen::MatrixXd>& q,
                    Eigen::Ref<Eigen::MatrixXd> u) const {
  u.noalias() = T_ * q;
}

std::string System::describe(const Eigen::VectorXd& q) const {
  if (q.size() != num_reduced() || q.size() == 0) return {};
  Eigen::Index imax = 0;
  const double amax = q.cwiseAbs().maxCoeff(&imax);
  if (!(amax > 0.0)) return {};
  std::vector<int> order(q.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return std::abs(q[a]) > std::abs(q[b]); });
  std::string out;
  for (std::size_t k = 0; k < order.size() && k < 8; ++k) {
    const double v = q[order[k]] / q[imax];
    if (std::abs(v) < 0.1) break;
    char buf[32];
    std::snprintf(buf, sizeof buf, " (%+.2f)", v);
    if (!out.empty()) out += ", ";
    out += dofs_.reduced_name(order[k]) + buf;
  }
  return out;
}

}  // namespace stiffmap::fem
