#include "io/budget_report.hpp"

#include <cmath>
#include <cstdio>

namespace stiffmap::io {
namespace {

using compare::RungResult;
using mechanism::Variant;

nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json variant_json(const RungResult& r, int n, bool fe) {
  nlohmann::ordered_json j;
  if (!r.computed) {
    j["error"] = r.error.empty() ? "not computed" : r.error;
    return j;
  }
  j["deflection"] = {{"x_m", r.deflection(0)}, {"y_m", r.deflection(1)}};
  if (n == 3) j["deflection"]["theta_rad"] = r.deflection(2);
  nlohmann::ordered_json c = nlohmann::ordered_json::array();
  for (int i = 0; i < n; ++i) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (int k = 0; k < n; ++k) row.push_back(r.compliance(i, k));
    c.push_back(row);
  }
  j["compliance"] = c;
  nlohmann::ordered_json f = nlohmann::ordered_json::array();
  for (double v : r.frequencies_hz) f.push_back(number(v));
  j["frequencies_hz"] = f;
  if (fe) j["certified"] = r.certified;
  return j;
}

bool is_fe(compare::Rung r) {
  return r != compare::Rung::LumpedPaper && r != compare::Rung::LumpedConsistent;
}

}  // namespace

nlohmann::ordered_json budget_json(const compare::BudgetRecord& b) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < b.ladder.size(); ++k) {
    nlohmann::ordered_json j;
    j["rung"] = compare::rung_key(b.ladder[k]);
    if (b.reason == mechanism::Reason::Reachable) {
      j["passive"] = variant_json(b.rungs[k][0], 3, is_fe(b.ladder[k]));
      j["no_passive"] = variant_json(b.rungs[k][1], 2, is_fe(b.ladder[k]));
    }
    out.push_back(j);
  }
  return out;
}

std::string budget_text(const compare::BudgetRecord& b) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "Error budget at x_B = %g mm, y_B = %g mm: each rung relaxes one assumption of "
                "the one above (docs/studies.md, \"Error budget\")\n",
                b.x_mm, b.y_mm);
  s += buf;
  if (b.reason != mechanism::Reason::Reachable) return s;
  for (int v = 0; v < 2; ++v) {
    const int n = v == 0 ? 3 : 2;
    s += v == 0 ? "\nWith the passive chain\n" : "\nWithout the passive chain\n";
    std::snprintf(buf, sizeof buf, "  %-18s %12s %12s %12s %10s %10s %10s\n", "rung", "dy (µm)",
                  "C_tt", "f1 (Hz)", "f2 (Hz)", n == 3 ? "f3 (Hz)" : "", "f1 step");
    s += buf;
    double previous = NAN;
    for (std::size_t k = 0; k < b.ladder.size(); ++k) {
      const RungResult& r = b.rungs[k][v];
      if (!r.computed) {
        std::snprintf(buf, sizeof buf, "  %-18s failed: %s\n", compare::rung_key(b.ladder[k]),
                      r.error.c_str());
        s += buf;
        continue;
      }
      auto f = [&](int i) {
        char t[32];
        const double x = i < static_cast<int>(r.frequencies_hz.size()) ? r.frequencies_hz[i] : NAN;
        if (std::isfinite(x))
          std::snprintf(t, sizeof t, "%10.3f", x);
        else
          std::snprintf(t, sizeof t, "%10s", "-");
        return std::string(t);
      };
      char ctt[32] = "           -";
      if (n == 3) std::snprintf(ctt, sizeof ctt, "%12.2f", r.compliance(2, 2) * 1e6);
      const double f1 = r.frequencies_hz.empty() ? NAN : r.frequencies_hz[0];
      char step[32] = "";
      if (std::isfinite(previous) && std::isfinite(f1))
        std::snprintf(step, sizeof step, "%+9.2f%%", 100 * (f1 - previous) / previous);
      previous = f1;
      std::snprintf(buf, sizeof buf, "  %-18s %12.4f %s %s %s %s %10s%s\n",
                    compare::rung_key(b.ladder[k]), r.deflection(1) * 1e6, ctt, f(0).c_str(),
                    f(1).c_str(), n == 3 ? f(2).c_str() : "          ", step,
                    is_fe(b.ladder[k]) && !r.certified ? "  NOT CERTIFIED" : "");
      s += buf;
    }
  }
  s +=
      "\nC_tt in µrad/(N m); frequencies in lumped-mode order (each rung's modes followed from the "
      "rung above by their motion at B; - where none is paired).\n";
  return s;
}

}  // namespace stiffmap::io
