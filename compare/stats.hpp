#pragma once
// The one statistics module. Rule for every statistic here: non-finite values (NaN: the
// quantity does not exist at that pose, e.g. unreachable or unpaired; ±inf) are left out, so a
// statistic is over the poses where the quantity exists, and `count` says how many those are.
#include <cstddef>
#include <vector>

namespace stiffmap::compare {

// Median of the finite values (mean of the two middle ones for an even count); NaN if none.
double median(std::vector<double> values);

// Running count, sum, sum of squares and the largest |value| with where it occurred.
struct Accumulator {
  std::size_t count = 0;
  double sum = 0, sum2 = 0;
  double max_abs = -1, max_signed = 0;  // max_abs < 0 while empty
  std::size_t max_at = 0;               // the caller's index of the first largest |value|

  void add(double v, std::size_t at);
  double mean() const;  // NaN when empty
  double rms() const;   // NaN when empty
};

}  // namespace stiffmap::compare
