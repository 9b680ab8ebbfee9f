#include "numerics/model/coefficient_table.hpp"

#include <algorithm>
#include <cmath>

#include "rt/core/error.hpp"

namespace amb::model {

namespace {

int sign(double v) { return (v > 0) - (v < 0); }

// PCHIP slope at point k (Fritsch-Butland inside, Moler's end rule).
double pchip_slope(const std::vector<double>& x, const std::vector<double>& y, size_t k) {
  const size_t n = x.size();
  auto h = [&](size_t i) { return x[i + 1] - x[i]; };
  auto d = [&](size_t i) { return (y[i + 1] - y[i]) / h(i); };
  if (n == 2) return d(0);
  if (k == 0 || k == n - 1) {
    const size_t i0 = k == 0 ? 0 : n - 2, i1 = k == 0 ? 1 : n - 3;
    const double s = ((2 * h(i0) + h(i1)) * d(i0) - h(i0) * d(i1)) / (h(i0) + h(i1));
    if (sign(s) != sign(d(i0))) return 0.0;
    if (sign(d(i0)) != sign(d(i1)) && std::abs(s) > 3 * std::abs(d(i0))) return 3 * d(i0);
    return s;
  }
  const double d0 = d(k - 1), d1 = d(k);
  if (sign(d0) * sign(d1) <= 0) return 0.0;
  const double w1 = 2 * h(k) + h(k - 1), w2 = h(k) + 2 * h(k - 1);
  return (w1 + w2) / (w1 / d0 + w2 / d1);
}

}  // namespace

double CoefficientTable::at(size_t c, double w) const {
  const auto& x = frequency_rad_s;
  const auto& y = columns[c];
  if (w <= x.front()) return y.front();
  if (w >= x.back()) return y.back();
  const size_t k = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), w) - x.begin()) - 1;
  const double h = x[k + 1] - x[k], t = (w - x[k]) / h;
  if (interpolation == Interpolation::kLinear) return y[k] + t * (y[k + 1] - y[k]);
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * y[k] + (t3 - 2 * t2 + t) * h * pchip_slope(x, y, k) + (3 * t2 - 2 * t3) * y[k + 1] +
         (t3 - t2) * h * pchip_slope(x, y, k + 1);
}

void validate(const CoefficientTable& t, const std::string& field, const std::string& frequency_key,
              const std::vector<std::string>& column_names) {
  const std::string fk = field + "/" + frequency_key + (t.given_in_rpm ? "_rpm" : "_rad_s");
  const auto& w = t.frequency_rad_s;
  if (w.size() < 2) throw ConfigError(fk, "a coefficient table needs at least 2 frequencies, got " + std::to_string(w.size()));
  for (size_t k = 0; k < w.size(); ++k) {
    const std::string f = fk + "/" + std::to_string(k);
    if (!std::isfinite(w[k]) || w[k] < 0) throw ConfigError(f, "frequencies must be finite and >= 0");
    if (k > 0 && !(w[k] > w[k - 1]))
      throw ConfigError(f, "frequencies must be strictly ascending (each above the one before)");
  }
  if (t.columns.size() != column_names.size()) throw ConfigError(field, "coefficient table has the wrong number of columns");
  for (size_t c = 0; c < t.columns.size(); ++c) {
    const std::string f = field + "/" + column_names[c];
    if (t.columns[c].size() != w.size())
      throw ConfigError(f, "has " + std::to_string(t.columns[c].size()) + " values, but the table has " +
                               std::to_string(w.size()) + " frequencies");
    for (size_t k = 0; k < w.size(); ++k)
      if (!std::isfinite(t.columns[c][k])) throw ConfigError(f + "/" + std::to_string(k), "must be a finite number");
  }
}

}  // namespace amb::model
