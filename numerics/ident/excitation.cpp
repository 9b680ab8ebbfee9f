#include "numerics/ident/excitation.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "rt/core/error.hpp"
#include "rt/core/types.hpp"

namespace amb::ident {

std::vector<double> frequency_grid(double start_hz, double stop_hz, int count, Spacing spacing) {
  if (!(start_hz > 0) || !std::isfinite(start_hz)) throw ConfigError("/start_hz", "must be > 0");
  if (!(stop_hz >= start_hz) || !std::isfinite(stop_hz)) throw ConfigError("/stop_hz", "must be >= start_hz");
  if (count < 1) throw ConfigError("/count", "must be >= 1");
  std::vector<double> f(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const double s = count == 1 ? 0.0 : static_cast<double>(i) / (count - 1);
    f[static_cast<size_t>(i)] = spacing == Spacing::kLog ? start_hz * std::pow(stop_hz / start_hz, s)
                                                         : start_hz + (stop_hz - start_hz) * s;
  }
  return f;
}

Multisine schroeder_multisine(int m, const std::vector<int>& bins) {
  if (m < 4) throw ConfigError("/period_samples", "must be >= 4");
  if (bins.empty()) throw ConfigError("/bins", "at least one tone");
  std::set<int> seen;
  for (size_t i = 0; i < bins.size(); ++i) {
    if (bins[i] < 1 || 2 * bins[i] >= m) throw ConfigError("/bins/" + std::to_string(i), "must be in [1, M/2)");
    if (!seen.insert(bins[i]).second) throw ConfigError("/bins/" + std::to_string(i), "duplicate tone");
  }
  Multisine ms;
  ms.period_samples = m;
  ms.bins = bins;
  const auto k = static_cast<double>(bins.size());
  ms.phases_rad.resize(bins.size());
  for (size_t i = 0; i < bins.size(); ++i) {
    const double n = static_cast<double>(i + 1);
    ms.phases_rad[i] = -kPi * n * (n - 1) / k;
  }
  ms.table.assign(static_cast<size_t>(m), 0.0);
  for (int n = 0; n < m; ++n) {
    double v = 0;
    for (size_t i = 0; i < bins.size(); ++i) {
      // Reduced phase (integer arithmetic) keeps the period exact.
      const long long r = (static_cast<long long>(bins[i]) * n) % m;
      v += std::cos(2 * kPi * static_cast<double>(r) / m + ms.phases_rad[i]);
    }
    ms.table[static_cast<size_t>(n)] = v;
  }
  double peak = 0, ss = 0;
  for (double v : ms.table) {
    peak = std::max(peak, std::abs(v));
    ss += v * v;
  }
  ms.crest_factor = peak / std::sqrt(ss / m);
  for (double& v : ms.table) v /= peak;
  ms.tone_amplitude = 1.0 / peak;
  return ms;
}

}  // namespace amb::ident
