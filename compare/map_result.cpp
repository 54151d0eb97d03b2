#include "compare/map_result.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stiffmap::compare {

PoseTiming timing_of(const PoseRecord& p) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const bool reachable = p.reason == mechanism::Reason::Reachable;
  PoseTiming t;
  t.ik_us = p.ik_seconds * 1e6;
  for (int v = 0; v < 2; ++v) {
    const VariantResult& l = p.r[0][v];
    const VariantResult& f = p.r[1][v];
    t.lumped_us[v] = reachable && l.computed ? l.seconds * 1e6 : kNaN;
    const bool ok = reachable && f.computed;
    t.fe_us[v] = ok ? f.seconds * 1e6 : kNaN;
    const double s[5] = {f.stages.mesh, f.stages.assemble, f.stages.factor, f.stages.statics,
                         f.stages.eigen};
    for (int k = 0; k < 5; ++k) t.stage_us[v][k] = ok ? s[k] * 1e6 : kNaN;
    t.disc_us[v] = ok ? f.disc_seconds * 1e6 : kNaN;
  }
  return t;
}

bool MapResult::complete() const {
  return std::all_of(line_done.begin(), line_done.end(), [](char d) { return d != 0; });
}

}  // namespace stiffmap::compare
