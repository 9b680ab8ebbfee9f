#include "numerics/sweep/sampling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "rt/core/error.hpp"

namespace amb::sweep {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

double uniform01(std::uint64_t seed, std::uint64_t sample, std::uint64_t parameter, std::uint64_t draw) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ sample);
  h = splitmix64(h ^ (parameter << 32 | (draw & 0xffffffffull)));
  // 53 random bits, offset by half an ulp: never 0, never 1.
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

namespace {

// Acklam's rational approximation of the probit (relative error 1.15e-9).
double acklam(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double lo = 0.02425;
  auto tail = [&](double q) {
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  };
  if (p < lo) return tail(std::sqrt(-2 * std::log(p)));
  if (p > 1 - lo) return -tail(std::sqrt(-2 * std::log(1 - p)));
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

}  // namespace

double normal_quantile(double p) {
  if (!(p > 0 && p < 1)) throw NumericError("normal_quantile: p must be in (0, 1)");
  const double x = acklam(p);
  // One Halley step on Phi(x) - p.
  const double e = normal_cdf(x) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

double quantile(const Distribution& d, double u) {
  switch (d.kind) {
    case DistributionKind::kUniform:
      return d.low + (d.high - d.low) * u;
    case DistributionKind::kNormal:
      return d.mean + d.std * normal_quantile(u);
    case DistributionKind::kTruncatedNormal: {
      const double pa = normal_cdf((d.low - d.mean) / d.std), pb = normal_cdf((d.high - d.mean) / d.std);
      const double x = d.mean + d.std * normal_quantile(pa + u * (pb - pa));
      return std::clamp(x, d.low, d.high);
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::vector<std::vector<std::uint32_t>> latin_hypercube_strata(std::uint64_t seed, std::size_t n_samples,
                                                                std::size_t n_parameters) {
  std::vector<std::vector<std::uint32_t>> perm(n_parameters, std::vector<std::uint32_t>(n_samples));
  for (std::size_t j = 0; j < n_parameters; ++j) {
    auto& p = perm[j];
    std::iota(p.begin(), p.end(), 0u);
    // Fisher-Yates with the counter hash (sample slot k, parameter j, draw 1).
    for (std::size_t k = n_samples; k > 1; --k) {
      const double u = uniform01(seed ^ 0x4c48535f5045524dull, k, j, 1);
      const auto r = std::min(static_cast<std::size_t>(u * static_cast<double>(k)), k - 1);
      std::swap(p[k - 1], p[r]);
    }
  }
  return perm;
}

std::vector<std::size_t> grid_indices(std::size_t i, const std::vector<std::size_t>& counts) {
  std::vector<std::size_t> idx(counts.size());
  for (std::size_t j = counts.size(); j-- > 0;) {
    idx[j] = i % counts[j];
    i /= counts[j];
  }
  return idx;
}

namespace {

std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double avg = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[order[k]] = avg;
    i = j + 1;
  }
  return r;
}

double pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx == 0 || syy == 0) return std::numeric_limits<double>::quiet_NaN();
  return sxy / std::sqrt(sxx * syy);
}

}  // namespace

double spearman(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> a, b;
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      a.push_back(x[i]);
      b.push_back(y[i]);
    }
  if (a.size() < 3) return std::numeric_limits<double>::quiet_NaN();
  return pearson(ranks(a), ranks(b));
}

std::vector<std::size_t> pareto_front(const std::vector<std::vector<double>>& objectives) {
  const std::size_t n = objectives.empty() ? 0 : objectives.front().size();
  auto finite = [&](std::size_t i) {
    return std::all_of(objectives.begin(), objectives.end(), [&](const auto& o) { return std::isfinite(o[i]); });
  };
  auto dominates = [&](std::size_t a, std::size_t b) {
    bool strictly = false;
    for (const auto& o : objectives) {
      if (o[a] > o[b]) return false;
      strictly |= o[a] < o[b];
    }
    return strictly;
  };
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite(i)) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < n && !dominated; ++j) dominated = j != i && finite(j) && dominates(j, i);
    if (!dominated) front.push_back(i);
  }
  return front;
}

}  // namespace amb::sweep
