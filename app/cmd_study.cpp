#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "app/commands.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"
#include "jobs/runner.hpp"
#include "jobs/study.hpp"

namespace stiffmap::app {

std::string pair_study_params(const std::vector<CLI::Option*>& order,
                              const std::vector<std::string>& params,
                              const std::vector<std::string>& values,
                              const std::vector<std::string>& scales,
                              const std::vector<std::string>& ranges,
                              std::vector<jobs::StudyParamSpec>& out) {
  out.clear();
  std::size_t iv = 0, is = 0, ir = 0;
  const bool one = params.size() == 1;
  if (one) out.push_back({params[0], "", "", ""});
  for (const CLI::Option* opt : order) {
    const std::string name = opt->get_name();
    if (name == "--param") {
      if (!one) out.push_back({params[out.size()], "", "", ""});
      continue;
    }
    std::string jobs::StudyParamSpec::*field = nullptr;
    std::string text;
    if (name == "--values" && iv < values.size()) {
      field = &jobs::StudyParamSpec::values;
      text = values[iv++];
    } else if (name == "--scale" && is < scales.size()) {
      field = &jobs::StudyParamSpec::scale;
      text = scales[is++];
    } else if (name == "--range" && ir < ranges.size()) {
      field = &jobs::StudyParamSpec::range;
      text = ranges[ir++];
    } else {
      continue;
    }
    if (out.empty())
      return name + " " + text +
             ": given before any --param; give each --param KEY followed by its values, e.g. "
             "--param material.E_GPa --values 60,70 --param links.l2.I_mm4 --values 1000,2050";
    jobs::StudyParamSpec& p = out.back();
    if (!(p.*field).empty())
      return name + " " + text + ": a second " + name + " for --param " + p.key +
             "; give all of a key's values in one list, e.g. " + name + " " + p.*field + "," + text;
    p.*field = text;
  }
  return {};
}

int run_study(const io::Config& config, const compare::Settings&, const StudyArgs& args) {
  jobs::StudyOptions o;
  try {
    if (!args.error.empty()) throw std::invalid_argument(args.error);
    o.design = jobs::study_design(config, args.spec);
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
  o.resume = args.resume;
  o.ranks = args.ranks;
  jobs::StudyOutcome r;
  try {
    r = jobs::run_study(config, o);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap study: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const io::ReadError& e) {
    std::cerr << "stiffmap study: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  const bool single = o.design.single_key();
  const char* what = single ? "values" : "design points";
  if (!r.complete) {
    std::cerr << "stiffmap study: interrupted: " << r.values_done << " of " << r.values << " "
              << what << " finished and written to " << args.out
              << "/study.csv (summary.json says complete: false; --resume continues)\n";
    return kExitInterrupted;
  }
  std::string keys;
  for (std::size_t k = 0; k < o.design.varied; ++k) keys += (k ? " x " : "") + o.design.keys[k];
  std::printf("stiffmap study: %s, %zu %s over %zu poses in %.1f s\n", keys.c_str(), r.values, what,
              o.grid.size(), r.seconds);
  std::printf("%14s %10s %14s %14s %12s %12s %12s\n", single ? "value" : "point", "reachable",
              "|f1 err| max", "|defl err| max", "local first", "f_loc/f1 min", "FE µs/pose");
  for (const auto& row : r.summary["results"]) {
    auto num = [&](const char* c) {
      return row[c].is_number() ? row[c].get<double>() : std::nan("");
    };
    const std::string label =
        single ? row["value"].get<std::string>() : std::to_string(row["index"].get<int>());
    std::printf("%14s %10.0f %14.3e %14.3e %12.3f %12.3f %12.1f\n", label.c_str(), num("reachable"),
                num("err_passive_f1_max_abs_rel"), num("err_passive_deflection_max_abs_rel"),
                num("fe_passive_local_first_frac"), num("fe_passive_min_local_over_f1_ratio"),
                num("fe_passive_us_median"));
  }
  std::printf(
      "(passive chain; errors lumped against FE; local first: fraction of poses whose "
      "lowest FE mode has no lumped counterpart%s)\nresults in %s/\n",
      single ? "" : "; each point's values are in study.csv", args.out.c_str());
  if (r.fe_uncertified_points > 0) {
    std::cerr << "stiffmap study: " << r.fe_uncertified_points << " of " << r.values << " " << what
              << " have FE results not certified or failed (fe_*_not_certified_poses, "
                 "fe_*_failed_poses in study.csv; fe_certificate in summary.json): those numbers "
                 "are unverified\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace stiffmap::app
