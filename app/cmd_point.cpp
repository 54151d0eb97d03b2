#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "app/commands.hpp"
#include "io/budget_report.hpp"
#include "io/files.hpp"
#include "io/point_report.hpp"
#include "io/vtu.hpp"

namespace stiffmap::app {

int run_point(const io::Config&, const compare::Settings& settings, const PointArgs& args) {
  if (!std::isfinite(args.x_mm) || !std::isfinite(args.y_mm)) {
    std::cerr << "stiffmap point: error: the pose must be two finite numbers in mm\n";
    return kExitBadInput;
  }
  compare::Selection selection;
  bool vtu_existed = false;
  try {
    selection = parse_selection("both", args.variants);
    // Checked (and created) before anything is computed: a bad folder writes nothing.
    vtu_existed = !args.vtu.empty() && std::filesystem::exists(args.vtu);
    if (!args.vtu.empty()) io::make_output_dir(args.vtu, "--vtu");
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap point: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  compare::Evaluator evaluator(settings, selection);
  // As a batch of one: the numbers of this pose's row in a map, to the last bit.
  compare::PoseRecord r;
  evaluator.record_batch(&args.x_mm, args.y_mm, 1, &r);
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
  if (r.reason != mechanism::Reason::Reachable) {
    if (!args.vtu.empty()) {
      std::error_code ec;
      if (!vtu_existed) std::filesystem::remove(args.vtu, ec);  // the empty folder made above
      std::cerr << "stiffmap point: --vtu " << args.vtu
                << ": nothing written, the pose is outside the workspace\n";
    }
    return kExitUnreachable;
  }
  if (!args.vtu.empty()) {
    std::vector<std::string> written;
    try {
      written = io::write_point_vtu(args.vtu, settings, r, evaluator);
    } catch (const std::exception& e) {
      std::cerr << "stiffmap point: error: --vtu " << args.vtu << ": " << e.what() << "\n";
      return kExitFailure;
    }
    // On stderr with --json, so that stdout stays one JSON document.
    std::ostream& note = args.json ? std::cerr : std::cout;
    if (written.empty())
      note << "ParaView files: none written to " << args.vtu << " (no FE variant computed)\n";
    for (const auto& f : written) note << "ParaView collection: " << f << "\n";
  }
  if (!io::fe_certified(r)) {
    std::cerr << "stiffmap point: error: an FE variant failed or is not certified (see "
                 "\"certificate\" / \"error\" above; docs/mesh.md, \"Certificate\"): its "
                 "numbers are not a reference\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace stiffmap::app
