#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "app/commands.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"
#include "jobs/budget.hpp"
#include "jobs/runner.hpp"

namespace stiffmap::app {
namespace {

std::vector<compare::Rung> parse_steps(const std::string& text, const compare::Settings& s) {
  if (text.empty()) return compare::ladder_of(s);  // budget.steps
  std::vector<compare::Rung> out;
  std::size_t a = 0;
  while (a <= text.size()) {
    const std::size_t b = std::min(text.find(',', a), text.size());
    const std::string item = text.substr(a, b - a);
    compare::Rung r;
    if (!compare::rung_of(item, r)) {
      std::string keys;
      for (auto k : compare::default_ladder())
        keys += std::string(keys.empty() ? "" : ", ") + compare::rung_key(k);
      throw std::invalid_argument("--steps " + text + ": \"" + item + "\" is not a rung; one of " +
                                  keys);
    }
    out.push_back(r);
    a = b + 1;
  }
  return out;
}

}  // namespace

int run_budget(const io::Config& config, const compare::Settings& settings,
               const BudgetArgs& args) {
  jobs::BudgetOptions o;
  try {
    o.grid = compare::make_grid(args.region, args.step_mm, args.grid);
    o.ladder = parse_steps(args.steps, settings);
    (void)jobs::threads_for(args.threads);
    if (o.ladder.size() < 2)
      throw std::invalid_argument("--steps " + args.steps + ": give two rungs at least");
    check_checkpoint(args.checkpoint_s);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap budget: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  o.grid_spec = compare::grid_spec(args.region, args.step_mm, args.grid);
  o.threads = args.threads;
  o.out_dir = args.out;
  o.resume = args.resume;
  o.figures = !args.no_figures;
  o.checkpoint_seconds = args.checkpoint_s;
  jobs::BudgetOutcome r;
  try {
    r = jobs::run_budget(config, settings, o);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap budget: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const io::ReadError& e) {
    std::cerr << "stiffmap budget: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (!r.recovered.empty())
    std::cerr << "stiffmap budget: --resume: dropped what a crash left unfinished after the last "
                 "checkpoint ("
              << r.recovered << "); those poses were computed again\n";
  if (!r.complete) {
    std::cerr << "stiffmap budget: interrupted: " << r.poses_written << " of " << r.poses
              << " poses written to " << args.out
              << "; continue with `stiffmap budget --resume` and the same options\n";
    return kExitInterrupted;
  }
  std::printf("stiffmap budget: %zu poses in %.1f s; results in %s/\n", r.poses, r.seconds,
              args.out.c_str());
  std::printf("share of the total change of f1 (first rung to last), by step:\n");
  for (const char* v : {"passive_f1", "no_passive_f1"}) {
    const auto& s = r.summary["share_of_total"][v];
    std::printf("  %-14s", v);
    for (std::size_t k = 1; k < o.ladder.size(); ++k) {
      const auto& x = s[compare::rung_key(o.ladder[k])];
      std::printf(
          " %s %s", compare::rung_key(o.ladder[k]),
          x.is_number()
              ? (std::to_string(static_cast<int>(std::lround(100 * x.get<double>()))) + "%").c_str()
              : "-");
    }
    std::printf("\n");
  }
  const auto& cert = r.summary["fe_certificate"];
  const std::size_t bad =
      cert["not_certified"].get<std::size_t>() + cert["failed"].get<std::size_t>();
  if (bad > 0) {
    std::cerr << "stiffmap budget: " << bad
              << " FE rung results are not certified or failed (*_certified = 0 in budget.csv; "
                 "summary.json fe_certificate): those numbers are unverified\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace stiffmap::app
