#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "app/commands.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"
#include "jobs/map.hpp"
#include "jobs/runner.hpp"

namespace stiffmap::app {

compare::Selection parse_selection(const std::string& models, const std::string& variants) {
  compare::Selection s;
  s.lumped = s.fe = s.passive = s.no_passive = false;
  auto each = [](const std::string& list, auto f) {
    std::size_t a = 0;
    while (a <= list.size()) {
      const std::size_t b = std::min(list.find(',', a), list.size());
      f(list.substr(a, b - a));
      a = b + 1;
    }
  };
  each(models, [&](const std::string& m) {
    if (m == "lumped")
      s.lumped = true;
    else if (m == "fe")
      s.fe = true;
    else if (m == "both")
      s.lumped = s.fe = true;
    else
      throw std::invalid_argument("--model " + models + ": \"" + m +
                                  "\" is not one of lumped, fe, both");
  });
  each(variants, [&](const std::string& v) {
    if (v == "passive")
      s.passive = true;
    else if (v == "no_passive")
      s.no_passive = true;
    else if (v == "both")
      s.passive = s.no_passive = true;
    else
      throw std::invalid_argument("--variant " + variants + ": \"" + v +
                                  "\" is not one of passive, no_passive, both");
  });
  return s;
}

namespace {

std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void check_checkpoint(double seconds) {
  if (!(seconds >= 0.01 && seconds <= 3600))
    throw std::invalid_argument("--checkpoint " + shown(seconds) +
                                ": seconds between checkpoints, from 0.01 to 3600");
}

int run_map(const io::Config& config, const compare::Settings& settings, const MapArgs& args) {
  jobs::MapOptions o;
  try {
    o.grid = compare::make_grid(args.region, args.step_mm, args.grid);
    o.selection = parse_selection(args.models, args.variants);
    o.selection.fe_error = o.selection.fe && !args.no_fe_error;
    o.selection.fe_batch = !args.no_fe_batch;
    (void)jobs::threads_for(args.threads);
    check_checkpoint(args.checkpoint_s);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap map: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  o.grid_spec = compare::grid_spec(args.region, args.step_mm, args.grid);
  o.threads = args.threads;
  o.out_dir = args.out;
  o.resume = args.resume;
  o.figures = !args.no_figures;
  o.checkpoint_seconds = args.checkpoint_s;
  o.ranks = args.ranks;
  jobs::MapOutcome r;
  try {
    r = jobs::run_map(config, settings, o);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap map: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const io::ReadError& e) {
    std::cerr << "stiffmap map: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (!r.recovered.empty())
    std::cerr << "stiffmap map: --resume: dropped what a crash left unfinished after the last "
                 "checkpoint ("
              << r.recovered << "); those poses were computed again\n";
  if (r.figures_interrupted) {
    std::cerr << "stiffmap map: interrupted while drawing the figures: the map in " << args.out
              << " is complete; draw them with `stiffmap render " << args.out << "`\n";
    return kExitInterrupted;
  }
  if (!r.complete) {
    std::cerr << "stiffmap map: interrupted: " << r.poses_written << " of " << r.poses
              << " poses written to " << args.out << "; continue with `stiffmap map --resume` "
              << "and the same options\n";
    return kExitInterrupted;
  }
  const auto& c = r.summary["counts"];
  std::cout << "stiffmap map: " << r.poses << " poses (" << c["reachable"].get<std::size_t>()
            << " reachable) in " << r.seconds << " s; results in " << args.out << "/\n";
  // FE numbers the solver cannot vouch for are in the files, marked; the run is not "good".
  std::size_t uncertified = 0;
  const nlohmann::json certificate = r.summary.value("fe_certificate", nlohmann::json::object());
  for (const auto& [variant, counts] : certificate.items())
    uncertified +=
        counts.value("not_certified", std::size_t{0}) + counts.value("failed", std::size_t{0});
  if (uncertified > 0) {
    std::cerr << "stiffmap map: " << uncertified
              << " FE results are not certified or failed (fe_*_certified = 0 or an error in "
                 "map.csv's note; counts under fe_certificate in summary.json): those numbers are "
                 "unverified\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace stiffmap::app
