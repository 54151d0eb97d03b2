#pragma once
// `stiffmap map`: every pose of a grid through the selected models and variants, on the grid
// runner, streamed into map.csv and timings.csv in grid order as lines finish, with a durable
// checkpoint every few seconds in summary.json (the manifest), then summary.json's statistics
// and the figures. Resumable after an interrupt, a kill or a power loss.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/map_result.hpp"
#include "io/config.hpp"
#include "jobs/ranks.hpp"

namespace stiffmap::jobs {

struct MapOptions {
  compare::Grid grid;
  std::string grid_spec;  // as the user gave it (region, step or grid), for the summary
  compare::Selection selection;
  int threads = 0;  // 0 = all cores
  std::string out_dir = "results";
  bool resume = false;
  bool progress = true;
  bool figures = true;
  // Keep every record in MapOutcome::map (a study's metrics, tests); a map otherwise streams its
  // rows to disk and holds only its statistics and the figures' fields.
  bool keep_records = false;
  double checkpoint_seconds = 2;  // flush and fsync the files, and update the manifest
  // Asked between poses, besides SIGINT/SIGTERM: true stops the run as an interrupt would.
  std::function<bool(std::size_t poses_done)> stop;
  // An MPI run (mpi/): grid lines handed out to every rank; rank 0 writes every file, the other
  // ranks write nothing. Null: one process.
  Ranks* ranks = nullptr;
};

struct MapOutcome {
  bool complete = false;
  bool interrupted = false;          // a stop or SIGINT/SIGTERM ended the run early
  bool figures_interrupted = false;  // the map is complete, its figures were not all drawn
  std::size_t poses = 0;             // in the grid
  std::size_t poses_written = 0;     // rows in map.csv
  std::size_t poses_computed = 0;    // this run (the rest came from --resume)
  std::string recovered;             // what --resume dropped past the last checkpoint, if anything
  double seconds = 0;
  nlohmann::json summary;
  std::vector<std::string> figures;  // files written
  compare::MapResult map;            // every record, typed, with MapOptions::keep_records
};

// The poses of grid line iy, in order: each FE eigen solve warm-started from the line's previous
// pose when it was reachable, the lowest mode tracked along the line, so that a line's records do
// not depend on the thread that computes it. after(ix) is called once pose ix is recorded (the
// evaluator still holds its FE solve). False when `proceed` said stop (the line is not whole).
bool compute_line(compare::Evaluator& evaluator, const compare::Grid& grid, std::size_t iy,
                  std::vector<compare::PoseRecord>& poses, const std::function<bool()>& proceed,
                  const std::function<void(std::size_t ix)>& after);

// A map in memory, no files: every pose of `grid` through the selected models and variants on
// the grid runner, the same records `run_map` writes to map.csv. `stop` (may be empty) is asked
// between poses; an interrupted run has line_done 0 for the lines it did not finish. Throws
// std::invalid_argument for a bad thread count.
compare::MapResult compute_map(const compare::Settings& settings,
                               const compare::Selection& selection, const compare::Grid& grid,
                               int threads, std::function<bool(std::size_t poses_done)> stop = {});

// Throws std::invalid_argument for a --resume that does not match the folder's results, and
// io::ReadError for damaged files in it.
MapOutcome run_map(const io::Config& config, const compare::Settings& settings,
                   const MapOptions& options);

}  // namespace stiffmap::jobs
