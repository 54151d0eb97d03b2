#include "compare/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stiffmap::compare {

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  if (v.size() % 2) return v[h];
  return 0.5 * (*std::max_element(v.begin(), v.begin() + h) + v[h]);
}

void Accumulator::add(double v, std::size_t at) {
  if (!std::isfinite(v)) return;
  ++count;
  sum += v;
  sum2 += v * v;
  if (std::abs(v) > max_abs) {
    max_abs = std::abs(v);
    max_signed = v;
    max_at = at;
  }
}

double Accumulator::mean() const {
  return count ? sum / static_cast<double>(count) : std::numeric_limits<double>::quiet_NaN();
}

double Accumulator::rms() const {
  return count ? std::sqrt(sum2 / static_cast<double>(count))
               : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace stiffmap::compare
