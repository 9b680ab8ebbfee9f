#include "numerics/ident/frf.hpp"

#include <cmath>

#include "rt/core/error.hpp"

namespace amb::ident {

CMat estimate_frf(const CMat& U, const CMat& Y) {
  if (U.cols() != Y.cols()) throw ConfigError("/U", "U and Y need one column per experiment");
  Eigen::CompleteOrthogonalDecomposition<CMat> cod(U.transpose());
  if (cod.rank() < U.rows()) throw NumericError("estimate_frf: U is rank deficient (an input was not excited)");
  // G U = Y  <=>  U^T G^T = Y^T
  return cod.solve(Y.transpose()).transpose();
}

FrfError frf_error(const std::vector<CMat>& model, const std::vector<CMat>& measured, const Pairs& pairs,
                   const std::vector<std::vector<double>>& weights) {
  if (model.size() != measured.size()) throw ConfigError("/model", "model and measurement differ in length");
  if (!weights.empty() && weights.size() != model.size()) throw ConfigError("/weights", "one row per frequency");
  FrfError e;
  double s_db = 0, s_deg = 0, sw = 0;
  long n = 0;
  for (size_t k = 0; k < model.size(); ++k)
    for (size_t q = 0; q < pairs.size(); ++q) {
      const auto [i, j] = pairs[q];
      const double w = weights.empty() ? 1.0 : weights[k][q];
      if (!(w > 0)) continue;
      const cdouble r = model[k](i, j) / measured[k](i, j);
      const double db = 20 * std::log10(std::abs(r));
      const double deg = std::arg(r) * 180 / kPi;
      s_db += w * w * db * db;
      s_deg += w * w * deg * deg;
      sw += w * w;
      e.max_db = std::max(e.max_db, std::abs(db));
      e.max_deg = std::max(e.max_deg, std::abs(deg));
      ++n;
    }
  e.points = n;
  if (sw > 0) {
    e.rms_db = std::sqrt(s_db / sw);
    e.rms_deg = std::sqrt(s_deg / sw);
  }
  return e;
}

}  // namespace amb::ident
