#include "compare/errors.hpp"

#include <cmath>
#include <limits>

namespace stiffmap::compare {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double relative(double a, double b) {
  if (!std::isfinite(a) || !std::isfinite(b) || b == 0)
    return std::numeric_limits<double>::quiet_NaN();
  return (a - b) / std::abs(b);
}

DeflectionErrors deflection_errors(const PoseRecord& p, Variant v, double L) {
  DeflectionErrors e{kNaN, kNaN, kNaN, kNaN};
  const VariantResult& l = p.at(ModelKind::Lumped, v);
  const VariantResult& f = p.at(ModelKind::Fe, v);
  if (!l.computed || !f.computed) return e;
  Eigen::Vector3d a = l.deflection, b = f.deflection;
  a(2) *= L;
  b(2) *= L;
  if (v == Variant::NoPassive) a(2) = b(2) = 0;
  const double ref = b.norm();
  if (!(ref > 0)) return e;
  e.dx = (a(0) - b(0)) / ref;
  e.dy = (a(1) - b(1)) / ref;
  if (v == Variant::Passive) e.dtheta = (a(2) - b(2)) / ref;
  e.norm = (a - b).norm() / ref;
  return e;
}

double paired_frequency(const VariantResult& fe, int i) {
  if (!fe.computed || i >= static_cast<int>(fe.matched_to_lumped.size())) return kNaN;
  const int j = fe.matched_to_lumped[i];
  return j >= 0 && j < static_cast<int>(fe.frequencies_hz.size()) ? fe.frequencies_hz[j] : kNaN;
}

double frequency_error(const PoseRecord& p, Variant v, int i) {
  const VariantResult& l = p.at(ModelKind::Lumped, v);
  const VariantResult& f = p.at(ModelKind::Fe, v);
  if (!l.computed || !f.computed || i >= static_cast<int>(l.frequencies_hz.size())) return kNaN;
  return relative(l.frequencies_hz[i], paired_frequency(f, i));
}

double lowest_frequency_error(const PoseRecord& p, Variant v) {
  const VariantResult& l = p.at(ModelKind::Lumped, v);
  const VariantResult& f = p.at(ModelKind::Fe, v);
  if (!l.computed || !f.computed || l.frequencies_hz.empty() || f.frequencies_hz.empty())
    return kNaN;
  return relative(l.frequencies_hz[0], f.frequencies_hz[0]);
}

double compliance_difference(const VariantResult& a, const VariantResult& ref, Variant v,
                             double L) {
  if (!a.computed || !ref.computed) return kNaN;
  const int n = pose_dofs(v);
  Eigen::Vector3d d(1, 1, L);
  const Eigen::MatrixXd D = d.head(n).asDiagonal();
  const Eigen::MatrixXd ca = D * a.compliance.topLeftCorner(n, n) * D;
  const Eigen::MatrixXd cr = D * ref.compliance.topLeftCorner(n, n) * D;
  const double den = cr.norm();
  return den > 0 ? (ca - cr).norm() / den : kNaN;
}

}  // namespace stiffmap::compare
