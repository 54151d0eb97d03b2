#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "app/commands.hpp"
#include "io/csv.hpp"
#include "jobs/runner.hpp"
#include "jobs/study.hpp"

namespace stiffmap::app {

int run_study(const io::Config& config, const compare::Settings&, const StudyArgs& args) {
  jobs::StudyOptions o;
  try {
    o.key = args.param;
    o.values = jobs::study_values(config, args.param, args.values, args.scale);
    o.scaled = !args.scale.empty();
    o.grid = compare::make_grid(args.region, args.step_mm, args.grid);
    (void)jobs::threads_for(args.threads);
  } catch (const io::ConfigError& e) {
    std::cerr << "stiffmap study: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap study: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  o.grid_spec = compare::grid_spec(args.region, args.step_mm, args.grid);
  o.threads = args.threads;
  o.out_dir = args.out;
  jobs::StudyOutcome r;
  try {
    r = jobs::run_study(config, o);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap study: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (!r.complete) {
    std::cerr << "stiffmap study: interrupted: " << r.values_done << " of " << r.values
              << " values finished and written to " << args.out
              << "/study.csv (summary.json says complete: false)\n";
    return kExitInterrupted;
  }
  std::printf("stiffmap study: %s, %zu values over %zu poses in %.1f s\n", args.param.c_str(),
              r.values, o.grid.size(), r.seconds);
  std::printf("%14s %10s %14s %14s %12s %12s %12s\n", "value", "reachable", "|f1 err| max",
              "|defl err| max", "local first", "f_loc/f1 min", "FE µs/pose");
  for (const auto& row : r.summary["results"]) {
    auto num = [&](const char* c) {
      return row[c].is_number() ? row[c].get<double>() : std::nan("");
    };
    std::printf("%14s %10.0f %14.3e %14.3e %12.3f %12.3f %12.1f\n",
                row["value"].get<std::string>().c_str(), num("reachable"),
                num("err_passive_f1_max_abs_rel"), num("err_passive_deflection_max_abs_rel"),
                num("fe_passive_local_first_frac"), num("fe_passive_min_local_over_f1_ratio"),
                num("fe_passive_us_median"));
  }
  std::printf(
      "(passive chain; errors lumped against FE; local first: fraction of poses whose "
      "lowest FE mode has no lumped counterpart)\nresults in %s/\n",
      args.out.c_str());
  return kExitOk;
}

}  // namespace stiffmap::app
