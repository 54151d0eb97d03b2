#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <stdexcept>

#include "jobs/runner.hpp"

using namespace stiffmap::jobs;

namespace {

RunOptions quiet(int threads) {
  RunOptions o;
  o.threads = threads;
  o.progress = false;
  return o;
}

struct Counter {
  int id;
};

}  // namespace

TEST(Runner, EveryUnitNotDoneRunsOnceOnSomeWorker) {
  for (int threads : {1, 2, 5}) {
    std::vector<char> done(40, 0);
    for (std::size_t u = 0; u < done.size(); u += 3) done[u] = 1;
    std::vector<std::atomic<int>> runs(done.size());
    std::atomic<int> workers{0};
    const auto stats = run_units<Counter>(
        done.size(), 2, done, quiet(threads), [&] { return Counter{workers++}; },
        [&](Counter&, std::size_t u, StepContext& c) {
          for (int s = 0; s < 2; ++s) {
            if (!c.proceed()) return false;
            c.stepped();
          }
          ++runs[u];
          return true;
        });
    for (std::size_t u = 0; u < done.size(); ++u) {
      EXPECT_EQ(done[u], 1);
      EXPECT_EQ(runs[u].load(), u % 3 == 0 ? 0 : 1) << u;
    }
    EXPECT_EQ(stats.units_run, 26u);
    EXPECT_EQ(stats.steps, 52u);
    EXPECT_LE(workers.load(), threads);
    EXPECT_FALSE(stats.interrupted);
  }
}

TEST(Runner, StopLeavesUnfinishedUnitsNotDone) {
  std::vector<char> done(10, 0);
  RunOptions o = quiet(1);
  o.stop = [](std::size_t steps) { return steps >= 7; };
  const auto stats = run_units<Counter>(
      done.size(), 3, done, o, [] { return Counter{0}; },
      [](Counter&, std::size_t, StepContext& c) {
        for (int s = 0; s < 3; ++s) {
          if (!c.proceed()) return false;
          c.stepped();
        }
        return true;
      });
  EXPECT_TRUE(stats.interrupted);
  EXPECT_EQ(stats.units_run, 2u);  // 7 steps: two whole units and one begun
  EXPECT_EQ(stats.steps, 7u);
  EXPECT_EQ(std::count(done.begin(), done.end(), 1), 2);
}

TEST(Runner, AFailureIsRethrownAndStopsTheOthers) {
  std::vector<char> done(100, 0);
  std::atomic<int> ran{0};
  EXPECT_THROW(run_units<Counter>(
                   done.size(), 1, done, quiet(1), [] { return Counter{0}; },
                   [&](Counter&, std::size_t u, StepContext& c) -> bool {
                     if (!c.proceed()) return false;
                     ++ran;
                     if (u == 3) throw std::runtime_error("unit 3 failed");
                     return true;
                   }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 4) << "no unit starts after a failure";
  std::vector<char> none(4, 0);
  EXPECT_THROW(run_units<Counter>(
                   none.size(), 1, none, quiet(2),
                   []() -> Counter { throw std::runtime_error("no worker"); },
                   [](Counter&, std::size_t, StepContext&) { return true; }),
               std::runtime_error);
}

TEST(Runner, ThreadCountsOutsideTheRangeAreRefused) {
  EXPECT_THROW(threads_for(-1), std::invalid_argument);
  EXPECT_THROW(threads_for(100000), std::invalid_argument);
  EXPECT_GE(threads_for(0), 1);
  EXPECT_EQ(threads_for(3), 3);
  try {
    threads_for(-1);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--threads -1"), std::string::npos);
  }
}
