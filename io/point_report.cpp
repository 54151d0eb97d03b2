#include "io/point_report.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "compare/parts.hpp"
#include "mechanism/kinematics.hpp"

namespace stiffmap::io {
using namespace stiffmap::compare;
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

nlohmann::ordered_json certificate_json(const fem::Certificate& c) {
  nlohmann::ordered_json j;
  j["status"] = fem::to_string(c.status);
  j["modes"] = c.expected;
  j["sturm_count"] = c.found;
  j["sturm_shift_rad2_per_s2"] = c.sigma;
  j["static_residual"] = c.static_residual;
  j["static_residual_bound"] = fem::kStaticResidualBound;
  j["mode_residual"] = c.mode_residual;
  j["mode_residual_bound"] = fem::kModeResidualBound;
  j["retries"] = c.retries;
  if (!c.certified()) j["reason"] = c.reason();
  return j;
}

nlohmann::ordered_json variant_json(const VariantResult& r, Variant v, bool lumped) {
  const int n = pose_dofs(v);
  const Eigen::MatrixXd C = compliance_block(r, n);
  nlohmann::ordered_json j;
  j["deflection"] = {{"x_m", r.deflection(0)}, {"y_m", r.deflection(1)}};
  if (n == 3) j["deflection"]["theta_rad"] = r.deflection(2);
  j["compliance"] = matrix_json(C);
  j["stiffness"] = matrix_json(C.inverse());
  j["frequencies_hz"] = r.frequencies_hz;
  if (lumped && v == Variant::Passive) j["k7_Nm_per_rad"] = r.k7;
  if (!lumped) {
    j["matched_to_lumped"] = r.matched_to_lumped;
    j["mac"] = r.mac;
    j["platform_share"] = r.platform_share;
    nlohmann::ordered_json parts = nlohmann::ordered_json::array();
    for (std::size_t m = 0; m < r.frequencies_hz.size(); ++m) {
      const auto shares = part_shares(r, static_cast<int>(m));
      nlohmann::ordered_json p;
      for (int k = 0; k < kPartCount; ++k) p[part_key(k)] = shares[k];
      parts.push_back(p);
    }
    j["parts"] = parts;
    if (r.modes_below >= 0) j["modes_below"] = r.modes_below;
    j["certified"] = r.certified;
    j["certificate"] = certificate_json(r.certificate);
    j["dofs"] = r.dofs;
    j["elements"] = r.elements;
    j["nodes"] = r.nodes;
    // B's motion in each M-normalised mode (x_m, y_m[, theta_rad] per unit modal mass).
    nlohmann::ordered_json modes = nlohmann::ordered_json::array();
    for (Eigen::Index m = 0; m < r.platform_modes.cols(); ++m) {
      nlohmann::ordered_json b = nlohmann::ordered_json::array();
      for (int i = 0; i < n; ++i) b.push_back(r.platform_modes(i, m));
      modes.push_back(b);
    }
    j["modes_at_B"] = modes;
    j["seconds"] = {{"mesh", r.stages.mesh},
                    {"assemble", r.stages.assemble},
                    {"factor", r.stages.factor},
                    {"static", r.stages.statics},
                    {"eigen", r.stages.eigen}};
  }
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

nlohmann::ordered_json point_json(const Settings&, const PoseRecord& p) {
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
    for (Variant v : {Variant::Passive, Variant::NoPassive}) {
      const VariantResult& r = p.at(m, v);
      if (r.computed) {
        j[name(m)][name(v)] = variant_json(r, v, m == ModelKind::Lumped);
      } else if (!r.error.empty()) {
        nlohmann::ordered_json e;
        e["error"] = r.error;
        if (m == ModelKind::Fe) e["certified"] = false;
        j[name(m)][name(v)] = e;
      }
    }
  return j;
}

bool fe_certified(const PoseRecord& p) {
  for (Variant v : kVariants) {
    const VariantResult& r = p.at(ModelKind::Fe, v);
    if ((r.computed && !r.certified) || (!r.computed && !r.error.empty())) return false;
  }
  return true;
}

std::string point_text(const Settings& settings, const PoseRecord& p) {
  std::string s;
  if (p.reason != mechanism::Reason::Reachable) {
    append(s, "The pose x_B = %.3f mm, y_B = %.3f mm is outside the workspace: %s.\n", p.x_mm,
           p.y_mm, std::string(mechanism::to_string(p.reason)).c_str());
    return s;
  }
  append(s, "Pose\n  x_B     %10.3f mm\n  y_B     %10.3f mm\n  theta_B %10.3f deg\n", p.x_mm,
         p.y_mm, 0.0);
  s += "Joints\n";
  append(s, "  q1      %10.4f deg  (%.6f rad)\n", p.joints.q1 * kDeg, p.joints.q1);
  append(s, "  q2      %10.4f deg  (%.6f rad)\n", p.joints.q2 * kDeg, p.joints.q2);
  append(s, "  phi     %10.4f deg  (%.6f rad)\n", p.joints.phi * kDeg, p.joints.phi);
  append(s, "  L_c     %10.3f mm\n", p.joints.cursor_length * 1e3);
  const auto point = [&](const char* n, const mechanism::Vec2& v) {
    append(s, "  %-7s (%9.3f, %9.3f) mm\n", n, v.x() * 1e3, v.y() * 1e3);
  };
  const auto& jt = p.joints.points;
  point("A1", jt.A1);
  point("A2", jt.A2);
  point("B1", jt.B1);
  point("B2", jt.B2);
  point("C7", jt.C7);
  point("C8", jt.C8);
  point("C6", jt.C6);

  const auto& mp = settings.mech;
  append(s, "\nLoad at B: F_x = %g N, F_y = %g N, M_z = %g N m\n", mp.load_fx, mp.load_fy,
         mp.load_mz);
  for (Variant v : {Variant::Passive, Variant::NoPassive}) {
    const VariantResult& a = p.at(ModelKind::Lumped, v);
    const VariantResult& b = p.at(ModelKind::Fe, v);
    if (!a.computed && !b.computed && a.error.empty() && b.error.empty()) continue;
    const int n = pose_dofs(v);
    append(s, "\n%s\n",
           v == Variant::Passive ? "With the passive chain (x_B, y_B, theta_B)"
                                 : "Without the passive chain (x_B, y_B)");
    s += "  " + pad("", 30, false) + pad("lumped", 20, true) + pad("FE", 20, true) +
         pad("lumped vs FE", 16, true) + "\n";
    // scale: the size below which a difference is round-off, not a model difference
    const auto row = [&](const std::string& label, const char* unit, double factor, double va,
                         bool has_a, double vb, bool has_b, double scale) {
      char ta[40] = "-", tb[40] = "-", td[40] = "";
      if (has_a) std::snprintf(ta, sizeof ta, "%.4f %s", va * factor, unit);
      if (has_b) std::snprintf(tb, sizeof tb, "%.4f %s", vb * factor, unit);
      if (has_a && has_b) {
        if (std::abs(vb) > 1e-9 * scale)
          std::snprintf(td, sizeof td, "%+.3g %%", 100 * (va - vb) / std::abs(vb));
        else
          std::snprintf(td, sizeof td, "~0 both");
      }
      s += "  " + pad(label, 30, false) + pad(ta, 20, true) + pad(tb, 20, true) +
           pad(td, 16, true) + "\n";
    };
    const double dscale = std::max(a.deflection.head<2>().norm(), b.deflection.head<2>().norm());
    row("deflection x_B", "µm", 1e6, a.deflection(0), a.computed, b.deflection(0), b.computed,
        dscale);
    row("deflection y_B", "µm", 1e6, a.deflection(1), a.computed, b.deflection(1), b.computed,
        dscale);
    if (n == 3)
      row("rotation theta_B", "µrad", 1e6, a.deflection(2), a.computed, b.deflection(2), b.computed,
          dscale / mp.link[5].length);
    static const char* names[3][3] = {
        {"C_xx", "C_xy", "C_xtheta"}, {"", "C_yy", "C_ytheta"}, {"", "", "C_thetatheta"}};
    static const char* units[3][3] = {
        {"µm/N", "µm/N", "µm/(N m)"}, {"", "µm/N", "µm/(N m)"}, {"", "", "µrad/(N m)"}};
    const double cscale =
        std::max(a.compliance.cwiseAbs().maxCoeff(), b.compliance.cwiseAbs().maxCoeff());
    for (int j = 0; j < n; ++j)
      for (int i = 0; i <= j; ++i)
        row(std::string("compliance ") + names[i][j], units[i][j], 1e6, a.compliance(i, j),
            a.computed, b.compliance(i, j), b.computed, cscale);
    if (v == Variant::Passive && a.computed)
      row("k7 (Eq. 20)", "N m/rad", 1, a.k7, true, 0, false, 1);
    for (std::size_t i = 0; i < a.frequencies_hz.size(); ++i) {
      int jf = -1;
      if (b.computed && i < b.matched_to_lumped.size()) jf = b.matched_to_lumped[i];
      char label[64];
      if (jf >= 0)
        std::snprintf(label, sizeof label, "f%zu  (FE mode %d, MAC %.3f)", i + 1, jf + 1, b.mac[i]);
      else
        std::snprintf(label, sizeof label, "f%zu  (no FE mode paired)", i + 1);
      const bool has_b = jf >= 0 && jf < static_cast<int>(b.frequencies_hz.size());
      row(label, "Hz", 1, a.frequencies_hz[i], a.computed, has_b ? b.frequencies_hz[jf] : 0, has_b,
          1);
    }
    if (b.computed) {
      s += "  FE modes (global: paired with a lumped mode; local: the part holding most kinetic "
           "energy; share at B: modal mass in platform motion):\n";
      for (std::size_t j = 0; j < b.frequencies_hz.size(); ++j) {
        const auto shares = part_shares(b, static_cast<int>(j));
        const int part = dominant_part(shares);
        int lumped = -1;
        for (std::size_t i = 0; i < b.matched_to_lumped.size(); ++i)
          if (b.matched_to_lumped[i] == static_cast<int>(j)) lumped = static_cast<int>(i);
        char kind[80];
        if (lumped >= 0)
          std::snprintf(kind, sizeof kind, "global (most energy in %s, %.2f)", part_name(part),
                        shares[part]);
        else
          std::snprintf(kind, sizeof kind, "%s %s (local; share %.2f)", part_name(part),
                        part == kPlatformPart ? "motion" : "bending", shares[part]);
        char paired[48] = "no lumped counterpart";
        if (lumped >= 0) std::snprintf(paired, sizeof paired, "paired with lumped f%d", lumped + 1);
        append(s, "    FE mode %d: %8.2f Hz, %s, share at B %.2f, %s\n", static_cast<int>(j + 1),
               b.frequencies_hz[j], kind, j < b.platform_share.size() ? b.platform_share[j] : 0.0,
               paired);
      }
      if (b.modes_below > static_cast<int>(b.frequencies_hz.size()))
        append(s,
               "  FE modes capped: %d below the fe.modes = \"auto\" bound, %zu computed "
               "(fe.modes_max)\n",
               b.modes_below, b.frequencies_hz.size());
      const fem::Certificate& c = b.certificate;
      if (b.certified)
        append(s,
               "  FE certified: %d modes, Sturm count %d below %.6g rad²/s², residuals static "
               "%.2g (bound %.0e), modes %.2g (bound %.0e), %d retries\n",
               c.expected, c.found, c.sigma, c.static_residual, fem::kStaticResidualBound,
               c.mode_residual, fem::kModeResidualBound, c.retries);
      else
        append(s, "  FE NOT CERTIFIED (its numbers above are unverified): %s\n",
               c.reason().c_str());
      append(s,
             "  FE mesh: %d elements, %d unknowns\n  FE time, cold (a map reuses the mesh and "
             "is faster): mesh %.1f µs, assemble %.1f µs, factor %.1f µs, static %.1f µs, "
             "eigen %.1f µs, total %.1f µs\n",
             b.elements, b.dofs, b.stages.mesh * 1e6, b.stages.assemble * 1e6,
             b.stages.factor * 1e6, b.stages.statics * 1e6, b.stages.eigen * 1e6, b.seconds * 1e6);
    }
    if (a.computed) append(s, "  lumped time %.2f µs (cold)\n", a.seconds * 1e6);
    for (const auto* r : {&a, &b})
      if (!r->error.empty())
        append(s, "  %s failed: %s\n", r == &a ? "lumped" : "FE", r->error.c_str());
  }
  return s;
}

}  // namespace stiffmap::io
