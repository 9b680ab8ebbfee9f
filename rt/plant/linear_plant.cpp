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

// The continuous model of one tick, everything but the spin speed's term:
// A(Omega) = A0 + Omega Gv on the state, the held inputs (current command and
// step forces) and the exosystem couplings (unbalance, sines).
struct LinearPlant::TickModel {
  Mat Minv;   ///< n x n: M^-1
  double ws = 0;  ///< sensor lag bandwidth [rad/s] (0: none)
  Mat A0, Gv; ///< N x N
  Mat Bu;     ///< N x nc: the current command
  Mat Ra;     ///< n_out x nc: residual compliance at the coil currents (zero without residuals)
  int n_held = 0, n_exo = 0;
  Mat Bheld;  ///< N x n_held: current command, then each step force
  Mat Bexo;   ///< N x n_exo: unbalance (cos, sin), then each sine (cos, sin)
  CVec res_q; ///< n_out: residual response to the unbalance shape (zero without)
};

void LinearPlant::configure(const ModalSystem& sys, const PlantOptions& o) {
  lay_ = plant_layout(sys, o);
  ts_ = o.ts_s;
  lookup_ = o.lookup;
  split_disturbances(o.disturbances, steps_, sines_);
  unbalance_ = !o.unbalance.empty();
  lay_out_table_columns();

  TickModel tm;
  build_state_matrices(sys, o, tm);
  build_input_matrices(sys, o, tm);
  store_static_correction(sys, tm);
  fill_speed_table(sys, o, tm);
  set_up_outputs(sys);
  reset();
}

// Columns of a table block: w = [x; u_late; u_early; steps; unbalance exo; sine exos].
void LinearPlant::lay_out_table_columns() noexcept {
  const int nc = lay_.nc;
  col_u_ = lay_.n_states;
  col_u_early_ = col_u_ + nc;
  col_step_ = col_u_early_ + (lay_.split_delay ? nc : 0);
  col_unb_ = col_step_ + static_cast<int>(steps_.size());
  col_sine_ = col_unb_ + (unbalance_ ? 2 : 0);
  n_col_ = col_sine_ + 2 * static_cast<int>(sines_.size());
}

// Constant part of A (everything but Omega G), the current input, the
// speed-dependent part, and the static correction's effect on the sensor lag.
void LinearPlant::build_state_matrices(const ModalSystem& sys, const PlantOptions& o, TickModel& tm) {
  const int n = lay_.n, nc = lay_.nc, N = lay_.n_states;
  const int i_off = lay_.coil_offset, s_off = lay_.sensor_offset;
  const bool amp = lay_.amplifier_lag, sens = lay_.sensor_lag;
  tm.Minv = sys.M.llt().solve(Mat::Identity(n, n));
  const Mat& Minv = tm.Minv;
  Mat Fa = sys.actuator_disp.transpose() * sys.ki_n_a.asDiagonal();  // n x nc
  const double wa = 2 * kPi * o.amplifier_bandwidth_hz, ws = 2 * kPi * o.sensor_bandwidth_hz;
  tm.ws = ws;

  Mat& A0 = tm.A0;
  A0 = Mat::Zero(N, N);
  A0.block(0, n, n, n).setIdentity();
  A0.block(n, 0, n, n) = -Minv * sys.K;
  A0.block(n, n, n, n) = -Minv * sys.C;
  Mat& Bu = tm.Bu;
  Bu = Mat::Zero(N, nc);
  if (amp) {
    A0.block(n, i_off, n, nc) = Minv * Fa;
    A0.block(i_off, i_off, nc, nc) = -wa * Mat::Identity(nc, nc);
    Bu.block(i_off, 0, nc, nc) = wa * Mat::Identity(nc, nc);
  } else {
    Bu.block(n, 0, n, nc) = Minv * Fa;
  }
  if (sens) {
    A0.block(s_off, 0, nc, n) = ws * sys.sensor_disp;
    A0.block(s_off, s_off, nc, nc) = -ws * Mat::Identity(nc, nc);
  }
  // Static correction (see modal_system.hpp).
  residual_ = sys.residual_actuator.cols() > 0;
  const int n_out = lay_.n_outputs();
  tm.Ra = residual_ ? Mat(sys.residual_actuator * sys.ki_n_a.asDiagonal()) : Mat::Zero(n_out, nc);
  if (sens && residual_) {
    if (amp)
      A0.block(s_off, i_off, nc, nc) += ws * tm.Ra.topRows(nc);
    else
      Bu.block(s_off, 0, nc, nc) += ws * tm.Ra.topRows(nc);
  }
  tm.Gv = Mat::Zero(N, N);
  tm.Gv.block(n, n, n, n) = -Minv * sys.G;
}

// Residual compliance of a disturbance's force (zero without residuals).
Vec LinearPlant::residual_shape(const ModalSystem& sys, const ForceDisturbance& d) const {
  if (!residual_) return Vec::Zero(lay_.n_outputs());
  return force_shape(sys.residual_force_x, sys.residual_force_y, d);
}

// Force shapes: steps (N x 1 each), exosystem couplings (N x 2 each).
void LinearPlant::build_input_matrices(const ModalSystem& sys, const PlantOptions& o, TickModel& tm) const {
  const int n = lay_.n, nc = lay_.nc, N = lay_.n_states, s_off = lay_.sensor_offset;
  const bool sens = lay_.sensor_lag;
  const Mat& Minv = tm.Minv;
  const double ws = tm.ws;
  auto shape = [&](const ForceDisturbance& d) -> Vec { return force_shape(sys.force_x, sys.force_y, d); };
  tm.res_q = CVec::Zero(lay_.n_outputs());
  tm.n_exo = (unbalance_ ? 2 : 0) + 2 * static_cast<int>(sines_.size());
  tm.n_held = nc + static_cast<int>(steps_.size());
  Mat& Bheld = tm.Bheld;
  Bheld = Mat::Zero(N, tm.n_held);
  Bheld.leftCols(nc) = tm.Bu;
  for (size_t j = 0; j < steps_.size(); ++j) {
    Bheld.block(n, nc + static_cast<int>(j), n, 1) = Minv * shape(steps_[j]);
    if (sens) Bheld.block(s_off, nc + static_cast<int>(j), nc, 1) = ws * residual_shape(sys, steps_[j]).head(nc);
  }
  Mat& Bexo = tm.Bexo;
  Bexo = Mat::Zero(N, tm.n_exo);
  int e = 0;
  if (unbalance_) {
    const CVec q = unbalance_shape(sys.force_x, sys.force_y, o.unbalance);
    // g = Re{q e^{i theta}} = q_r cos(theta) - q_i sin(theta), exo state (cos, sin).
    Bexo.block(n, 0, n, 1) = Minv * q.real();
    Bexo.block(n, 1, n, 1) = -Minv * q.imag();
    if (residual_) {
      tm.res_q = unbalance_shape(sys.residual_force_x, sys.residual_force_y, o.unbalance);
      if (sens) {
        Bexo.block(s_off, 0, nc, 1) = ws * tm.res_q.real().head(nc);
        Bexo.block(s_off, 1, nc, 1) = -ws * tm.res_q.imag().head(nc);
      }
    }
    e = 2;
  }
  for (const auto& s : sines_) {
    Bexo.block(n, e, n, 1) = Minv * shape(s);  // F cos(w t + phi) = F * exo cos
    if (sens) Bexo.block(s_off, e, nc, 1) = ws * residual_shape(sys, s).head(nc);
    e += 2;
  }
}

// Output feedthrough (sensor rows only when no lag integrates them).
void LinearPlant::store_static_correction(const ModalSystem& sys, const TickModel& tm) {
  const int nc = lay_.nc, n_out = lay_.n_outputs();
  res_cur_ = tm.Ra;
  res_unb_re_ = tm.res_q.real();
  res_unb_im_ = tm.res_q.imag();
  res_step_ = Mat::Zero(n_out, static_cast<Eigen::Index>(steps_.size()));
  res_sine_ = Mat::Zero(n_out, static_cast<Eigen::Index>(sines_.size()));
  for (size_t j = 0; j < steps_.size(); ++j) res_step_.col(static_cast<Eigen::Index>(j)) = residual_shape(sys, steps_[j]);
  for (size_t j = 0; j < sines_.size(); ++j) res_sine_.col(static_cast<Eigen::Index>(j)) = residual_shape(sys, sines_[j]);
  if (lay_.sensor_lag) {
    res_cur_.topRows(nc).setZero();
    res_unb_re_.head(nc).setZero();
    res_unb_im_.head(nc).setZero();
    res_step_.topRows(nc).setZero();
    res_sine_.topRows(nc).setZero();
  }
}

// The exact one-tick map at each grid speed: the exponential of the augmented
// matrix [[A, Bheld, Bexo], [0, 0, 0], [0, 0, S]] T, and with a split delay the
// two holds of the current command.
void LinearPlant::fill_speed_table(const ModalSystem& sys, const PlantOptions& o, const TickModel& tm) {
  const int n = lay_.n, nc = lay_.nc, N = lay_.n_states, n_held = tm.n_held, n_exo = tm.n_exo;
  // Similarity scaling: modal positions by their frequency.
  const int NA = N + n_held + n_exo;
  Vec d = Vec::Ones(NA);
  const double wmax = max_modal_frequency_rad_s(sys);
  for (int j = 0; j < n; ++j) d(j) = std::max(modal_frequency_rad_s(sys, j), std::max(1.0, 1e-6 * wmax));

  const double f = o.input_delay_fraction;
  const double w_max = rpm_to_rad_s(o.max_speed_rpm);
  grid_step_rad_s_ = rpm_to_rad_s(o.speed_resolution_rpm);
  n_grid_ = static_cast<int>(std::ceil(w_max / grid_step_rad_s_ - 1e-9)) + 1;
  if (n_grid_ < 1) n_grid_ = 1;
  const size_t block = static_cast<size_t>(N) * static_cast<size_t>(n_col_);
  table_.assign(block * static_cast<size_t>(n_grid_), 0.0);

  for (int g = 0; g < n_grid_; ++g) {
    const double omega = g * grid_step_rad_s_;
    const Mat A = tm.A0 + omega * tm.Gv;
    Mat Aug = Mat::Zero(NA, NA);
    Aug.topLeftCorner(N, N) = A;
    Aug.block(0, N, N, n_held) = tm.Bheld;
    Aug.block(0, N + n_held, N, n_exo) = tm.Bexo;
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
    if (lay_.split_delay) {
      // u[k-d] over [fT, T): Gamma((1-f)T); u[k-d-1] over [0, fT): e^{A(1-f)T} Gamma(fT).
      Mat Au = Mat::Zero(N + nc, N + nc);
      Au.topLeftCorner(N, N) = A;
      Au.topRightCorner(N, nc) = tm.Bu;
      const Vec du = d.head(N + nc);
      const Mat E1 = expm_scaled(Au, du, (1.0 - f) * ts_);
      const Mat E2 = expm_scaled(Au, du, f * ts_);
      W.block(0, col_u_, N, nc) = E1.topRightCorner(N, nc);
      W.block(0, col_u_early_, N, nc) = E1.topLeftCorner(N, N) * E2.topRightCorner(N, nc);
    }
  }
}

// Outputs: sensors, actuators, monitored (coil currents are read directly);
// the RT state and work vectors.
void LinearPlant::set_up_outputs(const ModalSystem& sys) {
  const int n = lay_.n, nc = lay_.nc, N = lay_.n_states;
  c_out_ = Mat::Zero(lay_.n_outputs(), N);
  if (lay_.sensor_lag)
    c_out_.block(0, lay_.sensor_offset, nc, nc).setIdentity();
  else
    c_out_.block(0, 0, nc, n) = sys.sensor_disp;
  c_out_.block(nc, 0, nc, n) = sys.actuator_disp;
  if (lay_.nm > 0) c_out_.block(2 * nc, 0, lay_.nm, n) = sys.monitored_disp;

  x_ = Vec::Zero(N);
  w_ = Vec::Zero(n_col_);
  x_next_ = Vec::Zero(N);
  x_tmp_ = Vec::Zero(N);
  y_ = Vec::Zero(c_out_.rows());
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

void LinearPlant::land() noexcept {
  x_.setZero();
  w_.setZero();
  coil_held_.fill(0.0);
  if (y_.size() > 0) y_.setZero();
}

void LinearPlant::set_modal_state(const Vec& r, const Vec& r_dot) {
  if (r.size() != lay_.n || r_dot.size() != lay_.n) throw ConfigError("/state", "r and r' must have n_modes entries");
  x_.setZero();
  x_.head(lay_.n) = r;
  x_.segment(lay_.n, lay_.n) = r_dot;
  y_.noalias() = c_out_ * x_;
}

StepStatus LinearPlant::step(const PlantInput& in) noexcept {
  if (n_grid_ == 0) return StepStatus::kNotConfigured;
  if (!inputs_finite(in, lay_.nc)) return StepStatus::kNonFinite;

  StepStatus status = StepStatus::kOk;
  const double t = static_cast<double>(k_) * ts_;
  const double omega_mid = 0.5 * (in.speed_start_rad_s + in.speed_end_rad_s);

  // Input vector w = [x; u_late; u_early; steps; unbalance exo; sine exos].
  w_.head(lay_.n_states) = x_;
  for (int c = 0; c < lay_.nc; ++c) {
    w_(col_u_ + c) = in.current_A[static_cast<size_t>(c)];
    if (lay_.split_delay) w_(col_u_early_ + c) = in.previous_current_A[static_cast<size_t>(c)];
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
  const size_t block = static_cast<size_t>(lay_.n_states) * static_cast<size_t>(n_col_);
  using CMap = Eigen::Map<const Mat>;
  if (lookup_ == SpeedLookup::kNearest || n_grid_ == 1) {
    const auto g = static_cast<size_t>(std::lround(pos));
    const CMap W(table_.data() + block * g, lay_.n_states, n_col_);
    x_next_.noalias() = W * w_;
  } else {
    auto g = static_cast<size_t>(pos);
    if (g >= static_cast<size_t>(n_grid_ - 1)) g = static_cast<size_t>(n_grid_ - 2);
    const double alpha = pos - static_cast<double>(g);
    const CMap W0(table_.data() + block * g, lay_.n_states, n_col_);
    x_next_.noalias() = W0 * w_;
    if (alpha != 0.0) {  // on a grid speed (standstill, held speeds) one product is exact
      const CMap W1(table_.data() + block * (g + 1), lay_.n_states, n_col_);
      x_tmp_.noalias() = W1 * w_;
      x_next_ += alpha * (x_tmp_ - x_next_);
    }
  }
  x_.swap(x_next_);  // swaps the buffers, no allocation

  // Rotor angle: exact for a linear speed ramp; kept in [0, 2 pi).
  theta_ = advance_rotor_angle(theta_, omega_mid, ts_);
  speed_ = in.speed_end_rad_s;
  for (int c = 0; c < lay_.nc; ++c) coil_held_[static_cast<size_t>(c)] = in.current_A[static_cast<size_t>(c)];
  ++k_;
  y_.noalias() = c_out_ * x_;
  if (residual_) {
    // Quasi-static feedthrough of the forces at t_{k+1}^-.
    const Eigen::Index no = y_.size();
    for (int c = 0; c < lay_.nc; ++c) {
      const double i = lay_.amplifier_lag ? x_(lay_.coil_offset + c) : in.current_A[static_cast<size_t>(c)];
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
  begin_output(out, static_cast<double>(k_) * ts_, speed_, theta_);
  if (n_grid_ == 0) return;
  for (int c = 0; c < lay_.nc; ++c) {
    out.sensor_m[static_cast<size_t>(c)] = y_(c);
    out.actuator_m[static_cast<size_t>(c)] = y_(lay_.nc + c);
    out.coil_current_A[static_cast<size_t>(c)] = lay_.amplifier_lag ? x_(lay_.coil_offset + c) : coil_held_[static_cast<size_t>(c)];
  }
  for (int m = 0; m < lay_.nm; ++m) out.monitored_m[static_cast<size_t>(m)] = y_(2 * lay_.nc + m);
}

Eigen::Map<const Mat> LinearPlant::nearest_table_entry(double speed_rad_s) const {
  if (n_grid_ == 0) throw ConfigError("", "not configured");
  const double pos = std::clamp(speed_rad_s / grid_step_rad_s_, 0.0, static_cast<double>(n_grid_ - 1));
  const auto g = static_cast<size_t>(std::lround(pos));
  const size_t block = static_cast<size_t>(lay_.n_states) * static_cast<size_t>(n_col_);
  return Eigen::Map<const Mat>(table_.data() + block * g, lay_.n_states, n_col_);
}

LinearPlant::TickMap LinearPlant::tick_map(int g) const {
  if (n_grid_ == 0) throw ConfigError("", "not configured");
  if (g < 0 || g >= n_grid_) throw ConfigError("/speed", "grid index outside the speed table");
  const size_t block = static_cast<size_t>(lay_.n_states) * static_cast<size_t>(n_col_);
  TickMap m;
  m.w_data = table_.data() + block * static_cast<size_t>(g);
  m.n_states = lay_.n_states;
  m.n_cols = n_col_;
  m.layout = &lay_;
  m.col_u = col_u_;
  m.col_u_early = col_u_early_;
  m.col_step = col_step_;
  m.col_unb = col_unb_;
  m.col_sine = col_sine_;
  m.ts_s = ts_;
  m.speed_rad_s = g * grid_step_rad_s_;
  m.unbalance = unbalance_;
  m.residual = residual_;
  m.c_out = &c_out_;
  m.res_cur = &res_cur_;
  m.res_step = &res_step_;
  m.res_sine = &res_sine_;
  m.res_unb_re = &res_unb_re_;
  m.res_unb_im = &res_unb_im_;
  m.steps = &steps_;
  m.sines = &sines_;
  return m;
}

// Mirrors the lookup in step(): one product exactly when alpha is 0 (linear)
// or always (nearest, a one-entry table).
int LinearPlant::exact_grid_index(double speed_rad_s) const noexcept {
  if (n_grid_ == 0 || !(speed_rad_s >= 0) || !std::isfinite(speed_rad_s)) return -1;
  const double pos = speed_rad_s / grid_step_rad_s_;
  const double last = static_cast<double>(n_grid_ - 1);
  if (pos > last) return -1;
  if (lookup_ == SpeedLookup::kNearest || n_grid_ == 1) return static_cast<int>(std::lround(pos));
  auto g = static_cast<size_t>(pos);
  if (g >= static_cast<size_t>(n_grid_ - 1)) return -1;  // step() interpolates with alpha = 1 there
  return pos - static_cast<double>(g) == 0.0 ? static_cast<int>(g) : -1;
}

CMat LinearPlant::current_to_sensor_frf(double freq_hz, double speed_rad_s) const {
  const Eigen::Map<const Mat> W = nearest_table_entry(speed_rad_s);
  const cdouble z = std::exp(cdouble(0.0, 2 * kPi * freq_hz * ts_));
  CMat B = W.block(0, col_u_, lay_.n_states, lay_.nc).cast<cdouble>();
  if (lay_.split_delay) B += W.block(0, col_u_early_, lay_.n_states, lay_.nc).cast<cdouble>() / z;
  const CMat Zm = z * CMat::Identity(lay_.n_states, lay_.n_states) - W.leftCols(lay_.n_states).cast<cdouble>();
  CMat Cs = c_out_.topRows(lay_.nc).cast<cdouble>();
  CMat D = CMat::Zero(lay_.nc, lay_.nc);
  if (residual_) {  // feedthrough of the coil current at t_k^- (zero rows with a sensor lag)
    if (lay_.amplifier_lag)
      Cs.middleCols(lay_.coil_offset, lay_.nc) += res_cur_.topRows(lay_.nc).cast<cdouble>();
    else
      D = res_cur_.topRows(lay_.nc).cast<cdouble>() / z;
  }
  return Cs * Zm.partialPivLu().solve(B) + D;
}

DiscreteStateSpace LinearPlant::current_to_sensor_model(double speed_rad_s) const {
  const Eigen::Map<const Mat> W = nearest_table_entry(speed_rad_s);
  DiscreteStateSpace d;
  d.A = W.leftCols(lay_.n_states);
  d.B = W.block(0, col_u_, lay_.n_states, lay_.nc);
  d.C = c_out_.topRows(lay_.nc);
  d.D = Mat::Zero(lay_.nc, lay_.nc);
  d.ts_s = ts_;
  return d;
}

}  // namespace amb::plant
