#include "mesh/model.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "fem/element.hpp"
#include "mechanism/kinematics.hpp"
#include "mesh/stages.hpp"

namespace stiffmap::mesh {

double seconds_since(Clock::time_point& t) {
  const Clock::time_point now = Clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

namespace {

using mechanism::Vec2;

fem::Section make_section(const mechanism::Params& p, double area, double inertia, double mass,
                          double length) {
  fem::Section s;
  s.E = p.E;
  s.nu = p.poisson;
  s.A = area;
  s.I = inertia;
  s.rho = mass / (area * length);
  s.kappa = p.shear_coefficient;
  s.rotary_inertia = false;  // the lumped I_z = m l^2 / 12 is what EB's consistent mass gives
  return s;
}

std::vector<fem::Section> make_sections(const mechanism::Params& p) {
  std::vector<fem::Section> s(kMemberCount);
  const auto& l = p.link;
  const auto bar = [&](int i, double whole) {
    return make_section(p, l[i].area, l[i].inertia, l[i].mass, whole);
  };
  s[static_cast<int>(Member::Link1)] = bar(1, l[1].length);
  s[static_cast<int>(Member::Link2)] = bar(2, l[2].length);
  s[static_cast<int>(Member::Link3)] = bar(3, l[3].length);
  s[static_cast<int>(Member::Link4)] = bar(4, l[4].length);
  s[static_cast<int>(Member::Crank7)] = bar(7, l[7].length);
  s[static_cast<int>(Member::Crank8)] = bar(8, l[8].length);
  s[static_cast<int>(Member::Coupler7)] = bar(6, 2 * l[6].length);
  s[static_cast<int>(Member::Coupler8)] = bar(6, 2 * l[6].length);
  s[static_cast<int>(Member::Cursor)] = make_section(p, p.cursor.area, p.cursor.inertia, 0, 1);
  s[static_cast<int>(Member::Platform)] = bar(5, 2 * l[5].length);
  return s;
}

}  // namespace

int link_of(Member m) {
  switch (m) {
    case Member::Link1:
      return 1;
    case Member::Link2:
      return 2;
    case Member::Link3:
      return 3;
    case Member::Link4:
      return 4;
    case Member::Crank7:
      return 7;
    case Member::Crank8:
      return 8;
    case Member::Coupler7:
    case Member::Coupler8:
      return 6;
    case Member::Cursor:
    case Member::Platform:
      return 5;
  }
  return 0;
}

Model::Model(const mechanism::Params& p, const Options& o)
    : mech(p), options(o), load(p.load_fx, p.load_fy, p.load_mz), sections_(make_sections(p)) {
  if (o.elements_per_link < 1 || o.elements_per_link > kMaxElementsPerMember)
    throw std::invalid_argument("fe.elements_per_link must be between 1 and " +
                                std::to_string(kMaxElementsPerMember));
  if (!(o.element_length >= 0) || !std::isfinite(o.element_length))
    throw std::invalid_argument("fe.element_length must be >= 0 and finite");
  if (o.modes < 1) throw std::invalid_argument("fe.modes must be >= 1");
  if (o.modes_max < 0) throw std::invalid_argument("fe.modes_max must be >= 0");
  if (o.platform == MemberModel::Beam && !(p.link[5].area > 0 && p.link[5].inertia > 0))
    throw std::invalid_argument("fe.platform = beam needs links.l5 area and I > 0");
  if (o.cursor == MemberModel::Beam && !(p.cursor.area > 0 && p.cursor.inertia > 0))
    throw std::invalid_argument("fe.cursor = beam needs links.cursor area and I > 0");
}

int Model::elements_for(double length) const {
  if (options.element_length <= 0) return options.elements_per_link;
  // The tolerance keeps an exact multiple (400 mm / 50 mm) from gaining an element to round-off.
  const double n = std::ceil(length / options.element_length - 1e-9);
  if (!(n <= kMaxElementsPerMember))
    throw std::invalid_argument("fe.element_length gives more than " +
                                std::to_string(kMaxElementsPerMember) + " elements on a member");
  return std::max(1, static_cast<int>(n));
}

Mesh::Mesh() = default;
Mesh::~Mesh() = default;
Mesh::Mesh(Mesh&&) noexcept = default;
Mesh& Mesh::operator=(Mesh&&) noexcept = default;

// Lays the mesh out at a pose: on a topology change it builds the fem::Model, otherwise it
// walks the same sequence and only moves the nodes (and turns the slider).
struct Layout {
  Mesh& m;
  const Model& model;
  bool build;
  int next = 0;

  int node(const Vec2& p) {
    if (build) {
      m.positions_.push_back(p);
      return m.fem_.add_node(p.x(), p.y());
    }
    m.fem_.set_node_position(next, p.x(), p.y());
    return next++;
  }

  // Member from node a (at pa) to pb in n elements; its last node is `end` if given, else new.
  int member(Member id, int a, const Vec2& pa, const Vec2& pb, int n, int end = -1) {
    int prev = a;
    const fem::BeamTheory theory = model.options.element;
    for (int i = 1; i <= n; ++i) {
      const int cur = (i == n && end >= 0) ? end : node(pa + (pb - pa) * (double(i) / n));
      if (build) {
        m.fem_.add_beam(prev, cur, section_[static_cast<int>(id)], theory);
        m.members_.push_back(id);
      }
      prev = cur;
    }
    if (build) m.ends_[static_cast<int>(id)] = {a, prev};
    return prev;
  }

  std::array<int, kMemberCount> section_{};

  void layout(const mechanism::Data& md, Variant v, const std::vector<int>& counts) {
    const mechanism::Joints& j = md.joints;
    const Options& o = model.options;
    const mechanism::Params& p = model.mech.params;
    const bool chain = v == Variant::Passive;
    const bool rigid_platform = o.platform == MemberModel::Rigid;
    const bool rigid_cursor = o.cursor == MemberModel::Rigid;
    fem::Model& f = m.fem_;
    const auto count = [&](Member id) { return counts[static_cast<int>(id)]; };
    if (build) {
      f = fem::Model{};
      f.mass_kind = o.mass;
      m.positions_.clear();
      m.members_.clear();
      m.ends_.assign(kMemberCount, {-1, -1});
      for (int i = 0; i < kMemberCount; ++i)
        section_[i] = f.add_section(model.section(static_cast<Member>(i)));
    }

    const int B = node(j.B);
    m.node_B_ = B;
    int b1 = -1, b2 = -1, top = -1;
    std::vector<int> rigid;
    if (rigid_platform) {
      b1 = node(j.B1);
      b2 = node(j.B2);
      if (build) rigid = {b1, b2};
    } else {
      b2 = node(j.B2);
      member(Member::Platform, b2, j.B2, j.B, count(Member::Platform) / 2, B);
      b1 = member(Member::Platform, B, j.B, j.B1, count(Member::Platform) / 2);
      if (build) m.ends_[static_cast<int>(Member::Platform)] = {b2, b1};
    }
    if (chain) {
      if (rigid_cursor) {
        top = node(j.C6);
        if (build) rigid.push_back(top);
      } else {
        top = member(Member::Cursor, B, j.B, j.C6, count(Member::Cursor));
      }
    }

    const int o1 = node(j.O1);
    const int a1 = member(Member::Link1, o1, j.O1, j.A1, count(Member::Link1));
    const int a1b = node(j.A1);
    const int b1b = member(Member::Link2, a1b, j.A1, j.B1, count(Member::Link2));
    const int o2 = node(j.O2);
    const int a2 = member(Member::Link3, o2, j.O2, j.A2, count(Member::Link3));
    const int a2b = node(j.A2);
    const int b2b = member(Member::Link4, a2b, j.A2, j.B2, count(Member::Link4));

    int c6 = -1;
    if (chain) {
      const int p7 = node(j.P7);
      const int c7 = member(Member::Crank7, p7, j.P7, j.C7, count(Member::Crank7));
      const int p8 = node(j.P8);
      const int c8 = member(Member::Crank8, p8, j.P8, j.C8, count(Member::Crank8));
      const int c7b = node(j.C7);
      c6 = member(Member::Coupler7, c7b, j.C7, j.C6, count(Member::Coupler7));
      const int c8b = member(Member::Coupler8, c6, j.C6, j.C8, count(Member::Coupler8));
      if (build) {
        f.fix_translations(p7);
        f.fix_translations(p8);
        f.add_pin(c7, c7b);
        f.add_pin(c8, c8b);
      }
    }

    const double th = md.pose.theta;
    const Eigen::Vector2d n(-std::sin(th), std::cos(th));
    if (!build) {
      if (m.slider_ >= 0) f.set_slider_direction(m.slider_, n);
      return;
    }
    const double L5 = model.mech.L5;
    if (rigid_platform) f.add_point_mass(B, p.link[5].mass, p.link[5].mass * 4 * L5 * L5 / 12);
    if (!rigid.empty()) f.add_rigid_body(B, rigid);
    f.add_pin(a1, a1b);
    f.add_pin(b1, b1b);
    f.add_pin(a2, a2b);
    f.add_pin(b2, b2b);
    for (int o : {o1, o2}) {
      f.fix_translations(o);
      if (std::isinf(p.actuator_stiffness))
        f.fix(o, fem::Dof::Rz);
      else
        f.add_ground_spring(o, 0, 0, p.actuator_stiffness);
    }
    m.slider_ = -1;
    if (chain)
      m.slider_ = f.add_slider(top, c6, n);
    else
      f.fix(B, fem::Dof::Rz);
  }
};

// Element count of every member at this pose, into c (no allocation once sized).
void Stages::topology(const Model& model, const mechanism::Data& md, Variant v,
                      std::vector<int>& c) {
  c.assign(kMemberCount, 0);
  const auto set = [&](Member id, double length) {
    c[static_cast<int>(id)] = model.elements_for(length);
  };
  set(Member::Link1, model.mech.L1);
  set(Member::Link2, model.mech.L2);
  set(Member::Link3, model.mech.L3);
  set(Member::Link4, model.mech.L4);
  if (model.options.platform == MemberModel::Beam)
    c[static_cast<int>(Member::Platform)] = 2 * model.elements_for(model.mech.L5);
  if (v == Variant::Passive) {
    set(Member::Crank7, model.mech.L7);
    set(Member::Crank8, model.mech.L8);
    set(Member::Coupler7, model.mech.L6);
    set(Member::Coupler8, model.mech.L6);
    if (model.options.cursor == MemberModel::Beam) set(Member::Cursor, md.cursor_length);
  }
}

// Returns true when the previous topology was reused.
bool Stages::mesh(const Model& model, const mechanism::Data& md, Variant v, Mesh& m) {
  std::vector<int>& counts = m.scratch_counts_;
  topology(model, md, v, counts);
  const bool reuse = m.system_ && counts == m.counts_;
  Layout a{m, model, !reuse};
  a.layout(md, v, counts);
  if (!reuse) {
    m.counts_ = counts;
    m.system_.reset();
    m.statics_ = fem::StaticSolver{};
    m.eigen_ = fem::EigenSolver{};
    m.warm_.resize(0, 0);
  }
  return reuse;
}

void Stages::build_only(const Model& model, const mechanism::Data& md, Variant v, Mesh& m) {
  if (mesh(model, md, v, m))
    m.system_->update(m.fem_);
  else
    m.system_ = std::make_unique<fem::System>(m.fem_);
}

// Share of each mode's kinetic energy per member: phi_e^T M_e phi_e with fem's element mass
// matrix M_e = R^T M_local R (R the element's rotation), evaluated as (R phi_e)^T M_local
// (R phi_e); the point masses into the last row. Fixed-size temporaries: no allocation once
// res.member_energy has its size.
void Stages::member_energy(const Mesh& m, int k, Result& res) {
  res.member_energy.setZero(kMemberCount + 1, k);
  const fem::Model& f = m.fem_;
  const Eigen::MatrixXd& phi = m.modes_full_;
  for (std::size_t e = 0; e < f.beams().size(); ++e) {
    const fem::Beam& b = f.beams()[e];
    const fem::Node& p = f.nodes()[b.n1];
    const fem::Node& q = f.nodes()[b.n2];
    const double dx = q.x - p.x, dy = q.y - p.y, L = std::hypot(dx, dy);
    const double c = dx / L, s = dy / L;
    const fem::Matrix6 Ml = fem::local_mass(f.sections()[b.section], L, b.theory, f.mass_kind);
    const int d1 = f.dof(b.n1, fem::Dof::Ux), d2 = f.dof(b.n2, fem::Dof::Ux);
    const int row = static_cast<int>(m.members_[e]);
    for (int j = 0; j < k; ++j) {
      Eigen::Matrix<double, 6, 1> u;
      for (const auto& [o, d] : {std::pair{0, d1}, std::pair{3, d2}}) {
        const double ux = phi(d, j), uy = phi(d + 1, j);
        u(o) = c * ux + s * uy;
        u(o + 1) = -s * ux + c * uy;
        u(o + 2) = phi(d + 2, j);
      }
      res.member_energy(row, j) += u.dot(Ml * u);
    }
  }
  for (const fem::PointMass& pm : f.point_masses()) {
    const int d = f.dof(pm.node, fem::Dof::Ux);
    for (int j = 0; j < k; ++j)
      res.member_energy(kPointMassRow, j) +=
          pm.m * (phi(d, j) * phi(d, j) + phi(d + 1, j) * phi(d + 1, j)) +
          pm.J * phi(d + 2, j) * phi(d + 2, j);
  }
}

template <int N>
void Stages::prepare(const Model& model, Mesh& m, Result& res, const mechanism::Data& md,
                     Variant v) {
  Clock::time_point t = Clock::now();
  res.reused = mesh(model, md, v, m);
  res.seconds = Seconds{};
  res.seconds.mesh = seconds_since(t);
  if (res.reused) {
    m.system_->update(m.fem_);
  } else {
    m.system_ = std::make_unique<fem::System>(m.fem_);
    const int full = m.system_->num_full();
    m.F_.setZero(full, N);
    for (int c = 0; c < N; ++c) m.F_(m.fem_.dof(m.node_B_, static_cast<fem::Dof>(c)), c) = 1.0;
    m.U_.setZero(full, N);
  }
  const fem::System& sys = *m.system_;
  res.dofs = sys.num_reduced();
  res.full_dofs = sys.num_full();
  res.nodes = m.fem_.num_nodes();
  res.elements = static_cast<int>(m.fem_.beams().size());
  res.seconds.assemble = seconds_since(t);
  res.compliance.setZero();
  res.stiffness.setZero();
  res.deflection.setZero();
  res.static_mass.setZero();
  res.frequencies_hz.clear();
  res.platform_modes.setZero();
  res.member_energy.setZero();
  res.certificate = fem::Certificate{};
  res.modes_below = -1;
}

template <int N>
void Stages::read_statics(const Model& model, const Mesh& m, const Eigen::MatrixXd& q,
                          Result& res) {
  const int dB = m.fem_.dof(m.node_B_, fem::Dof::Ux);
  res.compliance.topLeftCorner<N, N>() = m.U_.block<N, N>(dB, 0);
  res.stiffness.topLeftCorner<N, N>() =
      res.compliance.topLeftCorner<N, N>().inverse();  // N <= 3: closed-form inverse
  res.deflection.head<N>() = res.compliance.topLeftCorner<N, N>() * model.load.head<N>();
  if (model.options.static_mass) {
    const Eigen::MatrixXd Mq = m.system_->Mr().selfadjointView<Eigen::Lower>() * q;
    res.static_mass.topLeftCorner<N, N>() = q.transpose() * Mq;
  }
}

int Stages::mode_count(const Model& model, const Result& res, int below) {
  int k = model.options.modes;
  if (below != -2) {
    k = std::max(3, below);
    if (model.options.modes_max > 0) k = std::min(k, model.options.modes_max);
  }
  return std::min(k, res.dofs - 1);
}

template <int N>
fem::Status Stages::finish_modes(Mesh& m, Result& res, Eigen::MatrixXd* expanded) {
  const int k = static_cast<int>(m.modes_.eigenvalues.size());
  for (int i = 0; i < k; ++i) {
    if (!(m.modes_.eigenvalues(i) > 0)) {
      res.status =
          fem::Status::failure(fem::StatusCode::NotPositiveDefinite,
                               "FE eigenvalue " + std::to_string(i) + " is " +
                                   std::to_string(m.modes_.eigenvalues(i)) + " (not positive)");
      return res.status;
    }
  }
  const fem::System& sys = *m.system_;
  const int dB = m.fem_.dof(m.node_B_, fem::Dof::Ux);
  m.warm_ = m.modes_.shapes;
  if (expanded && expanded->rows() == res.full_dofs && expanded->cols() == k) {
    m.modes_full_.swap(*expanded);
  } else {
    m.modes_full_.resize(res.full_dofs, k);
    sys.expand(m.modes_.shapes, m.modes_full_);
  }
  res.platform_modes.setZero(3, k);
  res.platform_modes.topRows<N>() = m.modes_full_.block(dB, 0, N, k);
  res.frequencies_hz.resize(k);
  for (int i = 0; i < k; ++i)
    res.frequencies_hz[i] = std::sqrt(m.modes_.eigenvalues(i)) / (2 * std::numbers::pi);
  member_energy(m, k, res);
  return res.status;
}

template <int N>
fem::Status Stages::solve(const Model& model, Mesh& m, Result& res, const mechanism::Data& md,
                          Variant v, double below_hz) {
  prepare<N>(model, m, res, md, v);
  return solve_prepared<N>(model, m, res, below_hz);
}

template <int N>
fem::Status Stages::solve_prepared(const Model& model, Mesh& m, Result& res, double below_hz) {
  Clock::time_point t = Clock::now();
  const fem::System& sys = *m.system_;
  res.status = m.statics_.factorize(sys);
  res.seconds.factor = seconds_since(t);
  if (!res.status.ok()) return res.status;
  m.statics_.set_refinement(model.options.refine);
  res.status = m.statics_.solve(sys, m.F_, m.U_);
  if (!res.status.ok()) return res.status;
  const double static_residual = model.options.certify ? m.statics_.relative_residual(sys) : 0.0;
  read_statics<N>(model, m, m.statics_.reduced_solution(), res);
  res.seconds.statics = seconds_since(t);

  int below = -2;
  if (below_hz > 0) {
    const double w = 2 * std::numbers::pi * below_hz;
    below = -1;
    for (int p = 0; p < 4 && below < 0; ++p)
      below = m.eigen_.count_below(sys.Kr(), sys.Mr(), w * w * (1 + 1e-9 * (1 << p)));
    res.modes_below = below;
  }
  fem::EigenOptions eo;
  eo.num_modes = mode_count(model, res, below);
  eo.method = fem::EigenMethod::StandardLanczos;
  eo.shift = 0.0;  // K_r has just factorized: positive definite, and its factor is reused
  eo.stiffness_factor = &m.statics_.cholesky();
  eo.certify = model.options.certify;
  eo.rayleigh_quotient = model.options.refine;
  eo.start = (res.reused && m.warm_.rows() == res.dofs && m.warm_.cols() == eo.num_modes) ? &m.warm_
                                                                                          : nullptr;
  res.status = m.eigen_.solve(sys, eo, m.modes_);
  res.certificate = m.modes_.certificate;
  res.certificate.static_residual = static_residual;
  if (res.certificate.certified() && static_residual > fem::kStaticResidualBound)
    res.certificate.status = fem::Certification::Residual;
  if (!res.status.ok()) return res.status;
  const fem::Status st = finish_modes<N>(m, res);
  res.seconds.eigen = seconds_since(t);
  return st;
}

template void Stages::prepare<2>(const Model&, Mesh&, Result&, const mechanism::Data&, Variant);
template void Stages::prepare<3>(const Model&, Mesh&, Result&, const mechanism::Data&, Variant);
template void Stages::read_statics<2>(const Model&, const Mesh&, const Eigen::MatrixXd&, Result&);
template void Stages::read_statics<3>(const Model&, const Mesh&, const Eigen::MatrixXd&, Result&);
template fem::Status Stages::finish_modes<2>(Mesh&, Result&, Eigen::MatrixXd*);
template fem::Status Stages::finish_modes<3>(Mesh&, Result&, Eigen::MatrixXd*);
template fem::Status Stages::solve_prepared<2>(const Model&, Mesh&, Result&, double);
template fem::Status Stages::solve_prepared<3>(const Model&, Mesh&, Result&, double);

void build_mesh(const Model& model, Data& data, const mechanism::Data& pose, Variant variant) {
  Stages::build_only(model, pose, variant, data.mesh(variant));
}

fem::Status evaluate(const Model& model, Data& data, const mechanism::Data& pose, Variant variant,
                     double modes_below_hz) {
  if (variant == Variant::Passive)
    return Stages::solve<3>(model, data.mesh(variant), data.result(variant), pose, variant,
                            modes_below_hz);
  return Stages::solve<2>(model, data.mesh(variant), data.result(variant), pose, variant,
                          modes_below_hz);
}

fem::Status evaluate(const Model& model, Data& data, const mechanism::Data& pose, Variant variant) {
  return evaluate(model, data, pose, variant, model.options.modes_below_hz);
}

}  // namespace stiffmap::mesh
