#include "compare/evaluate.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "lumped/model.hpp"
#include "mechanism/kinematics.hpp"
#include "mesh/model.hpp"

namespace stiffmap::compare {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A lumped evaluation takes about a microsecond: repeat it until the total is well above the
// clock's resolution and overhead, and report the mean.
template <class F>
double timed_mean(F&& f) {
  constexpr double min_total = 20e-6;
  int n = 0;
  const auto t0 = Clock::now();
  double total = 0;
  do {
    f();
    ++n;
    total = seconds_since(t0);
  } while (total < min_total && n < 1000);
  return total / n;
}

template <class R>
void copy_lumped(const R& res, VariantResult& out) {
  constexpr int n = R::dof;
  out.computed = true;
  out.deflection.setZero();
  out.deflection.head<n>() = res.deflection;
  out.compliance.setZero();
  out.compliance.template topLeftCorner<n, n>() = res.compliance;
  out.frequencies_hz.assign(res.frequencies_hz.data(), res.frequencies_hz.data() + n);
  out.platform_modes = Eigen::MatrixXd::Zero(3, n);
  out.platform_modes.topRows(n) = res.modes;
}

void copy_fe(const mesh::Result& res, VariantResult& out) {
  if (!res.status.ok()) {
    out.computed = false;
    out.error = res.status.message.empty() ? fem::to_string(res.status.code) : res.status.message;
    return;
  }
  out.computed = true;
  out.deflection = res.deflection;
  out.compliance = res.compliance;
  out.frequencies_hz = res.frequencies_hz;
  out.platform_modes = res.platform_modes;
  out.platform_share = res.platform_share;
  out.matched_to_lumped = res.matched_to_lumped;
  out.mac = res.mac;
  out.dofs = res.dofs;
  out.elements = res.elements;
  out.stages = {res.seconds.mesh, res.seconds.assemble, res.seconds.factor, res.seconds.statics,
                res.seconds.eigen};
  out.seconds = res.seconds.total();
}

}  // namespace

struct Evaluator::Impl {
  Impl(const Settings& s, Selection sel)
      : settings(s), selection(sel), lumped(s.mech, s.lumped), fe(s.mech, s.fe, s.lumped) {}

  Settings settings;
  Selection selection;
  lumped::Model lumped;
  lumped::Data lumped_data;
  mesh::Model fe;
  mesh::Data fe_data;
};

double relative(double a, double b) {
  if (!std::isfinite(a) || !std::isfinite(b) || b == 0)
    return std::numeric_limits<double>::quiet_NaN();
  return (a - b) / std::abs(b);
}

Evaluator::Evaluator(const Settings& settings, Selection selection)
    : impl_(std::make_unique<Impl>(settings, selection)) {}
Evaluator::~Evaluator() = default;
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;

PoseResult Evaluator::evaluate(double x_mm, double y_mm, bool warm) {
  Impl& m = *impl_;
  PoseResult out;
  out.x_mm = x_mm;
  out.y_mm = y_mm;
  const mechanism::Pose pose{x_mm * 1e-3, y_mm * 1e-3, 0.0};
  const auto t0 = Clock::now();
  out.reason = mechanism::workspace_check(m.lumped.mech, m.lumped_data.mech, pose);
  out.ik_seconds = seconds_since(t0);
  if (out.reason != mechanism::Reason::Reachable) return out;
  const auto& md = m.lumped_data.mech;
  out.joints = {md.q1, md.q2, md.phi, md.cursor_length};

  if (m.selection.model[0]) {
    if (m.selection.variant[0]) {
      auto& r = out.at(ModelKind::Lumped, VariantKind::Passive);
      r.seconds =
          timed_mean([&] { lumped::evaluate(m.lumped, m.lumped_data, lumped::Variant::Passive); });
      copy_lumped(m.lumped_data.passive, r);
      r.k7 = m.lumped_data.k7;
    }
    if (m.selection.variant[1]) {
      auto& r = out.at(ModelKind::Lumped, VariantKind::NoPassive);
      r.seconds = timed_mean(
          [&] { lumped::evaluate(m.lumped, m.lumped_data, lumped::Variant::NoPassive); });
      copy_lumped(m.lumped_data.no_passive, r);
    }
  }
  if (m.selection.model[1]) {
    // The MAC pairs FE modes with the lumped modes of this pose: both variants are needed
    // even when only the FE columns are asked for.
    if (!m.selection.model[0]) lumped::evaluate(m.lumped, m.lumped_data, pose);
    auto& fd = m.fe_data;
    fd.mech = m.lumped_data.mech;
    lumped::evaluate(m.fe.consistent, fd.consistent, pose);
    const lumped::Variant lv[2] = {lumped::Variant::Passive, lumped::Variant::NoPassive};
    for (int v = 0; v < 2; ++v) {
      if (!m.selection.variant[v]) continue;
      if (!warm) fd.mesh(lv[v]).clear_warm_start();
      (void)mesh::evaluate(m.fe, fd, lv[v], m.lumped_data);
      copy_fe(fd.result(lv[v]), out.r[1][v]);
    }
  }
  return out;
}

Evaluator::FeShape Evaluator::fe_shape(VariantKind v) const {
  FeShape s;
  const auto& mesh = impl_->fe_data.mesh(v == VariantKind::Passive ? lumped::Variant::Passive
                                                                   : lumped::Variant::NoPassive);
  if (!mesh.built()) return s;
  for (const auto& n : mesh.fem_model().nodes()) s.nodes.emplace_back(n.x, n.y);
  for (const auto& b : mesh.fem_model().beams()) s.elements.emplace_back(b.n1, b.n2);
  if (impl_->settings.fe.platform == mesh::MemberModel::Rigid) {
    // The rigid platform has no elements: draw it (and a rigid cursor) between its nodes.
    const int B = mesh.node_B();
    s.elements.emplace_back(mesh.last_node(mesh::Member::Link2), B);
    s.elements.emplace_back(B, mesh.last_node(mesh::Member::Link4));
    if (v == VariantKind::Passive && impl_->settings.fe.cursor == mesh::MemberModel::Rigid)
      s.elements.emplace_back(B, mesh.last_node(mesh::Member::Coupler7));
  }
  s.modes = mesh.mode_shapes();
  return s;
}

}  // namespace stiffmap::compare
