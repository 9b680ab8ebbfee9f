#include "rt/plant/linear_plant.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <unsupported/Eigen/MatrixFunctions>

#include "rt/core/error.hpp"

namespace amb::plant {

namespace {

// exp(h A) by similarity scaling: D A D^-1 with D = diag(d) brings the
// position rows of a modal system (entries ~ w^2) and the velocity rows
// (entries ~ 1) to a common size ~ w, so scaling-and-squaring works on a
// matrix of norm ~ w h instead of ~ w^2 h.
Mat expm_scaled(const Mat& A, const Vec& d, double h) {
  const Mat As = d.asDiagonal() * A * d.cwiseInverse().asDiagonal();
  const Mat E = (As * h).exp();
  return d.cwiseInverse().asDiagonal() * E * d.asDiagonal();
}

}  // namespace

void LinearPlant::configure(const ModalSystem& sys, const PlantOptions& o) {
  validate(sys);
  validate(o, sys);
  n_ = sys.n();
  nc_ = sys.n_channels();
  nm_ = sys.n_monitored();
  amp_ = o.amplifier_bandwidth_hz > 0;
  sens_ = o.sensor_bandwidth_hz > 0;
  split_ = o.input_delay_fraction > 0;
  ts_ = o.ts_s;
  lookup_ = o.lookup;
  steps_.clear();
  sines_.clear();
  for (const auto& d : o.disturbances)
    (d.kind == ForceDisturbance::Kind::kStep ? steps_ : sines_).push_back(d);
  unbalance_ = !o.unbalance.empty();

  const int n = n_, nc = nc_;
  const int i_off = 2 * n, s_off = 2 * n + (amp_ ? nc : 0);
  n_state_ = s_off + (sens_ ? nc : 0);
  const int N = n_state_;
  col_u_ = N;
  col_u_early_ = col_u_ + nc;
  col_step_ = col_u_early_ + (split_ ? nc : 0);
  col_unb_ = col_step_ + static_cast<int>(steps_.size());
  col_sine_ = col_unb_ + (unbalance_ ? 2 : 0);
  n_col_ = col_sine_ + 2 * static_cast<int>(sines_.size());

  const Mat Minv = sys.M.llt().solve(Mat::Identity(n, n));
  Mat Fa = sys.actuator_disp.transpose() * sys.ki_n_a.asDiagonal();  // n x nc
  const double wa = 2 * kPi * o.amplifier_bandwidth_hz, ws = 2 * kPi * o.sensor_bandwidth_hz;

  // Constant part of A (everything but Omega G) and the current input.
  Mat A0 = Mat::Zero(N, N);
  A0.block(0, n, n, n).setIdentity();
  A0.block(n, 0, n, n) = -Minv * sys.K;
  A0.block(n, n, n, n) = -Minv * sys.C;
  Mat Bu = Mat::Zero(N, nc);
  if (amp_) {
    A0.block(n, i_off, n, nc) = Minv * Fa;
    A0.block(i_off, i_off, nc, nc) = -wa * Mat::Identity(nc, nc);
    Bu.block(i_off, 0, nc, nc) = wa * Mat::Identity(nc, nc);
  } else {
    Bu.block(n, 0, n, nc) = Minv * Fa;
  }
  if (sens_) {
    A0.block(s_off, 0, nc, n) = ws * sys.sensor_disp;
    A0.block(s_off, s_off, nc, nc) = -ws * Mat::Identity(nc, nc);
  }
  // Static correction (see modal_system.hpp).
  residual_ = sys.residual_actuator.cols() > 0;
  const int n_out = 2 * nc + nm_;
  Mat Ra = residual_ ? Mat(sys.residual_actuator * sys.ki_n_a.asDiagonal()) : Mat::Zero(n_out, nc);
  if (sens_ && residual_) {
    if (amp_)
      A0.block(s_off, i_off, nc, nc) += ws * Ra.topRows(nc);
    else
      Bu.block(s_off, 0, nc, nc) += ws * Ra.topRows(nc);
  }
  Mat Gv = Mat::Zero(N, N);
  Gv.block(n, n, n, n) = -Minv * sys.G;

  // Force shapes: steps (N x 1 each), exosystem couplings (N x 2 each).
  auto shape = [&](const ForceDisturbance& d) -> Vec {
    return d.axis == Axis::kX ? Vec(sys.force_x.col(d.node)) : Vec(sys.force_y.col(d.node));
  };
  auto res_shape = [&](const ForceDisturbance& d) -> Vec {
    if (!residual_) return Vec::Zero(n_out);
    return d.axis == Axis::kX ? Vec(sys.residual_force_x.col(d.node)) : Vec(sys.residual_force_y.col(d.node));
  };
  CVec res_q = CVec::Zero(n_out);
  const int n_exo = (unbalance_ ? 2 : 0) + 2 * static_cast<int>(sines_.size());
  const int n_held = nc + static_cast<int>(steps_.size());
  Mat Bheld = Mat::Zero(N, n_held);
  Bheld.leftCols(nc) = Bu;
  for (size_t j = 0; j < steps_.size(); ++j) {
    Bheld.block(n, nc + static_cast<int>(j), n, 1) = Minv * shape(steps_[j]);
    if (sens_) Bheld.block(s_off, nc + static_cast<int>(j), nc, 1) = ws * res_shape(steps_[j]).head(nc);
  }
  Mat Bexo = Mat::Zero(N, n_exo);
  int e = 0;
  if (unbalance_) {
    CVec q = CVec::Zero(n);
    const cdouble I(0.0, 1.0);
    for (const auto& u : o.unbalance)
      q += u.mass_eccentricity_kg_m * std::exp(I * u.phase_rad) *
           (sys.force_x.col(u.node).cast<cdouble>() - I * sys.force_y.col(u.node).cast<cdouble>());
    // g = Re{q e^{i theta}} = q_r cos(theta) - q_i sin(theta), exo state (cos, sin).
    Bexo.block(n, 0, n, 1) = Minv * q.real();
    Bexo.block(n, 1, n, 1) = -Minv * q.imag();
    if (residual_) {
      for (const auto& u : o.unbalance)
        res_q += u.mass_eccentricity_kg_m * std::exp(I * u.phase_rad) *
                 (sys.residual_force_x.col(u.node).cast<cdouble>() - I * sys.residual_force_y.col(u.node).cast<cdouble>());
      if (sens_) {
        Bexo.block(s_off, 0, nc, 1) = ws * res_q.real().head(nc);
        Bexo.block(s_off, 1, nc, 1) = -ws * res_q.imag().head(nc);
      }
    }
    e = 2;
  }
  for (const auto& s : sines_) {
    Bexo.block(n, e, n, 1) = Minv * shape(s);  // F cos(w t + phi) = F * exo cos
    if (sens_) Bexo.block(s_off, e, nc, 1) = ws * res_shape(s).head(nc);
    e += 2;
  }
  // Output feedthrough (sensor rows only when no lag integrates them).
  res_cur_ = Ra;
  res_unb_re_ = res_q.real();
  res_unb_im_ = res_q.imag();
  res_step_ = Mat::Zero(n_out, static_cast<Eigen::Index>(steps_.size()));
  res_sine_ = Mat::Zero(n_out, static_cast<Eigen::Index>(sines_.size()));
  for (size_t j = 0; j < steps_.size(); ++j) res_step_.col(static_cast<Eigen::Index>(j)) = res_shape(steps_[j]);
  for (size_t j = 0; j < sines_.size(); ++j) res_sine_.col(static_cast<Eigen::Index>(j)) = res_shape(sines_[j]);
  if (sens_) {
    res_cur_.topRows(nc).setZero();
    res_unb_re_.head(nc).setZero();
    res_unb_im_.head(nc).setZero();
    res_step_.topRows(nc).setZero();
    res_sine_.topRows(nc).setZero();
  }

  // Similarity scaling: modal positions by their frequency.
  const int NA = N + n_held + n_exo;
  Vec d = Vec::Ones(NA);
  double wmax = 1.0;
  for (int j = 0; j < n; ++j) wmax = std::max(wmax, std::sqrt(std::abs(sys.K(j, j) / sys.M(j, j))));
  for (int j = 0; j < n; ++j)
    d(j) = std::max(std::sqrt(std::abs(sys.K(j, j) / sys.M(j, j))), std::max(1.0, 1e-6 * wmax));

  const double f = o.input_delay_fraction;
  const double w_max = rpm_to_rad_s(o.max_speed_rpm);
  grid_step_rad_s_ = rpm_to_rad_s(o.speed_resolution_rpm);
  n_grid_ = static_cast<int>(std::ceil(w_max / grid_step_rad_s_ - 1e-9)) + 1;
  if (n_grid_ < 1) n_grid_ = 1;
  const size_t block = static_cast<size_t>(N) * static_cast<size_t>(n_col_);
  table_.assign(block * static_cast<size_t>(n_grid_), 0.0);

  for (int g = 0; g < n_grid_; ++g) {
    const double omega = g * grid_step_rad_s_;
    const Mat A = A0 + omega * Gv;
    Mat Aug = Mat::Zero(NA, NA);
    Aug.topLeftCorner(N, N) = A;
    Aug.block(0, N, N, n_held) = Bheld;
    Aug.block(0, N + n_held, N, n_exo) = Bexo;
    int x0 = N + n_held;
    if (unbalance_) {
      Aug(x0, x0 + 1) = -omega;
      Aug(x0 + 1, x0) = omega;
      x0 += 2;
    }
    for (const auto& s : sines_) {
      const double w = 2 * kPi * s.frequency_hz;
      Aug(x0, x0 + 1) = -w;
      Aug(x0 + 1, x0) = w;
      x0 += 2;
    }
    const Mat E = expm_scaled(Aug, d, ts_);
    Eigen::Map<Mat> W(table_.data() + block * static_cast<size_t>(g), N, n_col_);
    W.leftCols(N) = E.topLeftCorner(N, N);
    W.block(0, col_u_, N, nc) = E.block(0, N, N, nc);
    W.block(0, col_step_, N, n_held - nc) = E.block(0, N + nc, N, n_held - nc);
    W.block(0, col_unb_, N, n_exo) = E.block(0, N + n_held, N, n_exo);
    if (split_) {
      // u[k-d] over [fT, T): Gamma((1-f)T); u[k-d-1] over [0, fT): e^{A(1-f)T} Gamma(fT).
      Mat Au = Mat::Zero(N + nc, N + nc);
      Au.topLeftCorner(N, N) = A;
      Au.topRightCorner(N, nc) = Bu;
      const Vec du = d.head(N + nc);
      const Mat E1 = expm_scaled(Au, du, (1.0 - f) * ts_);
      const Mat E2 = expm_scaled(Au, du, f * ts_);
      W.block(0, col_u_, N, nc) = E1.topRightCorner(N, nc);
      W.block(0, col_u_early_, N, nc) = E1.topLeftCorner(N, N) * E2.topRightCorner(N, nc);
    }
  }

  // Outputs: sensors, actuators, monitored (coil currents are read directly).
  c_out_ = Mat::Zero(2 * nc + nm_, N);
  if (sens_)
    c_out_.block(0, s_off, nc, nc).setIdentity();
  else
    c_out_.block(0, 0, nc, n) = sys.sensor_disp;
  c_out_.block(nc, 0, nc, n) = sys.actuator_disp;
  if (nm_ > 0) c_out_.block(2 * nc, 0, nm_, n) = sys.monitored_disp;

  x_ = Vec::Zero(N);
  w_ = Vec::Zero(n_col_);
  x_next_ = Vec::Zero(N);
  x_tmp_ = Vec::Zero(N);
  y_ = Vec::Zero(c_out_.rows());
  reset();
}

void LinearPlant::reset() noexcept {
  x_.setZero();
  w_.setZero();
  k_ = 0;
  theta_ = 0;
  speed_ = 0;
  coil_held_.fill(0.0);
  if (y_.size() > 0) y_.setZero();
}

void LinearPlant::set_modal_state(const Vec& r, const Vec& r_dot) {
  if (r.size() != n_ || r_dot.size() != n_) throw ConfigError("/state", "r and r' must have n_modes entries");
  x_.setZero();
  x_.head(n_) = r;
  x_.segment(n_, n_) = r_dot;
  y_.noalias() = c_out_ * x_;
}

StepStatus LinearPlant::step(const PlantInput& in) noexcept {
  if (n_grid_ == 0) return StepStatus::kNotConfigured;
  bool finite = std::isfinite(in.speed_start_rad_s) && std::isfinite(in.speed_end_rad_s);
  for (int c = 0; c < nc_; ++c)
    finite = finite && std::isfinite(in.current_A[static_cast<size_t>(c)]) &&
             std::isfinite(in.previous_current_A[static_cast<size_t>(c)]);
  if (!finite) return StepStatus::kNonFinite;

  StepStatus status = StepStatus::kOk;
  const double t = static_cast<double>(k_) * ts_;
  const double omega_mid = 0.5 * (in.speed_start_rad_s + in.speed_end_rad_s);

  // Input vector w = [x; u_late; u_early; steps; unbalance exo; sine exos].
  w_.head(n_state_) = x_;
  for (int c = 0; c < nc_; ++c) {
    w_(col_u_ + c) = in.current_A[static_cast<size_t>(c)];
    if (split_) w_(col_u_early_ + c) = in.previous_current_A[static_cast<size_t>(c)];
  }
  for (size_t j = 0; j < steps_.size(); ++j)
    w_(col_step_ + static_cast<int>(j)) = t >= steps_[j].t_on_s - 1e-12 * ts_ ? steps_[j].amplitude_n : 0.0;
  if (unbalance_) {
    const double a = omega_mid * omega_mid;
    w_(col_unb_) = a * std::cos(theta_);
    w_(col_unb_ + 1) = a * std::sin(theta_);
  }
  for (size_t j = 0; j < sines_.size(); ++j) {
    const auto& s = sines_[j];
    const bool on = t >= s.t_on_s - 1e-12 * ts_;
    const double ph = 2 * kPi * s.frequency_hz * t + s.phase_rad;
    const int c = col_sine_ + 2 * static_cast<int>(j);
    w_(c) = on ? s.amplitude_n * std::cos(ph) : 0.0;
    w_(c + 1) = on ? s.amplitude_n * std::sin(ph) : 0.0;
  }

  // Speed table lookup.
  double pos = std::max(omega_mid, 0.0) / grid_step_rad_s_;
  const double last = static_cast<double>(n_grid_ - 1);
  if (pos > last || omega_mid < 0) {
    status = StepStatus::kSaturated;
    pos = std::min(pos, last);
  }
  const size_t block = static_cast<size_t>(n_state_) * static_cast<size_t>(n_col_);
  using CMap = Eigen::Map<const Mat>;
  if (lookup_ == SpeedLookup::kNearest || n_grid_ == 1) {
    const auto g = static_cast<size_t>(std::lround(pos));
    const CMap W(table_.data() + block * g, n_state_, n_col_);
    x_next_.noalias() = W * w_;
  } else {
    auto g = static_cast<size_t>(pos);
    if (g >= static_cast<size_t>(n_grid_ - 1)) g = static_cast<size_t>(n_grid_ - 2);
    const double alpha = pos - static_cast<double>(g);
    const CMap W0(table_.data() + block * g, n_state_, n_col_);
    x_next_.noalias() = W0 * w_;
    if (alpha != 0.0) {  // on a grid speed (standstill, held speeds) one product is exact
      const CMap W1(table_.data() + block * (g + 1), n_state_, n_col_);
      x_tmp_.noalias() = W1 * w_;
      x_next_ += alpha * (x_tmp_ - x_next_);
    }
  }
  x_.swap(x_next_);  // swaps the buffers, no allocation

  // Rotor angle: exact for a linear speed ramp; kept in [0, 2 pi).
  theta_ = std::fmod(theta_ + omega_mid * ts_, 2 * kPi);
  if (theta_ < 0) theta_ += 2 * kPi;
  speed_ = in.speed_end_rad_s;
  for (int c = 0; c < nc_; ++c) coil_held_[static_cast<size_t>(c)] = in.current_A[static_cast<size_t>(c)];
  ++k_;
  y_.noalias() = c_out_ * x_;
  if (residual_) {
    // Quasi-static feedthrough of the forces at t_{k+1}^-.
    const Eigen::Index no = y_.size();
    for (int c = 0; c < nc_; ++c) {
      const double i = amp_ ? x_(2 * n_ + c) : in.current_A[static_cast<size_t>(c)];
      for (Eigen::Index r = 0; r < no; ++r) y_(r) += res_cur_(r, c) * i;
    }
    if (unbalance_) {
      const double a = speed_ * speed_, cs = a * std::cos(theta_), sn = a * std::sin(theta_);
      for (Eigen::Index r = 0; r < no; ++r) y_(r) += res_unb_re_(r) * cs - res_unb_im_(r) * sn;
    }
    for (size_t j = 0; j < steps_.size(); ++j)
      if (t >= steps_[j].t_on_s - 1e-12 * ts_)
        for (Eigen::Index r = 0; r < no; ++r) y_(r) += res_step_(r, static_cast<Eigen::Index>(j)) * steps_[j].amplitude_n;
    const double t1 = static_cast<double>(k_) * ts_;
    for (size_t j = 0; j < sines_.size(); ++j) {
      const auto& sd = sines_[j];
      if (!(t >= sd.t_on_s - 1e-12 * ts_)) continue;
      const double v = sd.amplitude_n * std::cos(2 * kPi * sd.frequency_hz * t1 + sd.phase_rad);
      for (Eigen::Index r = 0; r < no; ++r) y_(r) += res_sine_(r, static_cast<Eigen::Index>(j)) * v;
    }
  }
  return status;
}

void LinearPlant::output(PlantOutput& out) const noexcept {
  out.t_s = static_cast<double>(k_) * ts_;
  out.speed_rad_s = speed_;
  out.rotor_angle_rad = theta_;
  out.sensor_m.fill(0.0);
  out.actuator_m.fill(0.0);
  out.coil_current_A.fill(0.0);
  out.monitored_m.fill(0.0);
  if (n_grid_ == 0) return;
  for (int c = 0; c < nc_; ++c) {
    out.sensor_m[static_cast<size_t>(c)] = y_(c);
    out.actuator_m[static_cast<size_t>(c)] = y_(nc_ + c);
    out.coil_current_A[static_cast<size_t>(c)] = amp_ ? x_(2 * n_ + c) : coil_held_[static_cast<size_t>(c)];
  }
  for (int m = 0; m < nm_; ++m) out.monitored_m[static_cast<size_t>(m)] = y_(2 * nc_ + m);
}

CMat LinearPlant::current_to_sensor_frf(double freq_hz, double speed_rad_s) const {
  if (n_grid_ == 0) throw ConfigError("", "not configured");
  const double pos = std::clamp(speed_rad_s / grid_step_rad_s_, 0.0, static_cast<double>(n_grid_ - 1));
  const auto g = static_cast<size_t>(std::lround(pos));
  const size_t block = static_cast<size_t>(n_state_) * static_cast<size_t>(n_col_);
  const Eigen::Map<const Mat> W(table_.data() + block * g, n_state_, n_col_);
  const cdouble z = std::exp(cdouble(0.0, 2 * kPi * freq_hz * ts_));
  CMat B = W.block(0, col_u_, n_state_, nc_).cast<cdouble>();
  if (split_) B += W.block(0, col_u_early_, n_state_, nc_).cast<cdouble>() / z;
  const CMat Zm = z * CMat::Identity(n_state_, n_state_) - W.leftCols(n_state_).cast<cdouble>();
  CMat Cs = c_out_.topRows(nc_).cast<cdouble>();
  CMat D = CMat::Zero(nc_, nc_);
  if (residual_) {  // feedthrough of the coil current at t_k^- (zero rows with a sensor lag)
    if (amp_)
      Cs.middleCols(2 * n_, nc_) += res_cur_.topRows(nc_).cast<cdouble>();
    else
      D = res_cur_.topRows(nc_).cast<cdouble>() / z;
  }
  return Cs * Zm.partialPivLu().solve(B) + D;
}

DiscreteStateSpace LinearPlant::current_to_sensor_model(double speed_rad_s) const {
  if (n_grid_ == 0) throw ConfigError("", "not configured");
  const double pos = std::clamp(speed_rad_s / grid_step_rad_s_, 0.0, static_cast<double>(n_grid_ - 1));
  const auto g = static_cast<size_t>(std::lround(pos));
  const size_t block = static_cast<size_t>(n_state_) * static_cast<size_t>(n_col_);
  const Eigen::Map<const Mat> W(table_.data() + block * g, n_state_, n_col_);
  DiscreteStateSpace d;
  d.A = W.leftCols(n_state_);
  d.B = W.block(0, col_u_, n_state_, nc_);
  d.C = c_out_.topRows(nc_);
  d.D = Mat::Zero(nc_, nc_);
  d.ts_s = ts_;
  return d;
}

}  // namespace amb::plant
