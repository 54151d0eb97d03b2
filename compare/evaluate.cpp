#include "compare/evaluate.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "compare/fe_error.hpp"
#include "compare/pairing.hpp"
#include "compare/parts.hpp"
#include "lumped/model.hpp"
#include "mechanism/kinematics.hpp"
#include "mechanism/variant.hpp"
#include "mesh/batch.hpp"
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
  // Per pose of a batch (record() uses the first): the inverse kinematics, solved once, and
  // the lumped results in both readings.
  std::array<mechanism::Data, kBatch> mech;
  std::array<lumped::Data, kBatch> lumped_data;
  std::array<lumped::Data, kBatch> consistent_data;
  mesh::Model fe;
  mesh::BatchData fe_data;
  Pairing pairing;
  mesh::Options half_options;
  bool has_half;
  mesh::Model fe_half;  // n/2 elements a link, for the discretisation error
  mesh::BatchData fe_half_data;
  mesh::Options quarter_options;
  bool has_quarter;
  mesh::Model fe_quarter;  // n/4 elements a link, for the observed order of that error
  mesh::BatchData fe_quarter_data;
  // The FE lane of each pose of the last record_batch (-1: not solved); after record(), none.
  std::array<int, kBatch> fe_lane{};
  int batch_count = 0;

  bool same_reading() const {
    return settings.lumped.passive_inertia == lumped::PassiveInertia::Consistent;
  }
  // The inverse kinematics and the lumped models of a pose into slot i; false if unreachable.
  bool begin(double x_mm, double y_mm, int i, PoseRecord& out);
  double below_hz(int i, Variant v) const;
  // The FE result of variant v of slot i's pose, solved into `fe`, paired and copied to `out`.
  void take_fe(int i, const mesh::Data& fe, Variant v, PoseRecord& out);
  void take_error(const mesh::Data& fe, const mesh::Data& half, const mesh::Data* quarter,
                  Variant v, double seconds, PoseRecord& out) const;
  // The FE of slot i's pose, pose by pose (lane 0 of each mesh), and its error estimate; `warm`
  // starts each eigen solve from the previous pose's modes.
  void fe_one(int i, bool warm, PoseRecord& out);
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

bool Evaluator::Impl::begin(double x_mm, double y_mm, int i, PoseRecord& out) {
  out = PoseRecord{};
  out.x_mm = x_mm;
  out.y_mm = y_mm;
  const mechanism::Pose pose{x_mm * 1e-3, y_mm * 1e-3, 0.0};
  const auto t0 = Clock::now();
  out.reason = mechanism::workspace_check(lumped.mech, mech[i], pose);
  out.ik_seconds = seconds_since(t0);
  if (out.reason != mechanism::Reason::Reachable) return false;
  const mechanism::Data& md = mech[i];
  out.joints = {md.q1, md.q2, md.phi, md.cursor_length, md.joints};
  // Every model works on md: the inverse kinematics is not solved again. The pairing needs the
  // lumped modes in the caller's reading (MAC weighting) and in the consistent one (platform
  // share), even when only the FE columns are asked for.
  if (!(selection.lumped || selection.fe)) return true;
  // Both variants share their common quantities: one evaluation, its time split evenly.
  const bool both = selection.passive && selection.no_passive;
  double shared_seconds = 0;
  if (both) {
    const auto t = Clock::now();
    lumped_data[i].mech = md;
    lumped::evaluate(lumped, lumped_data[i]);
    shared_seconds = 0.5 * seconds_since(t);
    if (selection.fe && !same_reading()) {
      consistent_data[i].mech = md;
      lumped::evaluate(consistent, consistent_data[i]);
    }
  }
  for (int v = 0; v < 2; ++v) {
    const Variant mv = static_cast<Variant>(v);
    if (!selection.has(mv)) continue;
    const auto t = Clock::now();
    if (!both) lumped::evaluate(lumped, lumped_data[i], md, mv);
    if (selection.lumped) {
      auto& r = out.r[0][v];
      r.seconds = both ? shared_seconds : seconds_since(t);
      if (v == 0) {
        copy_lumped(lumped_data[i].passive, r);
        r.k7 = lumped_data[i].k7;
      } else {
        copy_lumped(lumped_data[i].no_passive, r);
      }
    }
    if (selection.fe && !same_reading() && !both)
      lumped::evaluate(consistent, consistent_data[i], md, mv);
  }
  return true;
}

double Evaluator::Impl::below_hz(int i, Variant v) const {
  return modes_below_hz(settings, lumped_data[i], v);
}

void Evaluator::Impl::take_fe(int i, const mesh::Data& fe, Variant v, PoseRecord& out) {
  const mesh::Result& res = fe.result(v);
  const lumped::Data& cons = same_reading() ? lumped_data[i] : consistent_data[i];
  if (res.status.ok()) pair(lumped_data[i], cons, v, res.platform_modes, pairing);
  VariantResult& r = out.at(ModelKind::Fe, v);
  copy_fe(res, pairing, r);
  name_modes(r);
  if (res.status.ok()) {
    const mesh::Mesh& fm = fe.mesh(v);
    r.mode_shapes = fm.mode_shapes();
    r.mass_mode_shapes = fm.system().M() * fm.mode_shapes();
  }
}

void Evaluator::Impl::take_error(const mesh::Data& fe, const mesh::Data& half,
                                 const mesh::Data* quarter, Variant v, double seconds,
                                 PoseRecord& out) const {
  DiscretisationError e = estimate_discretisation_error(
      fe.result(v), half.result(v), quarter ? &quarter->result(v) : nullptr,
      frequency_order(settings.fe), settings.mech.link[5].length);
  VariantResult& r = out.at(ModelKind::Fe, v);
  r.frequency_disc_rel = std::move(e.frequency_rel);
  r.deflection_disc_rel = e.deflection_rel;
  r.disc_seconds = seconds;
}

Evaluator::Evaluator(const Settings& settings, Selection selection)
    : impl_(std::make_unique<Impl>(settings, selection)) {}
Evaluator::~Evaluator() = default;
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;

bool Evaluator::batched() const { return impl_->selection.fe_batch && mesh::batched(impl_->fe); }

void Evaluator::Impl::fe_one(int i, bool warm, PoseRecord& out) {
  const mechanism::Data& md = mech[i];
  mesh::Data& data = fe_data.lanes[0];
  mesh::Data& half = fe_half_data.lanes[0];
  mesh::Data& quarter = fe_quarter_data.lanes[0];
  for (const Variant mv : kVariants) {
    if (!selection.has(mv)) continue;
    if (!warm) data.mesh(mv).clear_warm_start();
    const double bound = below_hz(i, mv);
    const fem::Status st = mesh::evaluate(fe, data, md, mv, bound);
    take_fe(i, data, mv, out);
    if (!st.ok() || !has_half) continue;
    const auto t = Clock::now();
    if (!warm) half.mesh(mv).clear_warm_start();
    // The statuses are in the results.
    (void)mesh::evaluate(fe_half, half, md, mv, bound);
    if (has_quarter) {
      if (!warm) quarter.mesh(mv).clear_warm_start();
      (void)mesh::evaluate(fe_quarter, quarter, md, mv, bound);
    }
    take_error(data, half, has_quarter ? &quarter : nullptr, mv, seconds_since(t), out);
  }
}

PoseRecord Evaluator::record(double x_mm, double y_mm, bool warm) {
  Impl& m = *impl_;
  PoseRecord out;
  m.batch_count = 0;
  if (m.begin(x_mm, y_mm, 0, out) && m.selection.fe) m.fe_one(0, warm, out);
  return out;
}

void Evaluator::record_batch(const double* x_mm, double y_mm, int count, PoseRecord* out) {
  Impl& m = *impl_;
  count = std::clamp(count, 0, kBatch);
  std::array<int, kBatch> slot{};  // slot[j]: the pose in FE lane j
  int reachable = 0;
  m.fe_lane.fill(-1);
  m.batch_count = count;
  for (int i = 0; i < count; ++i)
    if (m.begin(x_mm[i], y_mm, i, out[i])) slot[reachable++] = i;
  if (!m.selection.fe || reachable == 0) return;
  if (!batched()) {
    m.batch_count = 0;  // lane 0 holds the last pose solved
    for (int j = 0; j < reachable; ++j) m.fe_one(slot[j], false, out[slot[j]]);
    return;
  }
  std::array<const mechanism::Data*, kBatch> poses{};
  std::array<double, kBatch> below{};
  for (const Variant mv : kVariants) {
    if (!m.selection.has(mv)) continue;
    for (int j = 0; j < reachable; ++j) {
      poses[j] = &m.mech[slot[j]];
      below[j] = m.below_hz(slot[j], mv);
    }
    mesh::evaluate_batch(m.fe, m.fe_data, poses.data(), reachable, mv, below.data());
    for (int j = 0; j < reachable; ++j) m.fe_lane[slot[j]] = j;
    // The poses whose FE solved are solved again on the half and quarter meshes.
    std::array<int, kBatch> lane{};
    int solved = 0;
    for (int j = 0; j < reachable; ++j) {
      m.take_fe(slot[j], m.fe_data.lanes[j], mv, out[slot[j]]);
      if (m.fe_data.lanes[j].result(mv).status.ok()) {
        lane[solved] = j;
        poses[solved] = &m.mech[slot[j]];
        below[solved] = m.below_hz(slot[j], mv);
        ++solved;
      }
    }
    if (!m.has_half || solved == 0) continue;
    const auto t = Clock::now();
    mesh::evaluate_batch(m.fe_half, m.fe_half_data, poses.data(), solved, mv, below.data());
    if (m.has_quarter)
      mesh::evaluate_batch(m.fe_quarter, m.fe_quarter_data, poses.data(), solved, mv, below.data());
    const double seconds = seconds_since(t) / solved;
    for (int h = 0; h < solved; ++h)
      m.take_error(m.fe_data.lanes[lane[h]], m.fe_half_data.lanes[h],
                   m.has_quarter ? &m.fe_quarter_data.lanes[h] : nullptr, mv, seconds,
                   out[slot[lane[h]]]);
  }
}

const mesh::Mesh* Evaluator::fe_mesh(Variant v) const {
  const auto& mesh = impl_->fe_data.lanes[0].mesh(v);
  return mesh.built() ? &mesh : nullptr;
}

Evaluator::FeShape Evaluator::fe_shape(Variant v, int slot) const {
  FeShape s;
  const Impl& m = *impl_;
  int lane = 0;
  if (m.batch_count > 0) {
    if (slot < 0 || slot >= m.batch_count) slot = m.batch_count - 1;
    lane = m.fe_lane[static_cast<std::size_t>(slot)];
    if (lane < 0) return s;
  }
  const auto& mesh = m.fe_data.lanes[static_cast<std::size_t>(lane)].mesh(v);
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
