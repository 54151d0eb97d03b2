#pragma once
// `stiffmap converge`: the FE model at several meshes over a small grid of poses: each mesh's
// error against the finest, the lumped model's distance to each mesh, and the cost per pose.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/grid.hpp"
#include "io/config.hpp"

namespace stiffmap::jobs {

// At most this many timed solves per pose and mesh (--repeats): beyond it a run takes hours.
inline constexpr int kMaxRepeats = 1000;

struct ConvergeOptions {
  compare::Grid grid;
  std::string grid_spec;  // as the user gave it, for the summary
  std::vector<int> elements{1,  2,  4, 8,
                            16, 32, 64};  // per link, increasing; the last is the reference
  int threads = 1;  // poses in parallel; 1 keeps the timings free of contention
  std::string out_dir = "results/converge";
  bool progress = true;
  bool figures = true;
  // An FE solve is repeated until both are reached; the median of the repeats is reported.
  int min_repeats = 3;
  double min_seconds = 2e-3;
  // Asked between poses, besides SIGINT/SIGTERM: true stops the run as an interrupt would.
  std::function<bool(std::size_t poses_done)> stop;
};

struct ConvergeOutcome {
  bool complete = false;
  bool interrupted = false;
  std::size_t poses = 0;       // in the grid
  std::size_t poses_done = 0;  // whole poses (every mesh) in convergence.csv
  // FE solves (pose, mesh, variant) not certified or failed at a reachable pose.
  std::size_t fe_uncertified = 0;
  double seconds = 0;
  nlohmann::json summary;
  std::vector<std::string> files;  // written
};

// Throws std::invalid_argument for bad options (elements not increasing, < 1, fewer than 2).
ConvergeOutcome run_converge(const io::Config& config, const compare::Settings& settings,
                             const ConvergeOptions& options);

}  // namespace stiffmap::jobs
