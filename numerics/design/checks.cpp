// Loop checks; see checks.hpp for conventions.
#include "numerics/design/checks.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "rt/core/error.hpp"
#include "numerics/design/detail.hpp"
#include "numerics/design/interconnect.hpp"

namespace amb::design {
namespace {

void check_pair(const DiscreteStateSpace& P, const DiscreteStateSpace& K) {
  if (P.C.rows() != K.B.cols() || P.B.cols() != K.C.rows()) {
    throw ConfigError("/controller", "controller must map the plant outputs to its inputs");
  }
  if (!(P.ts_s > 0) || std::abs(P.ts_s - K.ts_s) > 1e-12 * P.ts_s) {
    throw ConfigError("/controller/ts_s", "plant and controller sample times differ");
  }
}

/// Frequency data of the loop: evaluates P and K at z = e^{jwT}.
struct LoopFr {
  HessenbergEvaluator P, K;
  double ts;
  LoopFr(const DiscreteStateSpace& p, const DiscreteStateSpace& k)
      : P(p.A, p.B, p.C, p.D), K(k.A, k.B, k.C, k.D), ts(p.ts_s) {}
  std::pair<CMat, CMat> at(double w) const {
    const cdouble z = std::polar(1.0, w * ts);
    return {P.at(z), K.at(z)};
  }
};

/// Plant and controller frequency responses on the grid, computed once and
/// shared by the margin and sensitivity sweeps.
struct GridData {
  Vec w;
  std::vector<std::pair<CMat, CMat>> pk;
};

GridData grid_data(const LoopFr& fr, const Vec& w) {
  GridData g;
  g.w = w;
  g.pk.reserve(static_cast<std::size_t>(w.size()));
  for (Eigen::Index k = 0; k < w.size(); ++k) g.pk.push_back(fr.at(w(k)));
  return g;
}

cdouble loop_gain(const CMat& Pz, const CMat& Kz, Eigen::Index i, LoopBreak br) {
  const CMat L = br == LoopBreak::kPlantInput ? CMat(Kz * Pz) : CMat(Pz * Kz);
  const auto m = L.rows();
  CMat E = CMat::Identity(m, m);
  E(i, i) = 0;
  const CMat M = CMat::Identity(m, m) + L * E;
  const CVec x = M.partialPivLu().solve(L.col(i));
  return x(i);
}

CMat sensitivity(const CMat& Pz, const CMat& Kz) {
  const auto ny = Pz.rows();
  return (CMat::Identity(ny, ny) + Pz * Kz).partialPivLu().inverse();
}

Vec grid_for(const DiscreteStateSpace& P, const CheckOptions& o) {
  const double wn = kPi / P.ts_s;
  const double wlo = o.w_min_rad_s > 0 ? o.w_min_rad_s : 1e-5 * wn;
  if (!(wlo < wn)) throw ConfigError("/w_min_rad_s", "must be below the Nyquist frequency");
  if (o.n_grid < 16) throw ConfigError("/n_grid", "must be >= 16");
  return logspace_grid(wlo, wn, o.n_grid);
}

/// Root of f on [a, b] with f(a) f(b) <= 0: Illinois (modified regula
/// falsi), superlinear, bracketing kept; stops at 1e-10 relative width or step.
double bisect(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a), fb = f(b);
  if (fa == 0) return a;
  if (fb == 0) return b;
  int side = 0;
  double c = 0.5 * (a + b), c_prev = a;
  for (int it = 0; it < 100; ++it) {
    c = (fb - fa) != 0 ? (a * fb - b * fa) / (fb - fa) : 0.5 * (a + b);
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    if (std::abs(c - c_prev) <= 1e-10 * c || (b - a) <= 1e-10 * b) break;
    c_prev = c;
    const double fc = f(c);
    if (fc == 0) break;
    if ((fc > 0) == (fb > 0)) {
      b = c;
      fb = fc;
      if (side == -1) fa *= 0.5;
      side = -1;
    } else {
      a = c;
      fa = fc;
      if (side == +1) fb *= 0.5;
      side = +1;
    }
  }
  return c;
}

/// Golden-section maximisation of f on [a, b].
std::pair<double, double> golden_max(const std::function<double(double)>& f, double a, double b) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  for (int it = 0; it < 200 && (b - a) > 1e-7 * b; ++it) {
    if (fc > fd) {
      b = d; d = c; fd = fc; c = b - g * (b - a); fc = f(c);
    } else {
      a = c; c = d; fc = fd; d = a + g * (b - a); fd = f(d);
    }
  }
  const double x = 0.5 * (a + b);
  return {x, f(x)};
}

double wrap_deg(double d) {
  while (d > 180.0) d -= 360.0;
  while (d <= -180.0) d += 360.0;
  return d;
}

}  // namespace

char iso14839_zone(double peak) {
  if (peak < 3.0) return 'A';
  if (peak < 4.0) return 'B';
  if (peak < 5.0) return 'C';
  return 'D';
}

StabilityReport closed_loop_stability(const DiscreteStateSpace& plant,
                                      const DiscreteStateSpace& controller) {
  check_pair(plant, controller);
  const auto cl = feedback(plant, controller, -1);
  StabilityReport r;
  r.poles = detail::eigenvalues(cl.A);
  r.max_modulus = r.poles.size() ? r.poles.cwiseAbs().maxCoeff() : 0.0;
  r.stable = r.max_modulus < 1.0;
  std::vector<cdouble> bad;
  for (Eigen::Index i = 0; i < r.poles.size(); ++i) {
    if (std::abs(r.poles(i)) >= 1.0) bad.push_back(r.poles(i));
  }
  r.unstable_poles = CVec(static_cast<Eigen::Index>(bad.size()));
  for (std::size_t i = 0; i < bad.size(); ++i) r.unstable_poles(static_cast<Eigen::Index>(i)) = bad[i];
  return r;
}

namespace {

std::vector<LoopMargin> margins_impl(const DiscreteStateSpace& plant, const LoopFr& fr,
                                     const GridData& gd, const CheckOptions& opts) {
  const Vec& w = gd.w;
  const auto& data = gd.pk;
  const auto nl = opts.loop_break == LoopBreak::kPlantInput ? plant.B.cols() : plant.C.rows();
  std::vector<LoopMargin> out;
  for (Eigen::Index i = 0; i < nl; ++i) {
    LoopMargin m;
    m.loop = i;
    auto l_of = [&](double ww) {
      const auto pk = fr.at(ww);
      return loop_gain(pk.first, pk.second, i, opts.loop_break);
    };
    std::vector<cdouble> l(static_cast<std::size_t>(w.size()));
    for (Eigen::Index k = 0; k < w.size(); ++k) {
      l[static_cast<std::size_t>(k)] =
          loop_gain(data[static_cast<std::size_t>(k)].first, data[static_cast<std::size_t>(k)].second,
                    i, opts.loop_break);
    }
    auto consider_gm = [&](double ww, cdouble lv) {
      if (lv.real() >= 0) return;
      const double g = -1.0 / lv.real();
      if (g > 1.0 && g < m.gain_margin) {
        m.gain_margin = g;
        m.gain_margin_freq_rad_s = ww;
      }
      if (g < 1.0 && g > m.gain_margin_lower) {
        m.gain_margin_lower = g;
        m.gain_margin_lower_freq_rad_s = ww;
      }
    };
    auto consider_pm = [&](double ww, cdouble lv) {
      const double pm = wrap_deg(180.0 + std::arg(lv) * 180.0 / kPi);
      if (std::abs(pm) < std::abs(m.phase_margin_deg)) {
        m.phase_margin_deg = pm;
        m.phase_margin_freq_rad_s = ww;
        m.delay_margin_s = pm > 0 ? (pm * kPi / 180.0) / ww : 0.0;
      }
    };
    for (Eigen::Index k = 0; k + 1 < w.size(); ++k) {
      const cdouble a = l[static_cast<std::size_t>(k)], b = l[static_cast<std::size_t>(k + 1)];
      // phase crossover: Im changes sign while Re < 0
      if ((a.imag() <= 0) != (b.imag() <= 0) && (a.real() < 0 || b.real() < 0)) {
        const double wc = bisect([&](double ww) { return l_of(ww).imag(); }, w(k), w(k + 1));
        consider_gm(wc, l_of(wc));
      }
      // gain crossover
      if ((std::abs(a) <= 1) != (std::abs(b) <= 1)) {
        const double wc = bisect([&](double ww) { return std::abs(l_of(ww)) - 1.0; }, w(k), w(k + 1));
        consider_pm(wc, l_of(wc));
      }
    }
    // At Nyquist l is real (real-coefficient system at z = -1).
    const cdouble ln = l.back();
    if (std::abs(ln.imag()) <= 1e-9 * std::max(std::abs(ln), 1e-300)) consider_gm(w(w.size() - 1), ln);
    out.push_back(m);
  }
  return out;
}

std::vector<SensitivityPeak> sensitivity_impl(const DiscreteStateSpace& plant, const LoopFr& fr,
                                              const GridData& gd) {
  const Vec& w = gd.w;
  const auto ny = plant.C.rows();
  Mat mag(w.size(), ny);
  for (Eigen::Index k = 0; k < w.size(); ++k) {
    const auto& pk = gd.pk[static_cast<std::size_t>(k)];
    const CMat S = sensitivity(pk.first, pk.second);
    for (Eigen::Index i = 0; i < ny; ++i) mag(k, i) = std::abs(S(i, i));
  }
  std::vector<SensitivityPeak> out;
  for (Eigen::Index i = 0; i < ny; ++i) {
    auto f = [&](double ww) {
      const auto pk = fr.at(ww);
      return std::abs(sensitivity(pk.first, pk.second)(i, i));
    };
    // local maxima on the grid, largest first; refine the top few
    std::vector<Eigen::Index> loc;
    for (Eigen::Index k = 0; k < w.size(); ++k) {
      const bool left = k == 0 || mag(k, i) >= mag(k - 1, i);
      const bool right = k + 1 == w.size() || mag(k, i) >= mag(k + 1, i);
      if (left && right) loc.push_back(k);
    }
    std::sort(loc.begin(), loc.end(), [&](Eigen::Index a, Eigen::Index b) { return mag(a, i) > mag(b, i); });
    SensitivityPeak pk;
    pk.channel = i;
    for (std::size_t q = 0; q < std::min<std::size_t>(loc.size(), 3); ++q) {
      const auto k = loc[q];
      double best_w = w(k), best = mag(k, i);
      if (k > 0 && k + 1 < w.size()) {
        const auto r = golden_max(f, w(k - 1), w(k + 1));
        if (r.second > best) { best = r.second; best_w = r.first; }
      } else if (k + 1 == w.size()) {
        const auto r = golden_max(f, w(k - 1), w(k));
        if (r.second > best) { best = r.second; best_w = r.first; }
      }
      if (best > pk.peak) { pk.peak = best; pk.freq_rad_s = best_w; }
    }
    pk.zone = iso14839_zone(pk.peak);
    out.push_back(pk);
  }
  return out;
}

}  // namespace

std::vector<LoopMargin> loop_margins(const DiscreteStateSpace& plant,
                                     const DiscreteStateSpace& controller,
                                     const CheckOptions& opts) {
  check_pair(plant, controller);
  const LoopFr fr(plant, controller);
  return margins_impl(plant, fr, grid_data(fr, grid_for(plant, opts)), opts);
}

std::vector<SensitivityPeak> sensitivity_peaks(const DiscreteStateSpace& plant,
                                               const DiscreteStateSpace& controller,
                                               const CheckOptions& opts) {
  check_pair(plant, controller);
  const LoopFr fr(plant, controller);
  return sensitivity_impl(plant, fr, grid_data(fr, grid_for(plant, opts)));
}

LoopCheck check_loop(const DiscreteStateSpace& plant, const DiscreteStateSpace& controller,
                     const CheckOptions& opts) {
  LoopCheck c;
  c.stability = closed_loop_stability(plant, controller);
  const LoopFr fr(plant, controller);
  const auto gd = grid_data(fr, grid_for(plant, opts));
  c.margins = margins_impl(plant, fr, gd, opts);
  c.sensitivity = sensitivity_impl(plant, fr, gd);
  return c;
}

}  // namespace amb::design
