#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "jobs/ordered_lines.hpp"
#include "jobs/runner.hpp"

using namespace stiffmap::jobs;

namespace {

RunOptions quiet(int threads) {
  RunOptions o;
  o.threads = threads;
  o.progress = false;
  return o;
}

struct Worker {};

// Lines of `size` bytes computed on `threads` threads, slower the lower their index (so that the
// later ones finish first and wait): the output in grid order, and the most bytes held at once.
std::pair<std::string, std::size_t> run(int threads, std::size_t max_pending, std::size_t max_bytes,
                                        std::size_t size) {
  constexpr std::size_t kLines = 60;
  std::string out;
  OrderedLines<std::string> lines(
      0, max_pending, max_bytes, [](const std::string& l) { return l.size(); },
      [&](std::size_t, std::string& l) { out += l; });
  std::vector<char> done(kLines, 0);
  run_units<Worker>(
      kLines, 1, done, quiet(threads), [] { return Worker{}; },
      [&](Worker&, std::size_t iy, StepContext& step) {
        if (!lines.begin(iy, size, step)) return false;
        std::this_thread::sleep_for(std::chrono::microseconds(iy % 7 == 0 ? 3000 : 200));
        std::string l(size, static_cast<char>('a' + iy % 26));
        step.stepped();
        return lines.put(iy, std::move(l), step);
      });
  return {out, lines.peak_bytes()};
}

}  // namespace

// Whatever the thread count and the limits, the lines come out in grid order, and the lines held
// at once stay within the byte limit plus the next line to write.
TEST(OrderedLines, HeldBytesStayWithinTheLimitAndTheOutputIsInGridOrder) {
  const auto [want, whole_peak] = run(1, 4, 1 << 30, 1000);
  for (const int threads : {2, 8, 32})
    for (const std::size_t max_bytes : {std::size_t{1} << 30, std::size_t{3000}, std::size_t{10}}) {
      SCOPED_TRACE(std::to_string(threads) + " threads, " + std::to_string(max_bytes) + " bytes");
      const auto [got, peak] = run(threads, 2 * threads + 2, max_bytes, 1000);
      EXPECT_EQ(got, want);
      if (max_bytes < (1u << 30)) {
        EXPECT_LE(peak, std::max<std::size_t>(max_bytes, 1000) + 1000);
      }
    }
  EXPECT_LE(whole_peak, 2000u);
}
