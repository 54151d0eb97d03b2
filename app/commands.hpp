#pragma once
#include <string>
#include <vector>

#include "compare/evaluate.hpp"
#include "io/config.hpp"
#include "jobs/ranks.hpp"
#include "jobs/study.hpp"

namespace CLI {
class Option;
}

namespace stiffmap::app {

// Exit statuses shared by every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitUnreachable = 3;
inline constexpr int kExitInterrupted = 130;

struct PointArgs {
  double x_mm = 0;
  double y_mm = 0;
  bool json = false;
  bool budget = false;
  std::string variants = "passive,no_passive";
  std::string vtu;  // folder for the ParaView files; empty: none
};

// "--model lumped,fe" and "--variant passive,no_passive" (each also "both") as a selection.
// Throws std::invalid_argument naming the option, the value and what is allowed.
compare::Selection parse_selection(const std::string& models, const std::string& variants);
// --checkpoint: seconds between checkpoints, 0.01 to 3600; throws std::invalid_argument.
void check_checkpoint(double seconds);

struct ExportCcxArgs {
  double x_mm = 0;
  double y_mm = 0;
  std::string out;  // FILE.inp
  std::string variant = "passive";
  int modes = 6;
  bool no_unit_loads = false;
};

struct MapArgs {
  std::string region = "-250:250,450:650";  // mm, XMIN:XMAX,YMIN:YMAX
  double step_mm = 5;
  std::string grid;  // NXxNY; overrides step_mm when given
  std::string models = "lumped,fe";
  std::string variants = "passive,no_passive";
  std::string out = "results";
  int threads = 0;  // 0 = all cores
  bool resume = false;
  bool no_figures = false;
  bool no_fe_error = false;
  bool no_fe_batch = false;
  double checkpoint_s = 2;
  jobs::Ranks* ranks = nullptr;  // an MPI run's ranks; null: one process
};

struct BudgetArgs {
  std::string region = "-250:250,450:650";  // mm
  double step_mm = 25;
  std::string grid;   // NXxNY; overrides step_mm when given
  std::string steps;  // rung keys, comma-separated; empty: the default ladder
  std::string out = "results/budget";
  int threads = 0;
  bool resume = false;
  bool no_figures = false;
  double checkpoint_s = 2;
};

struct RenderArgs {
  std::string dir = "results";
  int width = 1600, height = 1200;  // pixels
  std::string colormap = "viridis";
  std::string deflection_range;  // "MIN:MAX" in µm
  std::string frequency_range;   // "MIN:MAX" in Hz
  double error_range = 0;        // ± percent; 0 = from the data
};

struct ConvergeArgs {
  std::string region = "-250:250,450:650";  // mm, XMIN:XMAX,YMIN:YMAX
  std::string grid = "5x5";                 // NXxNY poses over the region
  std::string elements = "1,2,4,8,16,32,64";
  std::string out = "results/converge";
  int threads = 1;  // 1 keeps the timings free of contention
  int repeats = 3;
};

struct StudyArgs {
  // Each --param with the --values/--scale/--range that goes with it, the ties, --samples,
  // --design, --seed.
  jobs::StudyDesignSpec spec;
  bool resume = false;
  std::string error;  // an option out of place, found while pairing them (exit 2)
  std::string region = "-250:250,450:650";
  double step_mm = 10;
  std::string grid;  // NXxNY; overrides step_mm when given
  std::string out = "results/study";
  int threads = 0;               // 0 = all cores
  jobs::Ranks* ranks = nullptr;  // an MPI run's ranks; null: one process
};

// `stiffmap converge`: FE mesh convergence and cost against the lumped model.
int run_converge(const io::Config& config, const compare::Settings& settings,
                 const ConvergeArgs& args);

// Pairs each --param with the --values/--scale/--range given after it (before it, too, when
// there is one --param), in command-line order; returns an error message, empty when fine.
std::string pair_study_params(const std::vector<CLI::Option*>& order,
                              const std::vector<std::string>& params,
                              const std::vector<std::string>& values,
                              const std::vector<std::string>& scales,
                              const std::vector<std::string>& ranges,
                              std::vector<jobs::StudyParamSpec>& out);

// `stiffmap study`: configuration keys swept, the map's error statistics per design point.
int run_study(const io::Config& config, const compare::Settings& settings, const StudyArgs& args);

// `stiffmap render DIR`: redraw the figures of a map folder.
int run_render(const RenderArgs& args);

// `stiffmap budget`: the error budget's ladder over a grid (jobs/budget.hpp).
int run_budget(const io::Config& config, const compare::Settings& settings, const BudgetArgs& args);

// `stiffmap map`: the main job.
int run_map(const io::Config& config, const compare::Settings& settings, const MapArgs& args);

// `stiffmap export-ccx X_MM Y_MM --out FILE.inp`: the pose's FE model as a CalculiX deck.
int run_export_ccx(const io::Config& config, const compare::Settings& settings,
                   const ExportCcxArgs& args);

// `stiffmap point X_MM Y_MM`: the pose, its joints and the results of both models.
int run_point(const io::Config& config, const compare::Settings& settings, const PointArgs& args);

}  // namespace stiffmap::app
