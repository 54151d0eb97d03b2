#pragma once
// Design generators for `stiffmap study` over several keys: full factorial index order, Latin
// hypercube and Sobol points in the unit cube. Pure functions: no configuration, no files.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace stiffmap::jobs {

// Every combination of levels[0] x levels[1] x ... as level indices, the first key slowest and
// the last fastest (nested loops in the order the keys were given).
std::vector<std::vector<std::size_t>> factorial_indices(const std::vector<std::size_t>& levels);

// n points in [0, 1)^dims, one in each of the n strata [k/n, (k+1)/n) of every coordinate: a
// random permutation of the strata per coordinate and a uniform offset inside each. Seeded and
// reproducible on every platform (std::mt19937_64 with its own integer-to-real mapping and
// Fisher-Yates shuffle, no <random> distribution).
std::vector<std::vector<double>> latin_hypercube(std::size_t n, std::size_t dims,
                                                 std::uint64_t seed);

// The most dimensions sobol_points accepts.
std::size_t sobol_max_dims();

// The first n points of the Sobol sequence in dims dimensions, Joe & Kuo's direction numbers
// (new-joe-kuo-6.21201; dimension 1 is van der Corput), Gray-code order, unscrambled, without the
// all-zero point 0: the first points are (0.5, 0.5, ...), (0.75, 0.25, ...), (0.25, 0.75, ...).
// Throws std::invalid_argument for dims > sobol_max_dims() or n >= 2^32.
std::vector<std::vector<double>> sobol_points(std::size_t n, std::size_t dims);

}  // namespace stiffmap::jobs
