#include "jobs/runner.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <stdexcept>

#include "jobs/progress.hpp"

namespace stiffmap::jobs {
namespace {

constexpr int kMaxThreads = 1024;

class Context final : public StepContext {
 public:
  Context(const std::function<bool()>& stop, Progress& progress, std::atomic<std::size_t>& steps)
      : stop_(stop), progress_(progress), steps_(steps) {}
  bool proceed() override { return !stop_(); }
  void stepped() override {
    progress_.add();
    ++steps_;
  }

 private:
  const std::function<bool()>& stop_;
  Progress& progress_;
  std::atomic<std::size_t>& steps_;
};

}  // namespace

int threads_for(int requested) {
  if (requested < 0 || requested > kMaxThreads)
    throw std::invalid_argument("--threads " + std::to_string(requested) +
                                ": must be between 0 (all cores) and " +
                                std::to_string(kMaxThreads));
  return requested > 0 ? requested : omp_get_num_procs();
}

namespace detail {

RunStats run_units(std::size_t units, std::size_t steps_per_unit, std::vector<char>& done,
                   const RunOptions& o, const std::function<void*()>& make_worker,
                   const std::function<void(void*)>& free_worker,
                   const std::function<bool(void*, std::size_t, StepContext&)>& unit) {
  RunStats stats;
  stats.threads = threads_for(o.threads);
  std::vector<std::size_t> todo;
  for (std::size_t u = 0; u < units; ++u)
    if (!done[u]) todo.push_back(u);
  // More threads than units would only build workers that never run.
  const int team = o.take ? stats.threads
                          : static_cast<int>(std::max<std::size_t>(
                                1, std::min<std::size_t>(todo.size(), stats.threads)));

  Progress progress(todo.size() * steps_per_unit, o.what, o.progress ? stderr : nullptr);
  InterruptGuard guard;
  std::string failure;
  std::atomic<std::size_t> units_done{0}, steps{0};
  std::atomic<bool> stopped{false}, failed{false};
  if (o.progress_elsewhere) o.progress_elsewhere([&](std::size_t n) { progress.add(n); });
  const std::function<bool()> stop_now = [&] {
    if (failed) return true;
    if (o.stop && !stopped && o.stop(steps.load())) stopped = true;
    return stopped || InterruptGuard::requested();
  };

#pragma omp parallel num_threads(team)
  {
    void* worker = nullptr;
    try {
      worker = make_worker();
    } catch (const std::exception& e) {
#pragma omp critical(runner_failure)
      if (failure.empty()) failure = e.what();
      failed = true;
    }
    Context context(stop_now, progress, steps);
    const auto run_one = [&](std::size_t u) {
      try {
        if (unit(worker, u, context)) {
          done[u] = 1;
          ++units_done;
        }
      } catch (const std::exception& e) {
#pragma omp critical(runner_failure)
        if (failure.empty()) failure = e.what();
        failed = true;
      }
    };
    if (o.take) {
      while (worker && !stop_now()) {
        std::optional<std::size_t> u;
#pragma omp critical(runner_take)
        try {
          u = o.take();
        } catch (const std::exception& e) {
#pragma omp critical(runner_failure)
          if (failure.empty()) failure = e.what();
          failed = true;
        }
        if (!u) break;
        run_one(*u);
      }
    } else {
#pragma omp for schedule(dynamic, 1)
      for (std::size_t k = 0; k < todo.size(); ++k)
        if (worker && !stop_now()) run_one(todo[k]);
    }
    if (worker) free_worker(worker);
  }
  if (o.drain) o.drain();
  progress.finish();
  if (!failure.empty()) throw std::runtime_error(failure);
  stats.units_run = units_done.load();
  stats.steps = steps.load();
  stats.interrupted = stopped || InterruptGuard::requested();
  return stats;
}

}  // namespace detail
}  // namespace stiffmap::jobs
