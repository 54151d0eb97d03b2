#include <cmath>
#include <iostream>
#include <optional>

#include "app/commands.hpp"
#include "io/budget_report.hpp"
#include "io/point_report.hpp"

namespace stiffmap::app {

int run_point(const io::Config&, const compare::Settings& settings, const PointArgs& args) {
  if (!std::isfinite(args.x_mm) || !std::isfinite(args.y_mm)) {
    std::cerr << "stiffmap point: error: the pose must be two finite numbers in mm\n";
    return kExitBadInput;
  }
  compare::Evaluator evaluator(settings, compare::Selection{});
  const compare::PoseRecord r = evaluator.record(args.x_mm, args.y_mm);
  std::optional<compare::BudgetRecord> budget;
  if (args.budget)
    budget = compare::BudgetEvaluator(settings, compare::ladder_of(settings))
                 .record(args.x_mm, args.y_mm);
  if (args.json) {
    auto j = io::point_json(settings, r);
    if (budget) j["budget"] = io::budget_json(*budget);
    std::cout << j.dump(1) << "\n";
  } else {
    std::cout << io::point_text(settings, r);
    if (budget) std::cout << "\n" << io::budget_text(*budget);
  }
  if (r.reason != mechanism::Reason::Reachable) return kExitUnreachable;
  if (!io::fe_certified(r)) {
    std::cerr << "stiffmap point: error: an FE variant failed or is not certified (see "
                 "\"certificate\" / \"error\" above; docs/mesh.md, \"Certificate\"): its "
                 "numbers are not a reference\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace stiffmap::app
