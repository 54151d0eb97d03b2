#include "compare/point_report.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "mechanism/kinematics.hpp"

namespace stiffmap::compare {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;

nlohmann::ordered_json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int i = 0; i < m.rows(); ++i) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

// The variant's block of the compliance (n = 3 with the passive chain, 2 without).
Eigen::MatrixXd compliance_block(const VariantResult& r, int n) {
  return r.compliance.topLeftCorner(n, n);
}

nlohmann::ordered_json variant_json(const VariantResult& r, VariantKind v, bool lumped) {
  const int n = pose_dofs(v);
  const Eigen::MatrixXd C = compliance_block(r, n);
  nlohmann::ordered_json j;
  j["deflection"] = {{"x_m", r.deflection(0)}, {"y_m", r.deflection(1)}};
  if (n == 3) j["deflection"]["theta_rad"] = r.deflection(2);
  j["compliance"] = matrix_json(C);
  j["stiffness"] = matrix_json(C.inverse());
  j["frequencies_hz"] = r.frequencies_hz;
  if (lumped && v == VariantKind::Passive) j["k7_Nm_per_rad"] = r.k7;
  return j;
}

// Pads to a width in characters, not bytes (the units carry a µ).
std::string pad(const std::string& t, int width, bool right) {
  int chars = 0;
  for (unsigned char c : t) chars += (c & 0xC0) != 0x80;
  const std::string fill(std::max(0, width - chars), ' ');
  return right ? fill + t : t + fill;
}

void append(std::string& s, const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  s += buf;
}

}  // namespace

PoseResult evaluate_point(const Settings& settings, double x_m, double y_m) {
  Evaluator ev(settings, Selection{});
  return ev.evaluate(x_m * 1e3, y_m * 1e3);
}

nlohmann::ordered_json point_json(const Settings&, const PoseResult& p) {
  nlohmann::ordered_json j;
  j["pose"] = {{"x_m", p.x_mm * 1e-3}, {"y_m", p.y_mm * 1e-3}, {"theta_rad", 0.0}};
  j["reachable"] = p.reason == mechanism::Reason::Reachable;
  if (p.reason != mechanism::Reason::Reachable) {
    j["reason"] = std::string(mechanism::to_string(p.reason));
    return j;
  }
  j["joints"] = {{"q1_rad", p.joints.q1},
                 {"q2_rad", p.joints.q2},
                 {"phi_rad", p.joints.phi},
                 {"cursor_length_m", p.joints.cursor_length}};
  for (ModelKind m : {ModelKind::Lumped, ModelKind::Fe})
    for (VariantKind v : {VariantKind::Passive, VariantKind::NoPassive}) {
      const VariantResult& r = p.at(m, v);
      if (r.computed) j[name(m)][name(v)] = variant_json(r, v, m == ModelKind::Lumped);
    }
  return j;
}

nlohmann::ordered_json point_json(const Settings& settings, double x_m, double y_m) {
  return point_json(settings, evaluate_point(settings, x_m, y_m));
}

std::string point_text(const Settings& settings, const PoseResult& p) {
  std::string s;
  if (p.reason != mechanism::Reason::Reachable) {
    append(s, "The pose x_B = %.3f mm, y_B = %.3f mm is outside the workspace: %s.\n", p.x_mm,
           p.y_mm, std::string(mechanism::to_string(p.reason)).c_str());
    return s;
  }
  const mechanism::Model model(settings.mech);
  mechanism::Data d;
  mechanism::workspace_check(model, d, {p.x_mm * 1e-3, p.y_mm * 1e-3, 0});

  append(s, "Pose\n  x_B     %10.3f mm\n  y_B     %10.3f mm\n  theta_B %10.3f deg\n", p.x_mm,
         p.y_mm, 0.0);
  append(s, "Joints\n");
  append(s, "  q1      %10.4f deg  (%.6f rad)\n", p.joints.q1 * kDeg, p.joints.q1);
  append(s, "  q2      %10.4f deg  (%.6f rad)\n", p.joints.q2 * kDeg, p.joints.q2);
  append(s, "  phi     %10.4f deg  (%.6f rad)\n", p.joints.phi * kDeg, p.joints.phi);
  append(s, "  L_c     %10.3f mm\n", p.joints.cursor_length * 1e3);
  const auto point = [&](const char* n, const mechanism::Vec2& v) {
    append(s, "  %-7s (%9.3f, %9.3f) mm\n", n, v.x() * 1e3, v.y() * 1e3);
  };
  const auto& jt = d.joints;
  point("A1", jt.A1);
  point("A2", jt.A2);
  point("B1", jt.B1);
  point("B2", jt.B2);
  point("C7", jt.C7);
  point("C8", jt.C8);
  point("C6", jt.C6);

  const auto& mp = settings.mech;
  for (ModelKind m : {ModelKind::Lumped, ModelKind::Fe}) {
    const VariantResult& a = p.at(m, VariantKind::Passive);
    const VariantResult& b = p.at(m, VariantKind::NoPassive);
    if (!a.computed && !b.computed) continue;
    append(s, "\n%s model, load at B: F_x = %g N, F_y = %g N, M_z = %g N m\n",
           m == ModelKind::Lumped ? "Lumped" : "FE", mp.load_fx, mp.load_fy, mp.load_mz);
    append(s, "  %-22s %22s %22s\n", "", "with passive chain", "without");
    const auto row = [&](const char* label, const char* unit, double scale, auto get, bool has_a,
                         bool has_b) {
      char va[32] = "-", vb[32] = "-";
      if (has_a) std::snprintf(va, sizeof va, "%.4f %s", get(a) * scale, unit);
      if (has_b) std::snprintf(vb, sizeof vb, "%.4f %s", get(b) * scale, unit);
      s += "  " + pad(label, 22, false) + " " + pad(va, 22, true) + " " + pad(vb, 22, true) + "\n";
    };
    row(
        "deflection x_B", "µm", 1e6, [](const VariantResult& r) { return r.deflection(0); },
        a.computed, b.computed);
    row(
        "deflection y_B", "µm", 1e6, [](const VariantResult& r) { return r.deflection(1); },
        a.computed, b.computed);
    row(
        "rotation theta_B", "µrad", 1e6, [](const VariantResult& r) { return r.deflection(2); },
        a.computed, false);
    if (m == ModelKind::Lumped)
      row(
          "k7", "N m/rad", 1, [](const VariantResult& r) { return r.k7; }, a.computed, false);
    const std::size_t nf = std::max(a.frequencies_hz.size(), b.frequencies_hz.size());
    for (std::size_t i = 0; i < nf; ++i) {
      char label[24];
      std::snprintf(label, sizeof label, "f%zu", i + 1);
      row(
          label, "Hz", 1, [i](const VariantResult& r) { return r.frequencies_hz[i]; },
          a.computed && i < a.frequencies_hz.size(), b.computed && i < b.frequencies_hz.size());
    }
    for (VariantKind v : {VariantKind::Passive, VariantKind::NoPassive}) {
      const VariantResult& r = p.at(m, v);
      if (!r.computed) continue;
      const int n = pose_dofs(v);
      const Eigen::MatrixXd C = compliance_block(r, n);
      const Eigen::MatrixXd K = C.inverse();
      // Row i, column j: displacement i per load j (x, y in m; theta in rad; loads N, N m).
      static const char* cu[3][3] = {{"µm/N", "µm/N", "µm/(N m)"},
                                     {"µm/N", "µm/N", "µm/(N m)"},
                                     {"µrad/N", "µrad/N", "µrad/(N m)"}};
      static const char* ku[3][3] = {
          {"N/m", "N/m", "N/rad"}, {"N/m", "N/m", "N/rad"}, {"N m/m", "N m/m", "N m/rad"}};
      append(s, "  compliance %s (rows x, y%s):\n", name(v), n == 3 ? ", theta" : "");
      for (int i = 0; i < n; ++i) {
        s += "   ";
        for (int j = 0; j < n; ++j) {
          append(s, " %12.5f ", C(i, j) * 1e6);
          s += pad(cu[i][j], 10, false);
        }
        s += "\n";
      }
      append(s, "  stiffness %s:\n", name(v));
      for (int i = 0; i < n; ++i) {
        s += "   ";
        for (int j = 0; j < n; ++j) append(s, " %12.5e %-10s", K(i, j), ku[i][j]);
        s += "\n";
      }
    }
  }
  return s;
}

}  // namespace stiffmap::compare
