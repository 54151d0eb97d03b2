#pragma once
// The grid runner every job runs on: units of work (a grid line of a map, a pose of a
// convergence study) spread over threads by OpenMP with dynamic scheduling, one worker (the
// job's per-thread data: evaluators, meshes, factorizations) a thread, a stop predicate asked
// between steps besides SIGINT/SIGTERM, progress on stderr, and done flags that a resumed run
// starts from. A job writes its per-unit function and its summary, nothing else.
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace stiffmap::jobs {

struct RunOptions {
  int threads = 0;  // 0 = all cores; validated by threads_for()
  bool progress = true;
  std::string what = "stiffmap";  // progress label
  // Asked between steps: true stops the run as an interrupt would. Argument: steps done.
  std::function<bool(std::size_t steps_done)> stop;
  // Units from elsewhere (the ranks of an MPI run) instead of the not-done ones in order: each
  // thread asks for its next unit until there is none.
  std::function<std::optional<std::size_t>()> take;
  // Called before the threads start, with a function that adds steps done elsewhere to the
  // progress (valid until `drain` returns), and after they end, before the progress finishes.
  std::function<void(std::function<void(std::size_t)>)> progress_elsewhere;
  std::function<void()> drain;
};

// What a unit's function may ask while it runs.
class StepContext {
 public:
  virtual ~StepContext() = default;
  // Call before each step: false means stop now (the unit is then not done).
  virtual bool proceed() = 0;
  // Call after each step: progress.
  virtual void stepped() = 0;
};

struct RunStats {
  std::size_t units_run = 0;  // done in this run
  std::size_t steps = 0;      // steps done in this run (whole units or not)
  bool interrupted = false;
  int threads = 1;
};

// The thread count a run uses: 0 = all cores; throws std::invalid_argument for < 0 or more
// than 1024 threads a core (naming --threads and the fix).
int threads_for(int requested);

namespace detail {
RunStats run_units(std::size_t units, std::size_t steps_per_unit, std::vector<char>& done,
                   const RunOptions& options, const std::function<void*()>& make_worker,
                   const std::function<void(void*)>& free_worker,
                   const std::function<bool(void*, std::size_t, StepContext&)>& unit);
}

// Runs unit(worker, u, context) for every u with !done[u], worker = *make() of its thread;
// sets done[u] when unit returns true. A failure to make a worker, or an exception from a
// unit, is rethrown (as std::runtime_error) after the parallel region.
template <class Worker, class Make, class Unit>
RunStats run_units(std::size_t units, std::size_t steps_per_unit, std::vector<char>& done,
                   const RunOptions& options, Make make, Unit unit) {
  return detail::run_units(
      units, steps_per_unit, done, options, [&]() -> void* { return new Worker(make()); },
      [](void* w) { delete static_cast<Worker*>(w); },
      [&](void* w, std::size_t u, StepContext& c) { return unit(*static_cast<Worker*>(w), u, c); });
}

}  // namespace stiffmap::jobs
