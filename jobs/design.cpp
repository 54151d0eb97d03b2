#include "jobs/design.hpp"

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>

namespace stiffmap::jobs {
namespace {

// Joe & Kuo (2008), new-joe-kuo-6.21201, dimensions 2 onwards: degree s, coefficients a, initial
// direction numbers m_1 .. m_s.
struct Primitive {
  unsigned s, a;
  unsigned m[8];
};
constexpr Primitive kJoeKuo[] = {
    {1, 0, {1}},
    {2, 1, {1, 3}},
    {3, 1, {1, 3, 1}},
    {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},
    {4, 4, {1, 3, 5, 13}},
    {5, 2, {1, 1, 5, 5, 17}},
    {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}},
    {5, 11, {1, 1, 5, 1, 1}},
    {5, 13, {1, 1, 1, 3, 11}},
    {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}},
    {6, 13, {1, 1, 1, 15, 21, 21}},
    {6, 16, {1, 3, 1, 13, 27, 49}},
};
constexpr unsigned kBits = 32;

// The direction numbers V_1 .. V_32 of one dimension, scaled by 2^32.
std::vector<std::uint32_t> directions(std::size_t dim) {
  std::vector<std::uint32_t> v(kBits + 1, 0);
  if (dim == 0) {
    for (unsigned i = 1; i <= kBits; ++i) v[i] = std::uint32_t{1} << (kBits - i);
    return v;
  }
  const Primitive& p = kJoeKuo[dim - 1];
  std::vector<std::uint64_t> m(kBits + 1, 0);
  for (unsigned i = 1; i <= p.s; ++i) m[i] = p.m[i - 1];
  for (unsigned i = p.s + 1; i <= kBits; ++i) {
    m[i] = m[i - p.s] ^ (m[i - p.s] << p.s);
    for (unsigned k = 1; k < p.s; ++k) m[i] ^= ((p.a >> (p.s - 1 - k)) & 1u) * (m[i - k] << k);
  }
  for (unsigned i = 1; i <= kBits; ++i) v[i] = static_cast<std::uint32_t>(m[i] << (kBits - i));
  return v;
}

double unit(std::mt19937_64& rng) {  // [0, 1), 53 random bits
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace

std::vector<std::vector<std::size_t>> factorial_indices(const std::vector<std::size_t>& levels) {
  std::size_t total = levels.empty() ? 0 : 1;
  for (std::size_t l : levels) total *= l;
  std::vector<std::vector<std::size_t>> out;
  out.reserve(total);
  std::vector<std::size_t> idx(levels.size(), 0);
  for (std::size_t k = 0; k < total; ++k) {
    out.push_back(idx);
    for (std::size_t d = levels.size(); d-- > 0;) {
      if (++idx[d] < levels[d]) break;
      idx[d] = 0;
    }
  }
  return out;
}

std::vector<std::vector<double>> latin_hypercube(std::size_t n, std::size_t dims,
                                                 std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<double>> out(n, std::vector<double>(dims, 0.0));
  std::vector<std::size_t> perm(n);
  for (std::size_t d = 0; d < dims; ++d) {
    for (std::size_t k = 0; k < n; ++k) perm[k] = k;
    for (std::size_t k = n; k > 1; --k) {  // Fisher-Yates, unbiased bounded draws
      const std::uint64_t bound = k, limit = UINT64_MAX - UINT64_MAX % bound;
      std::uint64_t r;
      do r = rng();
      while (r >= limit);
      std::swap(perm[k - 1], perm[r % bound]);
    }
    for (std::size_t k = 0; k < n; ++k) {
      double u = (static_cast<double>(perm[k]) + unit(rng)) / static_cast<double>(n);
      // Rounding of the division must not push a point into the next stratum.
      const double hi = static_cast<double>(perm[k] + 1) / static_cast<double>(n);
      if (u >= hi) u = std::nextafter(hi, 0.0);
      out[k][d] = u;
    }
  }
  return out;
}

std::size_t sobol_max_dims() { return 1 + sizeof kJoeKuo / sizeof kJoeKuo[0]; }

std::vector<std::vector<double>> sobol_points(std::size_t n, std::size_t dims) {
  if (dims > sobol_max_dims())
    throw std::invalid_argument("Sobol points in " + std::to_string(dims) +
                                " dimensions: at most " + std::to_string(sobol_max_dims()) +
                                " are tabulated here");
  if (n >= (std::size_t{1} << 32) - 1)
    throw std::invalid_argument("Sobol points: at most 2^32 - 2 points");
  std::vector<std::vector<std::uint32_t>> v;
  for (std::size_t d = 0; d < dims; ++d) v.push_back(directions(d));
  std::vector<std::uint32_t> x(dims, 0);
  std::vector<std::vector<double>> out(n, std::vector<double>(dims, 0.0));
  for (std::size_t i = 1; i <= n; ++i) {
    // Gray code: flip the direction of the lowest zero bit of i - 1.
    unsigned c = 1;
    for (std::size_t j = i - 1; j & 1; j >>= 1) ++c;
    for (std::size_t d = 0; d < dims; ++d) {
      x[d] ^= v[d][c];
      out[i - 1][d] = static_cast<double>(x[d]) * 0x1.0p-32;
    }
  }
  return out;
}

}  // namespace stiffmap::jobs
