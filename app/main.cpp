#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "io/config.hpp"
#include "jobs/ranks.hpp"

#ifdef STIFFMAP_HAVE_MPI
#include <memory>
#include <sstream>

#include "cluster/mpi_ranks.hpp"
#endif

#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace {

using namespace stiffmap;

// Strict number parsing: a pose must be a finite number, written out in full.
bool parse_finite(const std::string& text, double& out) {
  const char* end = text.data() + text.size();
  auto res = std::from_chars(text.data(), end, out);
  return res.ec == std::errc() && res.ptr == end && std::isfinite(out);
}

// Figures allocate buffers of tens of MB (llvmpipe's 4x multisampled framebuffer is 31 MB at
// 1600x1200 and is zero-filled when created; images, PNG and vertex buffers; map.csv read back)
// and every 4 KB page of them costs a page fault, ~25 % of `stiffmap render` on a VM. Two
// settings of the main malloc arena cut that (docs/rendering.md, "Cost"):
//  - blocks up to 32 MB come from the heap rather than a fresh mmap each (glibc's dynamic mmap
//    threshold otherwise flips between the two as big blocks are freed), and freed memory stays
//    in the heap (trim threshold 512 MB) to be reused without faulting again;
//  - the heap is grown once by 256 MB of address space (untouched, so no memory yet) marked
//    MADV_HUGEPAGE, so that where transparent huge pages are "madvise" (this VM) its
//    pages fault in 2 MB at a time (under "always" the mark changes nothing), as
//    GLIBC_TUNABLES=glibc.malloc.hugetlb=1 would do.
// Both are hints: if any call fails the process runs as it would without them.
void tune_malloc() {
#if defined(__linux__) && defined(__GLIBC__)
  constexpr int kMb = 1 << 20;
  if (mallopt(M_MMAP_THRESHOLD, 32 * kMb) != 1) return;
  mallopt(M_TRIM_THRESHOLD, 512 * kMb);
  const long page = sysconf(_SC_PAGESIZE);
  auto* const before = static_cast<char*>(sbrk(0));
  // A block larger than the heap's free top, so that malloc grows the heap, by the block and the
  // pad.
  mallopt(M_TOP_PAD, 248 * kMb);
  void* grow = std::malloc(8 * kMb);
  mallopt(M_TOP_PAD, 128 * 1024);  // glibc's default
  auto* const after = static_cast<char*>(sbrk(0));
  if (grow != nullptr && before != reinterpret_cast<char*>(-1) && after > before && page > 0) {
    const auto start = (reinterpret_cast<std::uintptr_t>(before) + page - 1) /
                       static_cast<std::uintptr_t>(page) * static_cast<std::uintptr_t>(page);
    const auto end = reinterpret_cast<std::uintptr_t>(after);
    if (end > start) madvise(reinterpret_cast<void*>(start), end - start, MADV_HUGEPAGE);
  }
  std::free(grow);
#endif
}

}  // namespace

// Whether this process was started as one of several ranks (mpirun -n N, srun).
bool several_ranks_launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* n = std::getenv(v); n && std::atoi(n) > 1) return true;
  return false;
}

int run(int argc, char** argv, jobs::Ranks* ranks) {
  CLI::App cli{
      "stiffmap: stiffness and natural frequencies of the 2RSS+PPaP parallel manipulator over "
      "its workspace,\nwith the lumped model of the paper and a beam finite-element reference.\n"
      "Configuration keys carry their units (links.l1.length_mm, material.E_GPa, ...); "
      "`stiffmap config` lists them all."};
  cli.fallthrough();
  cli.require_subcommand(1);

  std::string config_file;
  std::vector<std::string> sets;
  cli.add_option("--config", config_file,
                 "TOML file overriding any built-in default (start one from `stiffmap config`)")
      ->type_name("FILE");
  cli.add_option("--set", sets,
                 "override one key, e.g. --set links.l1.length_mm=350 (repeatable; applied "
                 "after --config)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);

  auto* config_cmd = cli.add_subcommand(
      "config", "print the full effective configuration as TOML (units in the key names)");

  app::PointArgs point;
  std::string x_text, y_text;
  auto* point_cmd = cli.add_subcommand(
      "point", "evaluate one pose (platform horizontal): joints, lumped and FE results");
  point_cmd->add_option("X_MM", x_text, "x of the platform centre B, in mm")->required();
  point_cmd->add_option("Y_MM", y_text, "y of the platform centre B, in mm (away from the base)")
      ->required();
  point_cmd->add_flag("--json", point.json,
                      "print one JSON document (SI units) instead of a table");
  point_cmd->add_flag("--budget", point.budget,
                      "add the error budget: the ladder of models from the paper's lumped model "
                      "to the full FE, one assumption a rung");
  point_cmd
      ->add_option("--variant", point.variants,
                   "variants: passive, no_passive or both (comma-separated)")
      ->capture_default_str();
  point_cmd
      ->add_option("--vtu", point.vtu,
                   "also write ParaView files into this folder: each FE variant at rest, under "
                   "the load and in every mode (.vtu), and a .pvd collection per variant")
      ->type_name("DIR");

  app::ExportCcxArgs ccx;
  std::string ccx_x_text, ccx_y_text;
  auto* ccx_cmd = cli.add_subcommand(
      "export-ccx",
      "write the pose's FE model as a CalculiX input deck (B31 beams, equations, masses, the "
      "load at B, unit loads and a *FREQUENCY step; docs/calculix.md)");
  ccx_cmd->add_option("X_MM", ccx_x_text, "x of the platform centre B, in mm")->required();
  ccx_cmd->add_option("Y_MM", ccx_y_text, "y of the platform centre B, in mm")->required();
  ccx_cmd->add_option("--out", ccx.out, "the deck to write, FILE.inp (written atomically)")
      ->required();
  ccx_cmd->add_option("--variant", ccx.variant, "passive (with the chain) or no_passive")
      ->capture_default_str();
  ccx_cmd->add_option("--modes", ccx.modes, "modes asked of the *FREQUENCY step")
      ->capture_default_str();
  ccx_cmd->add_flag("--no-unit-loads", ccx.no_unit_loads,
                    "only the load's static step (no unit load cases for the compliance)");

  app::MapArgs map;
  auto* map_cmd = cli.add_subcommand(
      "map", "map both models over a grid of the workspace: map.csv, timings.csv, summary.json");
  map_cmd->add_option("--region", map.region, "rectangle mapped, XMIN:XMAX,YMIN:YMAX in mm")
      ->capture_default_str();
  map_cmd->add_option("--step", map.step_mm, "grid step in mm (both ends included)")
      ->capture_default_str();
  map_cmd->add_option("--grid", map.grid, "NXxNY grid points instead of --step, e.g. 21x9");
  map_cmd->add_option("--model", map.models, "models to run: lumped, fe or both")
      ->capture_default_str();
  map_cmd->add_option("--variant", map.variants, "variants: passive, no_passive or both")
      ->capture_default_str();
  map_cmd->add_option("--out", map.out, "output folder (map.csv, summary.json, figures)")
      ->capture_default_str();
  map_cmd->add_option("--threads", map.threads, "worker threads (0 = all cores)")
      ->capture_default_str();
  map_cmd->add_flag("--resume", map.resume,
                    "continue an interrupted or killed map in --out (same options)");
  map_cmd
      ->add_option("--checkpoint", map.checkpoint_s,
                   "seconds between checkpoints (files synced to disk, summary.json "
                   "updated): what a kill or a power loss can cost, at most")
      ->capture_default_str();
  map_cmd->add_flag("--no-fe-error", map.no_fe_error,
                    "skip the FE's discretisation-error estimate (FE solves on the half mesh, "
                    "n/2 elements a link, and the quarter mesh for the observed order)");
  map_cmd->add_flag("--no-fe-batch", map.no_fe_batch,
                    "solve the FE pose by pose, each warm-started from the previous pose of its "
                    "grid line, instead of in batches of 8 poses (one SIMD lane a pose)");
  map_cmd->add_flag("--no-figures", map.no_figures,
                    "write map.csv, timings.csv and summary.json only (timing runs)");
  app::BudgetArgs budget;
  auto* budget_cmd = cli.add_subcommand(
      "budget",
      "the error budget: the ladder of models from the paper's lumped model to the full FE, one "
      "assumption a rung, over a grid: budget.csv, summary.json, budget.png, budget_maps.png");
  budget_cmd->add_option("--region", budget.region, "rectangle, XMIN:XMAX,YMIN:YMAX in mm")
      ->capture_default_str();
  budget_cmd->add_option("--step", budget.step_mm, "grid step in mm")->capture_default_str();
  budget_cmd->add_option("--grid", budget.grid, "NXxNY grid points instead of --step");
  budget_cmd->add_option("--steps", budget.steps,
                         "the rungs in order, comma-separated (default: the key budget.steps, "
                         "lumped_paper,lumped_consistent,guyan,fe,fe_cursor,fe_platform,fe_shear)");
  budget_cmd->add_option("--out", budget.out, "output folder")->capture_default_str();
  budget_cmd->add_option("--threads", budget.threads, "worker threads (0 = all cores)")
      ->capture_default_str();
  budget_cmd->add_flag("--resume", budget.resume,
                       "continue an interrupted or killed budget in --out (same options)");
  budget_cmd
      ->add_option("--checkpoint", budget.checkpoint_s,
                   "seconds between checkpoints (budget.csv synced to disk, summary.json "
                   "updated): what a kill or a power loss can cost, at most")
      ->capture_default_str();
  budget_cmd->add_flag("--no-figures", budget.no_figures, "write budget.csv and summary.json only");
  app::ConvergeArgs converge;
  auto* converge_cmd = cli.add_subcommand(
      "converge",
      "FE mesh convergence and cost against the lumped model: convergence.csv, summary.json, "
      "convergence.png, cost_accuracy.png");
  converge_cmd->add_option("--region", converge.region, "rectangle, XMIN:XMAX,YMIN:YMAX in mm")
      ->capture_default_str();
  converge_cmd->add_option("--grid", converge.grid, "NXxNY poses over the region")
      ->capture_default_str();
  converge_cmd
      ->add_option("--elements", converge.elements,
                   "elements per link, increasing; the last is the reference")
      ->capture_default_str();
  converge_cmd->add_option("--out", converge.out, "output folder")->capture_default_str();
  converge_cmd
      ->add_option("--threads", converge.threads,
                   "poses in parallel (0 = all cores; 1 keeps timings free of contention)")
      ->capture_default_str();
  converge_cmd
      ->add_option(
          "--repeats", converge.repeats,
          "least number of timed FE solves per pose and mesh (and >= 2 ms in all), 1 to 1000")
      ->capture_default_str();
  app::StudyArgs study;
  auto* study_cmd = cli.add_subcommand(
      "study",
      "sweep configuration keys (one, a full factorial, a Latin hypercube or Sobol design), "
      "map both models per design point: study.csv, summary.json, study.png");
  std::vector<std::string> study_params, study_values, study_scales, study_ranges;
  study_cmd
      ->add_option("--param", study_params,
                   "configuration key swept, e.g. material.E_GPa; repeatable, each followed by "
                   "its --values, --scale or --range")
      ->required()
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  study_cmd->add_option("--values", study_values, "values of the key, e.g. 60,69,80")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  study_cmd
      ->add_option("--scale", study_scales,
                   "A:B:N: N log-spaced multipliers of the key's current value, A to B")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  study_cmd
      ->add_option("--range", study_ranges,
                   "A:B: the key sampled between A and B (with --samples, --design)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  auto* samples_opt =
      study_cmd->add_option("--samples", study.spec.samples,
                            "design points of a --range design (Latin hypercube or Sobol)");
  study_cmd->add_option("--design", study.spec.design, "lhs (default) or sobol, with --range");
  auto* seed_opt =
      study_cmd->add_option("--seed", study.spec.seed, "seed of the Latin hypercube (default 1)");
  study_cmd
      ->add_option("--tie", study.spec.ties,
                   "A=B or A=F*B: key A follows F times key B at every design point "
                   "(repeatable), e.g. links.l4.I_mm4=links.l2.I_mm4")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  study_cmd->add_flag("--resume", study.resume,
                      "keep the design points already finished in --out, finish the rest");
  study_cmd->add_option("--region", study.region, "rectangle mapped, XMIN:XMAX,YMIN:YMAX in mm")
      ->capture_default_str();
  study_cmd->add_option("--step", study.step_mm, "grid step in mm (both ends included)")
      ->capture_default_str();
  study_cmd->add_option("--grid", study.grid, "NXxNY grid points instead of --step");
  study_cmd->add_option("--out", study.out, "output folder (one map subfolder per value)")
      ->capture_default_str();
  study_cmd->add_option("--threads", study.threads, "worker threads (0 = all cores)")
      ->capture_default_str();
  app::RenderArgs render;
  auto* render_cmd = cli.add_subcommand(
      "render", "redraw the figures of a map folder from its map.csv and summary.json");
  render_cmd->add_option("DIR", render.dir, "folder written by `stiffmap map`")->required();
  render_cmd->add_option("--width", render.width, "figure width in pixels")->capture_default_str();
  render_cmd->add_option("--height", render.height, "figure height in pixels")
      ->capture_default_str();
  render_cmd
      ->add_option("--colormap", render.colormap,
                   "colour map of magnitudes: viridis or cool-warm (errors always diverge)")
      ->capture_default_str();
  render_cmd->add_option("--deflection-range", render.deflection_range,
                         "colour range of deflection maps, MIN:MAX in µm (per N of load)");
  render_cmd->add_option("--frequency-range", render.frequency_range,
                         "colour range of frequency maps, MIN:MAX in Hz");
  render_cmd->add_option("--error-range", render.error_range,
                         "colour range of error maps, ± this many percent");

  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "stiffmap: error: " << e.what() << " (`stiffmap --help` lists the options)\n";
    return app::kExitBadInput;
  }

  // An option given with an empty value ('') is refused, not taken for one left out.
  for (const CLI::App* sub : cli.get_subcommands())
    for (const CLI::Option* opt : sub->get_options())
      if (opt->count() > 0 && opt->get_type_size_min() > 0)
        for (const std::string& value : opt->results())
          if (value.empty()) {
            std::cerr << "stiffmap " << sub->get_name() << ": error: " << opt->get_name()
                      << " '': an empty value; give one (`stiffmap " << sub->get_name()
                      << " --help`) or leave " << opt->get_name() << " out\n";
            return app::kExitBadInput;
          }

  io::Config config = io::Config::defaults();
  compare::Settings settings;
  try {
    if (cli.count("--config")) config.load_file(config_file);
    for (const auto& s : sets) config.set(s);
    settings = io::settings(config);
  } catch (const io::ConfigError& e) {
    std::cerr << "stiffmap: error: " << e.what() << "\n";
    return app::kExitBadInput;
  }

  try {
    if (config_cmd->parsed()) {
      std::cout << config.to_toml();
      return app::kExitOk;
    }
    if (budget_cmd->parsed()) return app::run_budget(config, settings, budget);
    if (point_cmd->parsed()) {
      if (!parse_finite(x_text, point.x_mm) || !parse_finite(y_text, point.y_mm)) {
        std::cerr << "stiffmap point: error: the pose must be two finite numbers in mm, got X_MM="
                  << x_text << " Y_MM=" << y_text << " (e.g. `stiffmap point 0 550`)\n";
        return app::kExitBadInput;
      }
      return app::run_point(config, settings, point);
    }
    if (ccx_cmd->parsed()) {
      if (!parse_finite(ccx_x_text, ccx.x_mm) || !parse_finite(ccx_y_text, ccx.y_mm)) {
        std::cerr << "stiffmap export-ccx: error: the pose must be two finite numbers in mm, got "
                     "X_MM="
                  << ccx_x_text << " Y_MM=" << ccx_y_text
                  << " (e.g. `stiffmap export-ccx 0 550 --out pose.inp`)\n";
        return app::kExitBadInput;
      }
      return app::run_export_ccx(config, settings, ccx);
    }
    // Of an MPI run's ranks, only rank 0 runs a command that is not split over them.
    if (ranks && !ranks->root() && !map_cmd->parsed() && !study_cmd->parsed()) return app::kExitOk;
    map.ranks = ranks;
    study.ranks = ranks;
    if (map_cmd->parsed()) return app::run_map(config, settings, map);
    if (converge_cmd->parsed()) return app::run_converge(config, settings, converge);
    if (study_cmd->parsed()) {
      study.spec.seed_given = seed_opt->count() > 0;
      study.error = app::pair_study_params(study_cmd->parse_order(), study_params, study_values,
                                           study_scales, study_ranges, study.spec.params);
      if (study.error.empty() && samples_opt->count() > 0 && study.spec.samples < 1)
        study.error = "--samples " + std::to_string(study.spec.samples) +
                      ": expected a whole count of design points from 1 to 100000, e.g. "
                      "--samples 16";
      return app::run_study(config, settings, study);
    }
    if (render_cmd->parsed()) return app::run_render(render);
  } catch (const std::exception& e) {
    std::cerr << "stiffmap: error: " << e.what() << "\n";
    return app::kExitFailure;
  }
  return app::kExitFailure;
}

int main(int argc, char** argv) {
  tune_malloc();
#ifdef STIFFMAP_HAVE_MPI
  std::unique_ptr<cluster::MpiRanks> ranks;
  try {
    ranks = cluster::launch(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "stiffmap: error: " << e.what() << "\n";
    return app::kExitFailure;
  }
  if (!ranks) return run(argc, argv, nullptr);
  // Rank 0 speaks for the run: the others' messages reach it through their reports.
  std::ostringstream messages;
  std::streambuf* const err = ranks->root() ? nullptr : std::cerr.rdbuf(messages.rdbuf());
  std::streambuf* const out = ranks->root() ? nullptr : std::cout.rdbuf(nullptr);
  const int status = run(argc, argv, ranks.get());
  if (err) std::cerr.rdbuf(err);
  if (out) std::cout.rdbuf(out);
  std::string failure = messages.str();
  while (!failure.empty() && failure.back() == '\n') failure.pop_back();
  return ranks->end(status, failure);
#else
  if (several_ranks_launched()) {
    std::cerr << "stiffmap: error: started as one of several MPI ranks, but this build has no MPI "
                 "(install libopenmpi-dev, scripts/install-deps, and build again)\n";
    return app::kExitFailure;
  }
  return run(argc, argv, nullptr);
#endif
}
