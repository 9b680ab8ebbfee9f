// Samples of a sweep: seeded draws per parameter, full and Latin-hypercube
// grids, and the statistics of a finished sweep (rank correlation, Pareto set).
//
// Why counter-based seeding: a sweep is sharded across threads, processes and
// cluster nodes, and any shard must reproduce the same rows bitwise. A stream
// generator (mt19937) would need its state handed from sample to sample; here
// every random number is a pure function of (study seed, sample index,
// parameter index, draw), hashed by SplitMix64 (Steele et al. 2014, the
// generator java.util.SplittableRandom uses) -- so sample 731 of a study has
// the same parameters whichever worker, task or retry computes it.
//
// Distributions are drawn by inversion (one uniform per value, no rejection):
// the normal by Acklam's rational approximation of the probit refined by one
// Halley step on erfc (relative error ~1e-15), the truncated normal by
// inverting the normal CDF between its bounds. The Latin hypercube permutes
// the N strata of each parameter by a Fisher-Yates shuffle driven by the same
// hash, so every stratum [k/N, (k+1)/N) holds exactly one sample per
// parameter (McKay, Beckman and Conover 1979).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace amb::sweep {

/// SplitMix64 finaliser of x (a bijection on 64-bit words).
std::uint64_t splitmix64(std::uint64_t x);

/// A uniform double in (0, 1), a pure function of its four counters.
double uniform01(std::uint64_t seed, std::uint64_t sample, std::uint64_t parameter, std::uint64_t draw);

/// Standard normal quantile Phi^-1(p), p in (0, 1).
double normal_quantile(double p);
/// Standard normal CDF Phi(z).
double normal_cdf(double z);

enum class DistributionKind { kNormal, kUniform, kTruncatedNormal };

/// A distribution of one parameter. Normal: mean, std. Uniform: [low, high).
/// Truncated normal: mean, std, truncated to [low, high] (a validation's 95 %
/// interval, std = half-width / 1.96 when not given).
struct Distribution {
  DistributionKind kind = DistributionKind::kNormal;
  double mean = 0.0, std = 0.0, low = 0.0, high = 0.0;
};

/// The value of `d` at uniform u in (0, 1) (inversion).
double quantile(const Distribution& d, double u);

/// Latin-hypercube strata: perm[j][i] is the stratum (0..n-1) of sample i in
/// parameter j, each column a permutation of 0..n-1, seeded.
std::vector<std::vector<std::uint32_t>> latin_hypercube_strata(std::uint64_t seed, std::size_t n_samples,
                                                                std::size_t n_parameters);

/// Index of sample i in each dimension of a full grid (the last dimension
/// varies fastest). counts: grid points per dimension.
std::vector<std::size_t> grid_indices(std::size_t i, const std::vector<std::size_t>& counts);

/// Spearman rank correlation of x and y (average ranks for ties; NaN pairs
/// dropped). NaN when fewer than 3 pairs or a side is constant.
double spearman(const std::vector<double>& x, const std::vector<double>& y);

/// Indices of the non-dominated points when every objective is minimised
/// (objectives[k][i]: objective k of point i; a point with a NaN is never in
/// the set). Ascending order.
std::vector<std::size_t> pareto_front(const std::vector<std::vector<double>>& objectives);

}  // namespace amb::sweep
