#pragma once
// kind = "sample": N points drawn in the unit cube, one coordinate per axis, then mapped onto the
// axes' ranges:
//   method = "random"           independent uniform draws (Mersenne Twister mt19937_64, seeded)
//   method = "latin_hypercube"  per axis a random permutation of the N strata [k/N, (k+1)/N), one
//                               point in each, drawn uniformly inside it
//   method = "sobol"            the Sobol low-discrepancy sequence (Boost.Random's, Joe–Kuo
//                               direction numbers), unscrambled: deterministic, so no seed
//   samples = N, seed = S (random and latin_hypercube; default 0)
//   [grid.axes]  "path" = { uniform = [lo, hi] } | { log_uniform = [lo, hi] } (0 < lo)
//                       | { integer = [lo, hi] } (both ends included) | [v1, v2, …] (one of them)
#include "study/design.hpp"

namespace motopt::study {

DesignPoints expand_sample(const DesignInput& in);

/// The n × d unit-cube points of a method ("random", "latin_hypercube", "sobol"), row-major.
std::vector<std::vector<double>> unit_sample(const std::string& method, int n, int d, unsigned long long seed);

}  // namespace motopt::study
