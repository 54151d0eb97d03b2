#include "compare/budget.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "compare/pairing.hpp"
#include "lumped/model.hpp"
#include "mechanism/kinematics.hpp"
#include "mesh/model.hpp"

namespace stiffmap::compare {
namespace {

using mechanism::pose_dofs;
using mechanism::Variant;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kKeys[kRungCount] = {"lumped_paper", "lumped_consistent", "guyan",   "fe",
                                           "fe_cursor",    "fe_platform",       "fe_shear"};

bool same(const mesh::Options& a, const mesh::Options& b) {
  return a.cursor == b.cursor && a.platform == b.platform && a.element == b.element;
}

// One rung's own modes before they are put in lumped-mode order.
struct Raw {
  std::vector<double> hz;
  Eigen::MatrixXd platform;  // 3 x k
};

template <class R>
void from_lumped(const R& r, RungResult& out, Raw& raw) {
  constexpr int n = R::dof;
  out.computed = true;
  out.deflection.setZero();
  out.deflection.template head<n>() = r.deflection;
  out.compliance.setZero();
  out.compliance.template topLeftCorner<n, n>() = r.compliance;
  raw.hz.assign(r.frequencies_hz.data(), r.frequencies_hz.data() + n);
  raw.platform = Eigen::MatrixXd::Zero(3, n);
  raw.platform.topRows(n) = r.modes;
  out.mass.setZero();
  out.mass.template topLeftCorner<n, n>() = r.Mx;
}

}  // namespace

const char* rung_key(Rung r) { return kKeys[static_cast<int>(r)]; }

bool rung_of(const std::string& key, Rung& out) {
  for (int k = 0; k < kRungCount; ++k)
    if (key == kKeys[k]) {
      out = static_cast<Rung>(k);
      return true;
    }
  return false;
}

std::vector<Rung> default_ladder() {
  return {Rung::LumpedPaper, Rung::LumpedConsistent, Rung::Guyan,  Rung::Fe,
          Rung::FeCursor,    Rung::FePlatform,       Rung::FeShear};
}

std::vector<Rung> ladder_of(const Settings& s) {
  if (s.budget_steps.empty()) return default_ladder();
  std::vector<Rung> out;
  for (const auto& key : s.budget_steps) {
    Rung r;
    if (!rung_of(key, r))
      throw std::invalid_argument("budget.steps: \"" + key + "\" is not a rung");
    out.push_back(r);
  }
  return out;
}

std::vector<std::string> budget_quantities(Variant v) {
  if (v == Variant::Passive) return {"f1", "f2", "f3", "dy", "ctt"};
  return {"f1", "f2", "dy"};
}

double budget_quantity(const RungResult& r, const std::string& q) {
  if (!r.computed) return kNaN;
  if (q == "dy") return r.deflection(1);
  if (q == "ctt") return r.compliance(2, 2);
  const std::size_t i = static_cast<std::size_t>(q[1] - '1');
  return i < r.frequencies_hz.size() ? r.frequencies_hz[i] : kNaN;
}

double budget_delta(const BudgetRecord& b, std::size_t k, Variant v, const std::string& q) {
  const int vi = static_cast<int>(v);
  if (k == 0 || k >= b.rungs.size()) return kNaN;
  const double a = budget_quantity(b.rungs[k - 1][vi], q), z = budget_quantity(b.rungs[k][vi], q);
  return (z - a) / std::abs(a);
}

struct BudgetEvaluator::Impl {
  Impl(const Settings& s, std::vector<Rung> l)
      : settings(s),
        ladder(std::move(l)),
        paper(s.mech, lumped::Options{lumped::PassiveInertia::Paper}),
        consistent(s.mech, lumped::Options{lumped::PassiveInertia::Consistent}) {
    // The FE assumptions relaxed so far along the ladder, from the rigid, Euler-Bernoulli base.
    mesh::Options o = s.fe;
    o.cursor = o.platform = mesh::MemberModel::Rigid;
    o.element = fem::BeamTheory::EulerBernoulli;
    o.static_mass = true;
    o.modes = std::max(o.modes, 12);  // the platform-rotation mode is the FE's 7th to 10th
    for (Rung r : ladder) {
      if (r == Rung::FeCursor) o.cursor = mesh::MemberModel::Beam;
      if (r == Rung::FePlatform) o.platform = mesh::MemberModel::Beam;
      if (r == Rung::FeShear) o.element = fem::BeamTheory::Timoshenko;
      int index = -1;
      if (r != Rung::LumpedPaper && r != Rung::LumpedConsistent) {
        for (std::size_t k = 0; k < options.size(); ++k)
          if (same(options[k], o)) index = static_cast<int>(k);
        if (index < 0) {
          options.push_back(o);
          models.push_back(std::make_unique<mesh::Model>(s.mech, o));
          data.push_back(std::make_unique<mesh::Data>());
          index = static_cast<int>(options.size()) - 1;
        }
      }
      model_of.push_back(index);
    }
  }

  Settings settings;
  std::vector<Rung> ladder;
  lumped::Model paper, consistent;
  lumped::Data paper_data, consistent_data;
  mechanism::Data md;
  std::vector<mesh::Options> options;
  std::vector<std::unique_ptr<mesh::Model>> models;
  std::vector<std::unique_ptr<mesh::Data>> data;
  std::vector<int> model_of;  // per rung: its FE model, -1 for the lumped rungs
};

BudgetEvaluator::BudgetEvaluator(const Settings& s, std::vector<Rung> ladder)
    : impl_(std::make_unique<Impl>(s, std::move(ladder))) {}
BudgetEvaluator::~BudgetEvaluator() = default;
BudgetEvaluator::BudgetEvaluator(BudgetEvaluator&&) noexcept = default;
BudgetEvaluator& BudgetEvaluator::operator=(BudgetEvaluator&&) noexcept = default;

BudgetRecord BudgetEvaluator::record(double x_mm, double y_mm, bool warm) {
  Impl& m = *impl_;
  BudgetRecord out;
  out.x_mm = x_mm;
  out.y_mm = y_mm;
  out.ladder = m.ladder;
  out.rungs.resize(m.ladder.size());
  out.reason = mechanism::workspace_check(m.paper.mech, m.md, {x_mm * 1e-3, y_mm * 1e-3, 0.0});
  if (out.reason != mechanism::Reason::Reachable) return out;
  std::vector<char> solved(m.models.size() * 2, 0);
  m.paper_data.mech = m.consistent_data.mech = m.md;
  lumped::evaluate(m.paper, m.paper_data);
  lumped::evaluate(m.consistent, m.consistent_data);
  for (int v = 0; v < 2; ++v) {
    const Variant mv = static_cast<Variant>(v);
    const int n = pose_dofs(mv);
    // The platform metric every pairing is measured in: the consistent M_x.
    const Eigen::MatrixXd W = v == 0 ? Eigen::MatrixXd(m.consistent_data.passive.Mx)
                                     : Eigen::MatrixXd(m.consistent_data.no_passive.Mx);
    Eigen::MatrixXd reference;  // 3 x n: the modes followed, in lumped-mode order
    std::vector<double> reference_hz;
    for (std::size_t r = 0; r < m.ladder.size(); ++r) {
      RungResult& res = out.rungs[r][v];
      Raw raw;
      const Rung rung = m.ladder[r];
      if (rung == Rung::LumpedPaper || rung == Rung::LumpedConsistent) {
        const lumped::Data& d = rung == Rung::LumpedPaper ? m.paper_data : m.consistent_data;
        if (v == 0)
          from_lumped(d.passive, res, raw);
        else
          from_lumped(d.no_passive, res, raw);
      } else {
        const int k = m.model_of[r];
        mesh::Data& data = *m.data[static_cast<std::size_t>(k)];
        if (!solved[2 * k + v]) {
          if (!warm) data.mesh(mv).clear_warm_start();
          (void)mesh::evaluate(*m.models[static_cast<std::size_t>(k)], data, m.md, mv);
          solved[2 * k + v] = 1;
        }
        const mesh::Result& fe = data.result(mv);
        if (!fe.status.ok()) {
          res.error =
              fe.status.message.empty() ? fem::to_string(fe.status.code) : fe.status.message;
          continue;
        }
        res.computed = true;
        res.certified = fe.certificate.certified();
        res.deflection = fe.deflection;
        res.compliance = fe.compliance;
        if (rung == Rung::Guyan) {
          const Eigen::MatrixXd K = fe.stiffness.topLeftCorner(n, n);
          const Eigen::MatrixXd MG = K * fe.static_mass.topLeftCorner(n, n) * K;
          res.mass.topLeftCorner(n, n) = MG;
          Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(K, MG);
          raw.platform = Eigen::MatrixXd::Zero(3, n);
          raw.platform.topRows(n) = eig.eigenvectors();
          for (int i = 0; i < n; ++i)
            raw.hz.push_back(std::sqrt(eig.eigenvalues()(i)) / (2 * std::numbers::pi));
        } else {
          raw.hz = fe.frequencies_hz;
          raw.platform = fe.platform_modes;
        }
      }
      res.all_frequencies_hz = raw.hz;
      // Lumped-mode order: each of this rung's modes paired with the rung before's.
      // Score: the MAC on B's motion times the modal mass at B, capped at 1 (a beam platform's
      // own bending moves its midpoint B more than a rigid mode would, share > 1, and must not win
      // for that), mildly preferring the nearer frequency.
      if (reference.size() == 0) {
        reference = raw.platform;
        reference_hz = raw.hz;
      }
      const int k = static_cast<int>(raw.hz.size());
      Eigen::MatrixXd score(n, k);
      for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd a = reference.col(i).head(n);
        const double aa = a.dot(W * a);
        for (int j = 0; j < k; ++j) {
          const Eigen::VectorXd b = raw.platform.col(j).head(n);
          const double ab = a.dot(W * b), bb = b.dot(W * b);
          const double mac = aa > 0 && bb > 0 ? ab * ab / (aa * bb) : 0;
          const double apart = std::abs(std::log(raw.hz[static_cast<std::size_t>(j)] /
                                                 reference_hz[static_cast<std::size_t>(i)]));
          score(i, j) = mac * std::min(1.0, bb) / (1 + 0.25 * apart);
        }
      }
      const std::vector<int> match = pair_modes(score, kMinParticipation);
      res.frequencies_hz.assign(static_cast<std::size_t>(n), kNaN);
      res.platform_modes = Eigen::MatrixXd::Zero(3, n);
      for (int i = 0; i < n; ++i) {
        if (match[static_cast<std::size_t>(i)] < 0) continue;
        const int j = match[static_cast<std::size_t>(i)];
        res.frequencies_hz[static_cast<std::size_t>(i)] = raw.hz[static_cast<std::size_t>(j)];
        res.platform_modes.col(i) = raw.platform.col(j);
        reference.col(i) = raw.platform.col(j);  // followed up the ladder
        reference_hz[static_cast<std::size_t>(i)] = raw.hz[static_cast<std::size_t>(j)];
      }
    }
  }
  return out;
}

}  // namespace stiffmap::compare
