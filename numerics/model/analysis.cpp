#include "numerics/model/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "rt/core/error.hpp"

namespace amb::model {

const char* to_string(Whirl w) {
  switch (w) {
    case Whirl::kForward: return "forward";
    case Whirl::kBackward: return "backward";
    case Whirl::kMixed: return "mixed";
    case Whirl::kNone: return "none";
  }
  return "none";
}

bool is_resonant(const DampedMode& d) {
  return d.eigenvalue.imag() > 0 && d.zeta < kResonantZetaLimit;
}

namespace {

Whirl classify(const FemModel& m, const CVec& shape) {
  double num = 0, den = 0;
  for (int k = 0; k < m.n_nodes(); ++k) {
    const cdouble X = shape(m.dof_x(k)), Y = shape(m.dof_y(k));
    num += 2.0 * std::imag(X * std::conj(Y));
    den += std::norm(X) + std::norm(Y);
  }
  if (den <= 0) return Whirl::kMixed;
  const double d = num / den;
  return d > 0.05 ? Whirl::kForward : (d < -0.05 ? Whirl::kBackward : Whirl::kMixed);
}

// Modes of M q'' + D q' + K q = 0 given in a basis T (q = T r). Shapes are
// returned in global DOFs.
//
// Conditioning: the plain first-order matrix [0 I; -M^-1 K, -M^-1 D] has norm
// ~ w_max^2 and mixes metres with slopes, so eigenvalues near w_1 lose
// eps * w_max^2 / w_1 in absolute accuracy (spurious real pairs appeared on a
// 300-DOF shaft). T is therefore always a mass-normalised undamped modal basis
// (callers pass pseudo_modal_basis), and the displacement states are scaled
// by each mode's own frequency, z = [S r; r'] with S = diag(w_j), which makes
// the first-order matrix [0 S; -Kr S^-1, -Dr] of norm ~ w_max instead.
std::vector<DampedMode> modes_of(const FemModel& m, const Mat& T, const Mat& Mr, const Mat& Dr,
                                 const Mat& Kr, int max_modes) {
  const Eigen::Index n = Mr.rows();
  Eigen::LLT<Mat> llt(Mr);
  if (llt.info() != Eigen::Success) throw NumericError("damped_modes: mass matrix not positive definite");
  Vec sc(n);
  for (Eigen::Index j = 0; j < n; ++j) sc(j) = std::sqrt(std::abs(Kr(j, j)) / Mr(j, j));
  const double floor = std::max(1.0, 1e-6 * sc.maxCoeff());
  for (Eigen::Index j = 0; j < n; ++j) sc(j) = std::max(sc(j), floor);
  Mat A = Mat::Zero(2 * n, 2 * n);
  A.topRightCorner(n, n) = sc.asDiagonal();
  A.bottomLeftCorner(n, n) = -llt.solve(Kr) * sc.cwiseInverse().asDiagonal();
  A.bottomRightCorner(n, n) = -llt.solve(Dr);
  Eigen::EigenSolver<Mat> es(A, true);
  if (es.info() != Eigen::Success) throw NumericError("damped_modes: eigensolver did not converge");
  const CVec lam = es.eigenvalues();
  const CMat V = es.eigenvectors();
  std::vector<DampedMode> out;
  for (Eigen::Index j = 0; j < lam.size(); ++j) {
    const cdouble l = lam(j);
    if (l.imag() < -1e-9 * std::max(1.0, std::abs(l))) continue;
    DampedMode d =
        make_mode(m, l, T.cast<cdouble>() * (sc.cwiseInverse().cast<cdouble>().asDiagonal() * V.col(j).head(n)));
    out.push_back(std::move(d));
  }
  std::sort(out.begin(), out.end(), [](const DampedMode& a, const DampedMode& b) {
    if (a.damped_freq_hz != b.damped_freq_hz) return a.damped_freq_hz < b.damped_freq_hz;
    return a.natural_freq_hz < b.natural_freq_hz;
  });
  if (max_modes > 0 && static_cast<int>(out.size()) > max_modes) out.resize(static_cast<size_t>(max_modes));
  return out;
}

double mac(const CVec& a, const CVec& b) {
  const double den = a.squaredNorm() * b.squaredNorm();
  return den > 0 ? std::norm(a.dot(b)) / den : 0.0;
}

}  // namespace

// Undamped planar modes of each plane of K, the lowest per_plane, in global DOFs.
Mat basis_of_stiffness(const FemModel& m, const Mat& K, int per_plane) {
  const int np = 2 * m.n_nodes();
  per_plane = std::min(per_plane, np);
  Mat T = Mat::Zero(m.n_dof(), 2 * per_plane);
  for (int plane = 0; plane < 2; ++plane) {
    const Mat Kp = K.block(plane * np, plane * np, np, np);
    const Mat Mp = m.M.block(plane * np, plane * np, np, np);
    Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(0.5 * (Kp + Kp.transpose()), Mp);
    if (es.info() != Eigen::Success) throw NumericError("pseudo_modal_basis: eigensolver failed");
    T.block(plane * np, plane * per_plane, np, per_plane) = es.eigenvectors().leftCols(per_plane);
  }
  return T;
}

namespace {

// Modes at spin omega, tabulated supports read at wc, in the complete basis
// (damped_modes) or projected on per_plane modes per plane (campbell).
std::vector<DampedMode> complete_modes(const FemModel& m, Boundary b, double omega, double wc, int max_modes) {
  const Mat K = m.K(b, wc);
  const Mat T = basis_of_stiffness(m, K, 2 * m.n_nodes());
  auto out = modes_of(m, T, T.transpose() * m.M * T, T.transpose() * (m.C(b, wc) + omega * m.G) * T,
                      T.transpose() * K * T, max_modes);
  for (auto& d : out) d.coefficient_frequency_rad_s = wc;
  return out;
}

std::vector<DampedMode> projected_modes(const FemModel& m, Boundary b, int per_plane, double omega, double wc) {
  const Mat K = m.K(b, wc);
  const Mat T = basis_of_stiffness(m, K, per_plane);
  const Mat Cr = T.transpose() * m.C(b, wc) * T, Gr = T.transpose() * m.G * T;
  auto out = modes_of(m, T, T.transpose() * m.M * T, Cr + omega * Gr, T.transpose() * K * T, 0);
  for (auto& d : out) d.coefficient_frequency_rad_s = wc;
  return out;
}

using ModesAtCoefficients = std::function<std::vector<DampedMode>(double coefficient_frequency_rad_s)>;

// The fixed point of one mode (see the header): tables read at the mode's own
// damped frequency until it no longer moves.
DampedMode mode_fixed_point(DampedMode d, const ModesAtCoefficients& modes_at, const CoefficientEvaluation& e) {
  for (int k = 1; k <= e.max_iterations; ++k) {
    const double wc = 2 * kPi * d.damped_freq_hz;
    auto all = modes_at(wc);
    if (all.empty()) break;
    size_t best = 0;
    for (size_t j = 1; j < all.size(); ++j)
      if (mac(d.shape, all[j].shape) > mac(d.shape, all[best].shape)) best = j;
    DampedMode next = std::move(all[best]);
    next.coefficient_iterations = k;
    next.coefficients_converged = std::abs(2 * kPi * next.damped_freq_hz - wc) <= e.tolerance * std::max(wc, 1.0);
    d = std::move(next);
    if (d.coefficients_converged) return d;
  }
  d.coefficients_converged = false;
  return d;
}

// The fixed point of each of the first `count` modes (all when 0), in order of damped frequency.
std::vector<DampedMode> fixed_points(std::vector<DampedMode> start, size_t count, const ModesAtCoefficients& modes_at,
                                     const CoefficientEvaluation& e) {
  if (count > 0 && start.size() > count) start.resize(count);
  std::vector<DampedMode> out;
  for (auto& d : start) {
    DampedMode f = mode_fixed_point(std::move(d), modes_at, e);
    // Two starts can reach one fixed point (a mode whose shape changes with
    // the support stiffness moves into another's): keep it once.
    const bool seen = std::any_of(out.begin(), out.end(), [&](const DampedMode& o) {
      return std::abs(o.eigenvalue - f.eigenvalue) <= 1e-6 * std::abs(f.eigenvalue) && mac(o.shape, f.shape) > 0.99;
    });
    if (!seen) out.push_back(std::move(f));
  }
  std::sort(out.begin(), out.end(), [](const DampedMode& a, const DampedMode& c) {
    return a.damped_freq_hz != c.damped_freq_hz ? a.damped_freq_hz < c.damped_freq_hz
                                                : a.natural_freq_hz < c.natural_freq_hz;
  });
  return out;
}

}  // namespace

void validate(const CoefficientEvaluation& e) {
  if (!(e.tolerance > 0 && e.tolerance <= 1e-2)) throw ConfigError("/coefficients/tolerance", "must be in (0, 0.01]");
  if (e.max_iterations < 1 || e.max_iterations > 1000)
    throw ConfigError("/coefficients/max_iterations", "must be in 1..1000");
}

std::vector<DampedMode> damped_modes(const FemModel& m, Boundary b, double omega, int max_modes,
                                     const CoefficientEvaluation& e) {
  validate(e);
  // The complete modal basis: an exact change of coordinates, for conditioning.
  auto start = complete_modes(m, b, omega, omega, max_modes);
  if (!m.frequency_dependent() || e.at == CoefficientEvaluation::At::kRotorSpeed) return start;
  return fixed_points(std::move(start), 0, [&](double wc) { return complete_modes(m, b, omega, wc, 0); }, e);
}

Mat pseudo_modal_basis(const FemModel& m, Boundary b, int per_plane) { return basis_of_stiffness(m, m.K(b), per_plane); }

CampbellResult campbell(const FemModel& m, Boundary b, const std::vector<double>& speeds_rpm,
                        int n_branches, int basis_modes, const CoefficientEvaluation& e) {
  validate(e);
  const int per_plane = basis_modes > 0 ? basis_modes : 2 * m.n_nodes();
  if (m.frequency_dependent()) {
    // Assembled at each speed: the tables read there (or per mode), the basis from that stiffness.
    // track_campbell tracks the lowest n_branches + 4; starts that reach the
    // same fixed point count once, so start from more.
    const size_t keep = 2 * static_cast<size_t>(std::max(n_branches, 0)) + 4;
    return track_campbell(speeds_rpm, n_branches, [&](double w) {
      auto start = projected_modes(m, b, per_plane, w, w);
      if (e.at == CoefficientEvaluation::At::kRotorSpeed) return start;
      std::vector<DampedMode> resonant;
      for (auto& d : start)
        if (is_resonant(d)) resonant.push_back(std::move(d));
      return fixed_points(std::move(resonant), keep, [&](double wc) { return projected_modes(m, b, per_plane, w, wc); }, e);
    });
  }
  const Mat T = pseudo_modal_basis(m, b, per_plane);
  const Mat Mr = T.transpose() * m.M * T, Kr = T.transpose() * m.K(b) * T,
            Cr = T.transpose() * m.C(b) * T, Gr = T.transpose() * m.G * T;
  return track_campbell(speeds_rpm, n_branches,
                        [&](double w) { return modes_of(m, T, Mr, Cr + w * Gr, Kr, 0); });
}

DampedMode make_mode(const FemModel& m, cdouble l, CVec s) {
  DampedMode d;
  const double tol = 1e-9 * std::max(1.0, std::abs(l));
  d.eigenvalue = std::abs(l.imag()) <= tol ? cdouble(l.real(), 0.0) : l;
  d.damped_freq_hz = std::abs(d.eigenvalue.imag()) / (2 * kPi);
  d.natural_freq_hz = std::abs(l) / (2 * kPi);
  d.zeta = std::abs(l) > 0 ? -l.real() / std::abs(l) : 0.0;
  Eigen::Index imax = 0;
  s.cwiseAbs().maxCoeff(&imax);
  if (std::abs(s(imax)) > 0) s /= s(imax);
  d.shape = std::move(s);
  d.whirl = d.eigenvalue.imag() == 0.0 ? Whirl::kNone : classify(m, d.shape);
  return d;
}

namespace {

void check_campbell_request(const std::vector<double>& speeds_rpm, int n_branches) {
  if (speeds_rpm.empty()) throw ConfigError("/speeds_rpm", "must not be empty");
  for (size_t i = 0; i < speeds_rpm.size(); ++i) {
    if (!(speeds_rpm[i] >= 0) || !std::isfinite(speeds_rpm[i]))
      throw ConfigError("/speeds_rpm/" + std::to_string(i), "must be a finite speed >= 0");
    if (i > 0 && !(speeds_rpm[i] > speeds_rpm[i - 1]))
      throw ConfigError("/speeds_rpm/" + std::to_string(i), "speeds must be strictly ascending");
  }
  if (n_branches < 1) throw ConfigError("/n_branches", "must be >= 1");
}

// Greedy MAC assignment of the resonant modes at a speed to the branches.
std::vector<int> assign_by_mac(const std::vector<CVec>& prev, const std::vector<DampedMode>& osc) {
  const size_t nb = prev.size();
  std::vector<int> assign(nb, -1);
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t k = 0; k < nb; ++k)
    if (prev[k].size() > 0)
      for (size_t j = 0; j < osc.size(); ++j) pairs.emplace_back(mac(prev[k], osc[j].shape), k, j);
  std::sort(pairs.begin(), pairs.end(), [](auto& a, auto& c) { return std::get<0>(a) > std::get<0>(c); });
  std::vector<bool> used(osc.size(), false);
  for (auto& [v, k, j] : pairs) {
    if (assign[k] >= 0 || used[j]) continue;
    assign[k] = static_cast<int>(j);
    used[j] = true;
  }
  return assign;
}

// Each branch's dominant whirl, and its crossings of the 1x line.
void finish_branches(CampbellResult& res, const std::vector<std::vector<CVec>>& shapes,
                     const std::vector<std::vector<Whirl>>& whirls) {
  const auto& speeds_rpm = res.speeds_rpm;
  for (size_t k = 0; k < res.branches.size(); ++k) {
    int f = 0, bw = 0;
    for (Whirl x : whirls[k]) {
      f += x == Whirl::kForward;
      bw += x == Whirl::kBackward;
    }
    const int n = static_cast<int>(whirls[k].size());
    auto& br = res.branches[k];
    br.whirl = n == 0 ? Whirl::kMixed : (2 * f > n ? Whirl::kForward : (2 * bw > n ? Whirl::kBackward : Whirl::kMixed));
    for (size_t s = 1; s < speeds_rpm.size(); ++s) {
      const double g0 = br.freq_hz[s - 1] - speeds_rpm[s - 1] / 60.0;
      const double g1 = br.freq_hz[s] - speeds_rpm[s] / 60.0;
      if (!std::isfinite(g0) || !std::isfinite(g1)) continue;
      if ((g0 > 0) != (g1 > 0) || g1 == 0.0) {
        const double t = g0 / (g0 - g1);
        CriticalSpeed c;
        c.branch = static_cast<int>(k);
        c.speed_rpm = speeds_rpm[s - 1] + t * (speeds_rpm[s] - speeds_rpm[s - 1]);
        c.freq_hz = c.speed_rpm / 60.0;
        c.whirl = br.whirl;
        c.shape = shapes[k][t < 0.5 ? s - 1 : s];
        res.critical_speeds.push_back(c);
      }
    }
  }
  std::sort(res.critical_speeds.begin(), res.critical_speeds.end(),
            [](const CriticalSpeed& a, const CriticalSpeed& c) { return a.speed_rpm < c.speed_rpm; });
}

}  // namespace

CampbellResult track_campbell(const std::vector<double>& speeds_rpm, int n_branches,
                              const std::function<std::vector<DampedMode>(double)>& modes_at) {
  check_campbell_request(speeds_rpm, n_branches);
  CampbellResult res;
  res.speeds_rpm = speeds_rpm;
  const size_t nb = static_cast<size_t>(n_branches), ns = speeds_rpm.size();
  res.branches.resize(nb);
  std::vector<CVec> prev(nb);
  std::vector<std::vector<CVec>> shapes(nb, std::vector<CVec>(ns));
  std::vector<std::vector<Whirl>> whirls(nb);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t s = 0; s < ns; ++s) {
    double w = rpm_to_rad_s(speeds_rpm[s]);
    // At standstill forward and backward whirl are degenerate and the solver
    // returns an arbitrary basis of each pair, which the MAC tracking cannot
    // follow. Evaluate the first point a hair above zero instead (1e-6 of
    // the next speed): the pair splits into its whirl shapes while the
    // frequencies move by a relative ~1e-8.
    if (s == 0 && w == 0.0 && ns > 1) w = rpm_to_rad_s(1e-6 * speeds_rpm[1]);
    auto all = modes_at(w);
    std::sort(all.begin(), all.end(), [](const DampedMode& a, const DampedMode& c) {
      return a.damped_freq_hz < c.damped_freq_hz;
    });
    std::vector<DampedMode> osc;
    for (auto& d : all)
      if (is_resonant(d) && osc.size() < nb + 4) osc.push_back(std::move(d));
    std::vector<int> assign(nb, -1);
    if (s == 0) {
      // Branches are born at the first speed: asking for more than there are
      // resonant modes there would return branches with no mode at any speed.
      if (osc.size() < nb)
        throw ConfigError("/n_branches", "asks for " + std::to_string(nb) + " branches, but the model has " +
                                             std::to_string(osc.size()) + " resonant modes (zeta < 1/sqrt 2) at " +
                                             std::to_string(speeds_rpm[0]) + " rpm");
      for (size_t k = 0; k < nb; ++k) assign[k] = static_cast<int>(k);
    } else {
      assign = assign_by_mac(prev, osc);
    }
    for (size_t k = 0; k < nb; ++k) {
      auto& br = res.branches[k];
      if (assign[k] < 0) {
        br.freq_hz.push_back(nan);
        br.zeta.push_back(nan);
        br.coefficient_iterations.push_back(0);
        br.coefficients_converged.push_back(true);
        continue;
      }
      const auto& d = osc[static_cast<size_t>(assign[k])];
      br.freq_hz.push_back(d.damped_freq_hz);
      br.zeta.push_back(d.zeta);
      br.coefficient_iterations.push_back(d.coefficient_iterations);
      br.coefficients_converged.push_back(d.coefficients_converged);
      prev[k] = d.shape;
      shapes[k][s] = d.shape;
      if (w > 0) whirls[k].push_back(d.whirl);
    }
  }
  // Branches ordered by frequency at the first speed (already, by construction).
  finish_branches(res, shapes, whirls);
  return res;
}

OrbitResponse orbit(cdouble x, cdouble y) {
  OrbitResponse o;
  o.x = x;
  o.y = y;
  const cdouble i(0.0, 1.0);
  // x + i y = A_f e^{iWt} + A_b e^{-iWt}: A_f = (X + iY)/2, |A_b| = |X - iY|/2.
  o.forward_m = std::abs(x + i * y) / 2.0;
  o.backward_m = std::abs(x - i * y) / 2.0;
  o.major_m = o.forward_m + o.backward_m;
  o.minor_m = std::abs(o.forward_m - o.backward_m);
  return o;
}

CVec unbalance_force(const FemModel& m, const std::vector<Unbalance>& unb, double w) {
  const cdouble I(0.0, 1.0);
  CVec F = CVec::Zero(m.n_dof());
  for (size_t i = 0; i < unb.size(); ++i) {
    const auto& u = unb[i];
    const std::string f = "/unbalance/" + std::to_string(i);
    LoadPoint p;
    if (u.position_m) {
      p = m.load_point(*u.position_m, f + "/position_m");
    } else {
      if (u.node < 0 || u.node >= m.n_nodes()) throw ConfigError(f + "/node", "no such node");
      p.node = u.node;
    }
    const cdouble fx = u.mass_eccentricity_kg_m * w * w * std::exp(I * u.phase_rad);
    m.add_point_force(p, fx, -I * fx, F);
  }
  return F;
}

UnbalanceResponse unbalance_response(const FemModel& m, Boundary b, const std::vector<double>& speeds_rpm,
                                     const std::vector<Unbalance>& unb, const std::vector<int>& nodes) {
  for (size_t i = 0; i < speeds_rpm.size(); ++i)
    if (!(speeds_rpm[i] >= 0) || !std::isfinite(speeds_rpm[i]))
      throw ConfigError("/speeds_rpm/" + std::to_string(i), "must be a finite speed >= 0");
  (void)unbalance_force(m, unb, 0.0);  // nodes and positions checked before any solve
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i] < 0 || nodes[i] >= m.n_nodes())
      throw ConfigError("/nodes/" + std::to_string(i), "no such node");
  UnbalanceResponse r;
  r.speeds_rpm = speeds_rpm;
  r.nodes = nodes;
  const cdouble I(0.0, 1.0);
  for (double rpm : speeds_rpm) {
    const double w = rpm_to_rad_s(rpm);
    const Mat K = m.K(b, w), C = m.C(b, w);  // tabulated supports at the response frequency
    const CMat Z = (K - w * w * m.M).cast<cdouble>() + I * w * (C + w * m.G).cast<cdouble>();
    const CVec Q = Z.partialPivLu().solve(unbalance_force(m, unb, w));
    std::vector<OrbitResponse> row;
    for (int n : nodes) row.push_back(orbit(Q(m.dof_x(n)), Q(m.dof_y(n))));
    r.response.push_back(std::move(row));
  }
  return r;
}

std::vector<ResponsePeak> find_peaks(const std::vector<double>& rpm, const std::vector<double>& a,
                                     double op_min, double op_max, double min_prominence) {
  if (rpm.size() != a.size()) throw ConfigError("", "speeds and amplitudes differ in length");
  std::vector<ResponsePeak> peaks;
  if (a.size() < 3) return peaks;
  const double amax = *std::max_element(a.begin(), a.end());
  for (size_t k = 1; k + 1 < a.size(); ++k) {
    if (!(a[k] > a[k - 1] && a[k] >= a[k + 1]) || a[k] < min_prominence * amax) continue;
    ResponsePeak p;
    // Parabolic refinement through (k-1, k, k+1) in speed.
    const double x0 = rpm[k - 1], x1 = rpm[k], x2 = rpm[k + 1];
    const double y0 = a[k - 1], y1 = a[k], y2 = a[k + 1];
    const double den = (x0 - x1) * (x0 - x2) * (x1 - x2);
    const double A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den;
    const double B = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den;
    const double Cc = (x1 * x2 * (x1 - x2) * y0 + x2 * x0 * (x2 - x0) * y1 + x0 * x1 * (x0 - x1) * y2) / den;
    if (A < 0) {
      p.speed_rpm = std::clamp(-B / (2 * A), x0, x2);
      p.amplitude_m = std::max(y1, Cc - B * B / (4 * A));
    } else {
      p.speed_rpm = x1;
      p.amplitude_m = y1;
    }
    const double hp = p.amplitude_m / std::sqrt(2.0);
    for (size_t j = k; j > 0; --j)
      if (a[j - 1] < hp) {
        p.n1_rpm = rpm[j - 1] + (hp - a[j - 1]) / (a[j] - a[j - 1]) * (rpm[j] - rpm[j - 1]);
        break;
      }
    for (size_t j = k; j + 1 < a.size(); ++j)
      if (a[j + 1] < hp) {
        p.n2_rpm = rpm[j] + (a[j] - hp) / (a[j] - a[j + 1]) * (rpm[j + 1] - rpm[j]);
        break;
      }
    if (p.n1_rpm && p.n2_rpm && *p.n2_rpm > *p.n1_rpm)
      p.amplification_factor = p.speed_rpm / (*p.n2_rpm - *p.n1_rpm);
    const double af = p.amplification_factor.value_or(std::numeric_limits<double>::infinity());
    const double base = af >= 2.5 ? 17.0 * (1.0 - 1.0 / (af - 1.5)) : 0.0;
    if (p.speed_rpm < op_min) {
      p.separation_margin_pct = 100.0 * (op_min - p.speed_rpm) / op_min;
      p.required_margin_pct = af >= 2.5 ? std::min(16.0, base) : 0.0;
    } else if (p.speed_rpm > op_max) {
      p.separation_margin_pct = 100.0 * (p.speed_rpm - op_max) / op_max;
      p.required_margin_pct = af >= 2.5 ? std::min(26.0, 10.0 + base) : 0.0;
    } else {
      p.inside_operating_range = true;
      p.separation_margin_pct = 0.0;
      p.required_margin_pct = af >= 2.5 ? (op_min > 0 ? std::min(16.0, base) : 0.0) : 0.0;
    }
    p.margin_ok = p.inside_operating_range ? af < 2.5 : p.separation_margin_pct >= p.required_margin_pct;
    peaks.push_back(p);
  }
  return peaks;
}

}  // namespace amb::model
