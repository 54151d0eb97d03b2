#include "compare/evaluate.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "compare/fe_error.hpp"
#include "compare/pairing.hpp"
#include "compare/parts.hpp"
#include "lumped/model.hpp"
#include "mechanism/kinematics.hpp"
#include "mechanism/variant.hpp"
#include "mesh/model.hpp"

namespace stiffmap::compare {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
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

void copy_fe(const mesh::Result& res, const Pairing& pairing, VariantResult& out) {
  out.certificate = res.certificate;
  out.modes_below = res.modes_below;
  out.certified = res.status.ok() && res.certificate.certified();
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
  out.member_energy = res.member_energy;
  out.platform_share = pairing.platform_share;
  out.matched_to_lumped = pairing.matched_to_lumped;
  out.mac = pairing.mac;
  out.dofs = res.dofs;
  out.elements = res.elements;
  out.nodes = res.nodes;
  out.stages = res.seconds;
  out.seconds = res.seconds.total();
}

}  // namespace

struct Evaluator::Impl {
  Impl(const Settings& s, Selection sel)
      : settings(s),
        selection(sel),
        lumped(s.mech, s.lumped),
        consistent(s.mech, lumped::Options{lumped::PassiveInertia::Consistent}),
        fe(s.mech, s.fe),
        has_half(sel.fe && sel.fe_error && half_mesh(s.fe, half_options)),
        fe_half(s.mech, half_options),
        has_quarter(has_half && half_mesh(half_options, quarter_options)),
        fe_quarter(s.mech, quarter_options) {}

  Settings settings;
  Selection selection;
  lumped::Model lumped;      // the caller's reading (settings.lumped): results, MAC weighting
  lumped::Model consistent;  // the consistent reading: the FE modes' platform share
  mechanism::Data mech;      // the pose's inverse kinematics, solved once
  lumped::Data lumped_data;
  lumped::Data consistent_data;
  mesh::Model fe;
  mesh::Data fe_data;
  Pairing pairing;
  mesh::Options half_options;
  bool has_half;
  mesh::Model fe_half;  // n/2 elements a link, for the discretisation error
  mesh::Data fe_half_data;
  mesh::Options quarter_options;
  bool has_quarter;
  mesh::Model fe_quarter;  // n/4 elements a link, for the observed order of that error
  mesh::Data fe_quarter_data;
};

namespace {

// fe.modes = "auto": the bound of this pose and variant from its lumped frequencies; 0 for a fixed
// count.
double modes_below_hz(const Settings& s, const lumped::Data& lumped, Variant v) {
  if (!s.fe_modes_auto) return 0;
  const double f = v == Variant::Passive ? lumped.passive.frequencies_hz.maxCoeff()
                                         : lumped.no_passive.frequencies_hz.maxCoeff();
  return std::isfinite(f) ? kAutoModesFactor * f : 0;
}

void name_modes(VariantResult& r) {
  r.mode_part.clear();
  r.mode_part_share.clear();
  if (!r.computed) return;
  for (int j = 0; j < static_cast<int>(r.frequencies_hz.size()); ++j) {
    const auto shares = part_shares(r, j);
    const int p = dominant_part(shares);
    r.mode_part.push_back(p);
    r.mode_part_share.push_back(shares[static_cast<std::size_t>(p)]);
  }
}

}  // namespace

Evaluator::Evaluator(const Settings& settings, Selection selection)
    : impl_(std::make_unique<Impl>(settings, selection)) {}
Evaluator::~Evaluator() = default;
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;

PoseRecord Evaluator::record(double x_mm, double y_mm, bool warm) {
  Impl& m = *impl_;
  PoseRecord out;
  out.x_mm = x_mm;
  out.y_mm = y_mm;
  const mechanism::Pose pose{x_mm * 1e-3, y_mm * 1e-3, 0.0};
  const auto t0 = Clock::now();
  out.reason = mechanism::workspace_check(m.lumped.mech, m.mech, pose);
  out.ik_seconds = seconds_since(t0);
  if (out.reason != mechanism::Reason::Reachable) return out;
  const mechanism::Data& md = m.mech;
  out.joints = {md.q1, md.q2, md.phi, md.cursor_length, md.joints};

  // Every model below works on md: the inverse kinematics is not solved again.
  bool lumped_done[2] = {false, false};
  const bool both = m.selection.passive && m.selection.no_passive;
  if (m.selection.lumped) {
    // Both variants share their common quantities: one evaluation, its time split evenly.
    double shared_seconds = 0;
    if (both) {
      const auto t = Clock::now();
      m.lumped_data.mech = md;
      lumped::evaluate(m.lumped, m.lumped_data);
      shared_seconds = 0.5 * seconds_since(t);
    }
    for (int v = 0; v < 2; ++v) {
      if (!m.selection.has(static_cast<Variant>(v))) continue;
      auto& r = out.r[0][v];
      if (both) {
        r.seconds = shared_seconds;
      } else {
        const auto t = Clock::now();
        lumped::evaluate(m.lumped, m.lumped_data, md, static_cast<Variant>(v));
        r.seconds = seconds_since(t);
      }
      if (v == 0) {
        copy_lumped(m.lumped_data.passive, r);
        r.k7 = m.lumped_data.k7;
      } else {
        copy_lumped(m.lumped_data.no_passive, r);
      }
      lumped_done[v] = true;
    }
  }
  if (m.selection.fe) {
    // The pairing needs the lumped modes of this pose in the caller's reading (MAC weighting)
    // and in the consistent one (platform share), even when only the FE columns are asked for.
    const bool same_reading =
        m.settings.lumped.passive_inertia == lumped::PassiveInertia::Consistent;
    if (both && !m.selection.lumped) {
      m.lumped_data.mech = md;
      lumped::evaluate(m.lumped, m.lumped_data);
    }
    if (both && !same_reading) {
      m.consistent_data.mech = md;
      lumped::evaluate(m.consistent, m.consistent_data);
    }
    if (both) lumped_done[0] = lumped_done[1] = true;
    for (int v = 0; v < 2; ++v) {
      if (!m.selection.has(static_cast<Variant>(v))) continue;
      const mechanism::Variant mv = static_cast<Variant>(v);
      if (!lumped_done[v]) lumped::evaluate(m.lumped, m.lumped_data, md, mv);
      const lumped::Data& cons = same_reading ? m.lumped_data : m.consistent_data;
      if (!same_reading && !both) lumped::evaluate(m.consistent, m.consistent_data, md, mv);
      if (!warm) m.fe_data.mesh(mv).clear_warm_start();
      const double below_hz = modes_below_hz(m.settings, m.lumped_data, mv);
      const fem::Status st = mesh::evaluate(m.fe, m.fe_data, md, mv, below_hz);
      if (st.ok()) pair(m.lumped_data, cons, mv, m.fe_data.result(mv).platform_modes, m.pairing);
      copy_fe(m.fe_data.result(mv), m.pairing, out.r[1][v]);
      name_modes(out.r[1][v]);
      if (st.ok()) {
        const mesh::Mesh& fm = m.fe_data.mesh(mv);
        out.r[1][v].mode_shapes = fm.mode_shapes();
        out.r[1][v].mass_mode_shapes = fm.system().M() * fm.mode_shapes();
      }
      if (st.ok() && m.has_half) {
        const auto t = Clock::now();
        if (!warm) m.fe_half_data.mesh(mv).clear_warm_start();
        // The statuses are in the results.
        (void)mesh::evaluate(m.fe_half, m.fe_half_data, md, mv, below_hz);
        const mesh::Result* quarter = nullptr;
        if (m.has_quarter) {
          if (!warm) m.fe_quarter_data.mesh(mv).clear_warm_start();
          (void)mesh::evaluate(m.fe_quarter, m.fe_quarter_data, md, mv, below_hz);
          quarter = &m.fe_quarter_data.result(mv);
        }
        DiscretisationError e = estimate_discretisation_error(
            m.fe_data.result(mv), m.fe_half_data.result(mv), quarter,
            frequency_order(m.settings.fe), m.settings.mech.link[5].length);
        out.r[1][v].frequency_disc_rel = std::move(e.frequency_rel);
        out.r[1][v].deflection_disc_rel = e.deflection_rel;
        out.r[1][v].disc_seconds = seconds_since(t);
      }
    }
  }
  return out;
}

const mesh::Mesh* Evaluator::fe_mesh(Variant v) const {
  const auto& mesh = impl_->fe_data.mesh(v);
  return mesh.built() ? &mesh : nullptr;
}

Evaluator::FeShape Evaluator::fe_shape(Variant v) const {
  FeShape s;
  const auto& mesh = impl_->fe_data.mesh(v);
  if (!mesh.built()) return s;
  for (const auto& n : mesh.fem_model().nodes()) s.nodes.emplace_back(n.x, n.y);
  for (const auto& b : mesh.fem_model().beams()) s.elements.emplace_back(b.n1, b.n2);
  if (impl_->settings.fe.platform == mesh::MemberModel::Rigid) {
    // The rigid platform has no elements: draw it (and a rigid cursor) between its nodes.
    const int B = mesh.node_B();
    s.elements.emplace_back(mesh.last_node(mesh::Member::Link2), B);
    s.elements.emplace_back(B, mesh.last_node(mesh::Member::Link4));
    if (v == Variant::Passive && impl_->settings.fe.cursor == mesh::MemberModel::Rigid)
      s.elements.emplace_back(B, mesh.last_node(mesh::Member::Coupler7));
  }
  s.modes = mesh.mode_shapes();
  return s;
}

}  // namespace stiffmap::compare
