#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "fem/element.hpp"
#include "fem/model.hpp"
#include "fem/system.hpp"

namespace stiffmap::mesh::test {

// The same discrete problem as fem::System (node coordinates, sections, point masses, springs,
// constraints of the fem::Model) assembled and solved in long double (64-bit mantissa): the
// reference the double path is measured against. Euler-Bernoulli elements, consistent or HRZ
// lumped mass, no rotary inertia, T as fem computes it (its entries are 1, slider direction
// components and rigid-body offsets, i.e. coordinate differences rounded once: a geometric
// perturbation of ~1e-17 m that does not grow with the mesh).
struct LongDouble {
  using Scalar = long double;
  using Sparse = Eigen::SparseMatrix<Scalar>;
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Matrix6 = Eigen::Matrix<Scalar, 6, 6>;

  Sparse K, M, T, Kr, Mr;
  // Natural form of every element (System::stiffness_product in long double): with it,
  // displacements() takes one refinement step and eigenvalue() a Rayleigh quotient, so the
  // reference is free of the rounding of its own assembled K (~1e-11 at 64 el/link otherwise).
  struct Natural {
    int d1, d2;
    Scalar c, s, inv_L, ea, kaa, kab;
  };
  std::vector<Natural> natural;
  std::vector<std::pair<int, Scalar>> springs;

  static void element(const fem::Section& s, fem::MassKind kind, Scalar x1, Scalar y1, Scalar x2,
                      Scalar y2, Matrix6& k, Matrix6& m) {
    const Scalar dx = x2 - x1, dy = y2 - y1, L = std::sqrt(dx * dx + dy * dy);
    const Scalar c = dx / L, sn = dy / L;
    const Scalar ea = Scalar(s.E) * Scalar(s.A) / L;
    const Scalar ei = Scalar(s.E) * Scalar(s.I) / (L * L * L);
    k.setZero();
    k(0, 0) = k(3, 3) = ea;
    k(0, 3) = k(3, 0) = -ea;
    const int b[4] = {1, 2, 4, 5};
    const Scalar kb[4][4] = {{12, 6 * L, -12, 6 * L},
                             {6 * L, 4 * L * L, -6 * L, 2 * L * L},
                             {-12, -6 * L, 12, -6 * L},
                             {6 * L, 2 * L * L, -6 * L, 4 * L * L}};
    const Scalar mass = Scalar(s.rho) * Scalar(s.A) * L;
    m.setZero();
    if (kind == fem::MassKind::Lumped) {
      m(0, 0) = m(1, 1) = m(3, 3) = m(4, 4) = mass / 2;
      m(2, 2) = m(5, 5) = mass * L * L / 78;
    } else {
      m(0, 0) = m(3, 3) = mass / 3;
      m(0, 3) = m(3, 0) = mass / 6;
      const Scalar mb[4][4] = {{156, 22 * L, 54, -13 * L},
                               {22 * L, 4 * L * L, 13 * L, -3 * L * L},
                               {54, 13 * L, 156, -22 * L},
                               {-13 * L, -3 * L * L, -22 * L, 4 * L * L}};
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) m(b[i], b[j]) = mass / 420 * mb[i][j];
    }
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) k(b[i], b[j]) = ei * kb[i][j];
    Matrix6 R = Matrix6::Zero();
    for (int o : {0, 3}) {
      R(o, o) = R(o + 1, o + 1) = c;
      R(o, o + 1) = sn;
      R(o + 1, o) = -sn;
      R(o + 2, o + 2) = 1;
    }
    k = (R.transpose() * k * R).eval();
    m = (R.transpose() * m * R).eval();
  }

  LongDouble(const fem::Model& f, const fem::System& sys, bool natural_form = true) {
    const int n = f.num_dofs();
    std::vector<Eigen::Triplet<Scalar>> tk, tm;
    Matrix6 k, m;
    for (const fem::Beam& b : f.beams()) {
      if (b.theory != fem::BeamTheory::EulerBernoulli || f.sections()[b.section].rotary_inertia)
        throw std::invalid_argument("LongDouble: Euler-Bernoulli without rotary inertia only");
      const fem::Node& p = f.nodes()[b.n1];
      const fem::Node& q = f.nodes()[b.n2];
      element(f.sections()[b.section], f.mass_kind, p.x, p.y, q.x, q.y, k, m);
      const int d[6] = {3 * b.n1, 3 * b.n1 + 1, 3 * b.n1 + 2, 3 * b.n2, 3 * b.n2 + 1, 3 * b.n2 + 2};
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) {
          tk.emplace_back(d[i], d[j], k(i, j));
          tm.emplace_back(d[i], d[j], m(i, j));
        }
    }
    for (const fem::PointMass& pm : f.point_masses()) {
      tm.emplace_back(3 * pm.node, 3 * pm.node, pm.m);
      tm.emplace_back(3 * pm.node + 1, 3 * pm.node + 1, pm.m);
      tm.emplace_back(3 * pm.node + 2, 3 * pm.node + 2, pm.J);
    }
    for (const fem::Beam& b : f.beams()) {
      if (!natural_form) break;
      const fem::Node& p = f.nodes()[b.n1];
      const fem::Node& q = f.nodes()[b.n2];
      const fem::Section& s = f.sections()[b.section];
      const Scalar dx = Scalar(q.x) - p.x, dy = Scalar(q.y) - p.y;
      const Scalar L = std::sqrt(dx * dx + dy * dy);
      const Scalar ei = Scalar(s.E) * s.I / L;
      natural.push_back(
          {3 * b.n1, 3 * b.n2, dx / L, dy / L, 1 / L, Scalar(s.E) * s.A / L, 4 * ei, 2 * ei});
    }
    for (const fem::GroundSpring& s : f.ground_springs()) {
      if (!natural_form) break;
      springs.emplace_back(3 * s.node, s.kx);
      springs.emplace_back(3 * s.node + 1, s.ky);
      springs.emplace_back(3 * s.node + 2, s.kr);
    }
    for (const fem::GroundSpring& s : f.ground_springs()) {
      tk.emplace_back(3 * s.node, 3 * s.node, s.kx);
      tk.emplace_back(3 * s.node + 1, 3 * s.node + 1, s.ky);
      tk.emplace_back(3 * s.node + 2, 3 * s.node + 2, s.kr);
    }
    K.resize(n, n);
    M.resize(n, n);
    K.setFromTriplets(tk.begin(), tk.end());
    M.setFromTriplets(tm.begin(), tm.end());
    T = sys.T().cast<Scalar>();
    Kr = Sparse(T.transpose() * K * T);
    Mr = Sparse(T.transpose() * M * T);
  }

  // Long double solve of the double-assembled K_r, M_r (the solve's round-off alone).
  LongDouble(const fem::System& sys) {
    T = sys.T().cast<Scalar>();
    K = sys.K().cast<Scalar>();
    M = sys.M().cast<Scalar>();
    Kr = sys.Kr().cast<Scalar>();
    Mr = sys.Mr().cast<Scalar>();
  }

  // K u (natural form) and u^T K u.
  Vector product(const Vector& u, Scalar* energy = nullptr) const {
    Vector f = Vector::Zero(u.size());
    Scalar w = 0;
    for (const Natural& e : natural) {
      const Scalar du = u[e.d2] - u[e.d1], dv = u[e.d2 + 1] - u[e.d1 + 1];
      const Scalar d = e.c * du + e.s * dv, n = e.ea * d;
      const Scalar psi = (e.c * dv - e.s * du) * e.inv_L;
      const Scalar a = u[e.d1 + 2] - psi, b = u[e.d2 + 2] - psi;
      const Scalar m1 = e.kaa * a + e.kab * b, m2 = e.kab * a + e.kaa * b, v = (m1 + m2) * e.inv_L;
      const Scalar fx = -e.c * n - e.s * v, fy = -e.s * n + e.c * v;
      f[e.d1] += fx;
      f[e.d1 + 1] += fy;
      f[e.d1 + 2] += m1;
      f[e.d2] -= fx;
      f[e.d2 + 1] -= fy;
      f[e.d2 + 2] += m2;
      w += n * d + a * m1 + b * m2;
    }
    for (const auto& [dof, k] : springs) {
      f[dof] += k * u[dof];
      w += k * u[dof] * u[dof];
    }
    if (energy) *energy = w;
    return f;
  }

  // Full-DOF displacements T K_r^{-1} T^T F (refined once in natural form when available).
  Matrix displacements(const Eigen::MatrixXd& F) const {
    Eigen::SimplicialLLT<Sparse> llt(Kr);
    const Matrix f = F.cast<Scalar>();
    Matrix q = llt.solve(Matrix(T.transpose() * f));
    if (natural.empty()) return T * q;
    const Matrix u = T * q;
    Matrix r(u.rows(), u.cols());
    for (Eigen::Index c = 0; c < u.cols(); ++c) r.col(c) = f.col(c) - product(u.col(c));
    q += llt.solve(Matrix(T.transpose() * r));
    return T * q;
  }

  // Eigenvalue of (K_r, M_r) nearest the Rayleigh quotient of x0 (a double approximation of the
  // mode): inverse iteration shifted just below it, to long double round-off.
  Scalar eigenvalue(const Eigen::VectorXd& x0) const {
    Vector x = x0.cast<Scalar>();
    Scalar lambda = x.dot(Kr * x) / x.dot(Mr * x);
    const Sparse A = Kr - (lambda * (1 - Scalar(1e-7))) * Mr;
    Eigen::SimplicialLDLT<Sparse> ldlt(A);
    for (int it = 0; it < 6; ++it) {
      x = ldlt.solve(Vector(Mr * x));
      x /= std::sqrt(x.dot(Mr * x));
      lambda = x.dot(Kr * x);
    }
    if (natural.empty()) return lambda;
    Scalar w = 0;
    (void)product(Vector(T * x), &w);
    return w / x.dot(Mr * x);
  }
};

}  // namespace stiffmap::mesh::test
