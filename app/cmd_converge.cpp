#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "app/commands.hpp"
#include "jobs/converge.hpp"
#include "jobs/progress.hpp"
#include "jobs/runner.hpp"
#include "mesh/memory.hpp"
#include "mesh/options.hpp"

namespace stiffmap::app {
namespace {

std::vector<int> parse_elements(const std::string& text) {
  std::vector<int> out;
  std::size_t a = 0;
  while (a <= text.size()) {
    const std::size_t b = std::min(text.find(',', a), text.size());
    const std::string item = text.substr(a, b - a);
    int n = 0;
    const auto res = std::from_chars(item.data(), item.data() + item.size(), n);
    if (item.empty() || res.ec != std::errc() || res.ptr != item.data() + item.size() || n < 1 ||
        n > mesh::kMaxElementsPerMember)
      throw std::invalid_argument(
          "--elements " + text + ": \"" + item + "\" is not a whole number of elements from 1 to " +
          std::to_string(mesh::kMaxElementsPerMember) + " (an FE evaluator takes about " +
          std::to_string(std::lround(mesh::evaluator_bytes(mesh::kMaxElementsPerMember) / 1e6)) +
          " MB there); give an increasing list, e.g. --elements 1,2,4,8,16,32,64");
    out.push_back(n);
    a = b + 1;
  }
  return out;
}

double number_or_nan(const nlohmann::json& j) {
  return j.is_number() ? j.get<double>() : std::nan("");
}

}  // namespace

int run_converge(const io::Config& config, const compare::Settings& settings,
                 const ConvergeArgs& args) {
  jobs::ConvergeOptions o;
  try {
    o.grid = compare::make_grid(args.region, 0, args.grid);
    o.elements = parse_elements(args.elements);
    if (args.repeats < 1 || args.repeats > jobs::kMaxRepeats)
      throw std::invalid_argument("--repeats " + std::to_string(args.repeats) + ": from 1 to " +
                                  std::to_string(jobs::kMaxRepeats) +
                                  " timed solves per pose and mesh");
    (void)jobs::threads_for(args.threads);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap converge: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  o.grid_spec = "--region " + args.region + " --grid " + args.grid;
  o.threads = args.threads;
  o.min_repeats = args.repeats;
  o.out_dir = args.out;
  jobs::ConvergeOutcome r;
  try {
    r = jobs::run_converge(config, settings, o);
  } catch (const std::invalid_argument& e) {
    std::cerr << "stiffmap converge: error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (!r.complete) {
    std::cerr << "stiffmap converge: interrupted: " << r.poses_done << " of " << r.poses
              << " poses written to " << args.out << " (summary.json says complete: false)\n";
    return kExitInterrupted;
  }
  const auto& s = r.summary;
  std::printf(
      "stiffmap converge: %zu poses x %zu meshes in %.1f s; reference %d elements per "
      "link\n",
      r.poses, o.elements.size(), r.seconds, s["reference_elements_per_link"].get<int>());
  std::printf("%10s %8s %14s %14s %14s %12s %12s\n", "el/link", "dofs", "|f1 err| max",
              "|f2 err| max", "lumped f1", "FE µs/pose", "lumped µs");
  for (const auto& m : s["meshes"]) {
    const auto& e = m["errors"];
    const auto& t = m["timing_us"];
    auto err = [&](const char* col) {
      return e.contains(col) && e[col].contains("max_abs") ? e[col]["max_abs"].get<double>()
                                                           : std::nan("");
    };
    const double dofs = m["fe_size"].contains("fe_passive_dofs")
                            ? m["fe_size"]["fe_passive_dofs"]["max"].get<double>()
                            : std::nan("");
    std::printf(
        "%10d %8.0f %14.3e %14.3e %14.3e %12.1f %12.2f\n", m["elements_per_link"].get<int>(), dofs,
        err("fe_passive_f1_rel"), err("fe_passive_f2_rel"), err("lumped_passive_f1_rel"),
        number_or_nan(t["fe_passive_us_median"]), number_or_nan(t["lumped_passive_us_median"]));
  }
  std::printf(
      "(passive chain; relative errors; FE against the finest mesh, lumped against each "
      "mesh)\n");
  const auto& ord = s["observed_order"];
  for (const char* col : {"fe_passive_f1_rel", "fe_no_passive_f1_rel"}) {
    if (!ord.contains(col) || ord[col]["finest_resolved_pair"].is_null()) continue;
    const auto& h = ord[col]["finest_resolved_pair"];
    std::printf("observed order of %s: %.2f (between %g and %g elements per link)\n", col,
                h["order"].get<double>(), h["elements_per_link"][0].get<double>(),
                h["elements_per_link"][1].get<double>());
  }
  std::printf("results in %s/\n", args.out.c_str());
  if (r.fe_uncertified > 0) {
    std::cerr << "stiffmap converge: " << r.fe_uncertified
              << " FE solves are not certified or failed (fe_*_certified = 0 in convergence.csv; "
                 "counts under fe_certificate in summary.json): those numbers, and the errors "
                 "against them, are unverified\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace stiffmap::app
