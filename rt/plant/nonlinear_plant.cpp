#include "rt/plant/nonlinear_plant.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "rt/core/error.hpp"

namespace amb::plant {

namespace {

constexpr int kMaxSwitched = 8;

// C callbacks: nothing may propagate out of them.
extern "C" int nl_rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  try {
    return static_cast<NonlinearPlant*>(user)->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  } catch (...) {
    return -1;
  }
}

extern "C" int nl_jac(realtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix J, void* user, N_Vector /*t1*/,
                      N_Vector /*t2*/, N_Vector /*t3*/) {
  try {
    return static_cast<NonlinearPlant*>(user)->jacobian(t, N_VGetArrayPointer(y), SUNDenseMatrix_Data(J));
  } catch (...) {
    return -1;
  }
}

void check(int flag, const char* what) {
  if (flag < 0) throw NumericError(std::string("NonlinearPlant: ") + what + " failed, flag " + std::to_string(flag));
}

}  // namespace

std::vector<model::AmbLinearisation> rotor_magnet_laws(const model::RotorDescription& rotor, double kx_scale,
                                                       double ki_scale) {
  if (!(kx_scale > 0) || !std::isfinite(kx_scale)) throw ConfigError("/kx_scale", "must be > 0");
  if (!(ki_scale > 0) || !std::isfinite(ki_scale)) throw ConfigError("/ki_scale", "must be > 0");
  std::vector<model::AmbLinearisation> laws;
  for (size_t a = 0; a < rotor.ambs.size(); ++a) {
    const auto& amb = rotor.ambs[a];
    if (!amb.magnet) throw ConfigError("/ambs/" + std::to_string(a) + "/magnet", "the nonlinear plant needs magnet geometry");
    model::AmbLinearisation lin = model::linearise(*amb.magnet);
    const double g0 = lin.nominal_gap_m * ki_scale / kx_scale;
    const double ki = lin.ki_n_a * ki_scale;
    lin.nominal_gap_m = g0;
    lin.k_force_n_m2_a2 = ki * g0 * g0 / (4.0 * lin.bias_current_a);
    lin.ki_n_a = ki;
    lin.kx_n_m = lin.kx_n_m * kx_scale;
    laws.push_back(lin);  // x
    laws.push_back(lin);  // y
  }
  return laws;
}

NonlinearPlant::~NonlinearPlant() { destroy(); }

void NonlinearPlant::destroy() noexcept {
  if (cvode_ != nullptr) CVodeFree(&cvode_);
  if (ls_ != nullptr) SUNLinSolFree(static_cast<SUNLinearSolver>(ls_));
  if (A_ != nullptr) SUNMatDestroy(static_cast<SUNMatrix>(A_));
  if (y_ != nullptr) N_VDestroy(static_cast<N_Vector>(y_));
  if (abstol_ != nullptr) N_VDestroy(static_cast<N_Vector>(abstol_));
  if (ctx_ != nullptr) {
    auto c = static_cast<SUNContext>(ctx_);
    SUNContext_Free(&c);
  }
  cvode_ = ls_ = A_ = y_ = abstol_ = ctx_ = nullptr;
}

void NonlinearPlant::configure(const ModalSystem& sys, const std::vector<model::AmbLinearisation>& magnets,
                               const PlantOptions& o, const NonlinearOptions& nl) {
  const PlantLayout layout = plant_layout(sys, o);
  if (!magnets.empty() && static_cast<int>(magnets.size()) != sys.n_channels())
    throw ConfigError("/magnets", "one magnet law per channel (or none for the linear law)");
  for (size_t c = 0; c < magnets.size(); ++c)
    if (!(magnets[c].nominal_gap_m > 0) || !(magnets[c].k_force_n_m2_a2 > 0))
      throw ConfigError("/magnets/" + std::to_string(c), "needs gap > 0 and force constant > 0");
  if (!(nl.rtol > 0) || !(nl.atol_m > 0)) throw ConfigError("/rtol", "tolerances must be > 0");
  destroy();
  sys_ = sys;
  magnets_ = magnets;
  lay_ = layout;
  f_ = o.input_delay_fraction;
  ts_ = o.ts_s;
  wa_ = 2 * kPi * o.amplifier_bandwidth_hz;
  ws_ = 2 * kPi * o.sensor_bandwidth_hz;
  store_model(sys, o);
  create_cvode(sys, nl);
  reset();
}

// M^-1 applied to everything the right-hand side uses; the switched forces;
// the work vectors.
void NonlinearPlant::store_model(const ModalSystem& sys, const PlantOptions& o) {
  const int n = lay_.n;
  minv_ = sys.M.llt().solve(Mat::Identity(n, n));
  minv_k_ = minv_ * sys.K;
  minv_c_ = minv_ * sys.C;
  minv_g_ = minv_ * sys.G;
  minv_at_ = minv_ * sys.actuator_disp.transpose();
  const CVec q = unbalance_shape(sys.force_x, sys.force_y, o.unbalance);
  q_re_ = minv_ * q.real();
  q_im_ = minv_ * q.imag();
  split_disturbances(o.disturbances, steps_, sines_);
  step_shapes_.clear();
  sine_shapes_.clear();
  for (const auto& d : steps_) step_shapes_.push_back(minv_ * force_shape(sys.force_x, sys.force_y, d));
  for (const auto& d : sines_) sine_shapes_.push_back(minv_ * force_shape(sys.force_x, sys.force_y, d));
  if (steps_.size() > kMaxSwitched || sines_.size() > kMaxSwitched)
    throw ConfigError("/disturbances", "at most 8 steps and 8 sines");
  xa_ = Vec::Zero(lay_.nc);
  fa_ = Vec::Zero(lay_.nc);
  gen_ = Vec::Zero(n);
  acc_ = Vec::Zero(n);
  tmpn_ = Vec::Zero(n);
  backup_ = Vec::Zero(lay_.n_states);
}

// The context, state and tolerance vectors, the BDF/Adams solver with the
// dense linear solver and the analytic Jacobian, and a warm-up solve.
void NonlinearPlant::create_cvode(const ModalSystem& sys, const NonlinearOptions& nl) {
  const int n_state = lay_.n_states, n = lay_.n;
  SUNContext ctx = nullptr;
  check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
  ctx_ = ctx;
  N_Vector y = N_VNew_Serial(n_state, ctx);
  N_Vector at = N_VNew_Serial(n_state, ctx);
  y_ = y;
  abstol_ = at;
  if (y == nullptr || at == nullptr) throw NumericError("NonlinearPlant: N_VNew_Serial failed");
  N_VConst(0.0, y);
  const double wmax = max_modal_frequency_rad_s(sys);
  double* a = N_VGetArrayPointer(at);
  for (int j = 0; j < n_state; ++j) a[j] = nl.atol_m;
  for (int j = n; j < 2 * n; ++j) a[j] = nl.atol_m * wmax;
  if (lay_.amplifier_lag)
    for (int j = lay_.coil_offset; j < lay_.coil_offset + lay_.nc; ++j) a[j] = 1e-12;
  cvode_ = CVodeCreate(nl.method == NonlinearOptions::Method::kBdf ? CV_BDF : CV_ADAMS, ctx);
  if (cvode_ == nullptr) throw NumericError("NonlinearPlant: CVodeCreate failed");
  check(CVodeInit(cvode_, nl_rhs, 0.0, y), "CVodeInit");
  check(CVodeSVtolerances(cvode_, nl.rtol, at), "CVodeSVtolerances");
  check(CVodeSetUserData(cvode_, this), "CVodeSetUserData");
  check(CVodeSetMaxNumSteps(cvode_, nl.max_steps_per_segment), "CVodeSetMaxNumSteps");
  check(CVodeSetMaxHnilWarns(cvode_, -1), "CVodeSetMaxHnilWarns");  // never print from step()
  SUNMatrix A = SUNDenseMatrix(n_state, n_state, ctx);
  A_ = A;
  SUNLinearSolver ls = SUNLinSol_Dense(y, A, ctx);
  ls_ = ls;
  if (A == nullptr || ls == nullptr) throw NumericError("NonlinearPlant: dense solver set-up failed");
  check(CVodeSetLinearSolver(cvode_, ls, A), "CVodeSetLinearSolver");
  check(CVodeSetJacFn(cvode_, nl_jac), "CVodeSetJacFn");
  // CVODE allocates some work space lazily on its first solve; do that here,
  // with one short integration of the rest state, so step() never allocates.
  seg_t0_ = 0;
  seg_u_.fill(0.0);
  step_on_.fill(false);
  sine_on_.fill(false);
  check(CVodeSetStopTime(cvode_, 1e-3 * ts_), "CVodeSetStopTime");
  realtype tret = 0;
  check(CVode(cvode_, 1e-3 * ts_, y, &tret, CV_NORMAL), "CVode (warm-up)");
}

void NonlinearPlant::reset() noexcept {
  k_ = 0;
  theta_ = 0;
  speed_ = 0;
  coil_held_.fill(0.0);
  if (y_ != nullptr) N_VConst(0.0, static_cast<N_Vector>(y_));
}

void NonlinearPlant::set_modal_state(const Vec& r, const Vec& r_dot) {
  if (r.size() != lay_.n || r_dot.size() != lay_.n) throw ConfigError("/state", "r and r' must have n_modes entries");
  Eigen::Map<Vec> y(N_VGetArrayPointer(static_cast<N_Vector>(y_)), lay_.n_states);
  y.setZero();
  y.head(lay_.n) = r;
  y.segment(lay_.n, lay_.n) = r_dot;  // lag states zero, as in LinearPlant
}

double NonlinearPlant::force(int c, double x, double i) const noexcept {
  if (magnets_.empty()) return sys_.ki_n_a(c) * i;
  return model::magnet_force(magnets_[static_cast<size_t>(c)], x, i);
}

int NonlinearPlant::rhs(double t, const double* yp, double* dp) noexcept {
  const int n = lay_.n, nc = lay_.nc;
  const Eigen::Map<const Vec> y(yp, lay_.n_states);
  Eigen::Map<Vec> dy(dp, lay_.n_states);
  const double tau = t - seg_t0_;
  const double omega = seg_w0_ + seg_alpha_ * tau;
  const double theta = seg_theta0_ + seg_w0_ * tau + 0.5 * seg_alpha_ * tau * tau;
  const auto r = y.head(n);
  const auto v = y.segment(n, n);
  xa_.noalias() = sys_.actuator_disp * r;
  for (int c = 0; c < nc; ++c) {
    const double i = lay_.amplifier_lag ? y(lay_.coil_offset + c) : seg_u_[static_cast<size_t>(c)];
    fa_(c) = force(c, xa_(c), i);
  }
  acc_.noalias() = minv_at_ * fa_;
  acc_.noalias() -= minv_k_ * r;
  acc_.noalias() -= minv_c_ * v;
  tmpn_.noalias() = minv_g_ * v;
  acc_ -= omega * tmpn_;
  if (q_re_.size() > 0) {
    const double w2 = omega * omega;
    acc_ += (w2 * std::cos(theta)) * q_re_ - (w2 * std::sin(theta)) * q_im_;
  }
  for (size_t j = 0; j < steps_.size(); ++j)
    if (step_on_[j]) acc_ += steps_[j].amplitude_n * step_shapes_[j];
  for (size_t j = 0; j < sines_.size(); ++j)
    if (sine_on_[j])
      acc_ += (sines_[j].amplitude_n * std::cos(2 * kPi * sines_[j].frequency_hz * t + sines_[j].phase_rad)) *
              sine_shapes_[j];
  dy.head(n) = v;
  dy.segment(n, n) = acc_;
  int off = lay_.coil_offset;
  if (lay_.amplifier_lag) {
    for (int c = 0; c < nc; ++c) dy(off + c) = wa_ * (seg_u_[static_cast<size_t>(c)] - y(off + c));
    off += nc;
  }
  if (lay_.sensor_lag) {
    xa_.noalias() = sys_.sensor_disp * r;
    for (int c = 0; c < nc; ++c) dy(off + c) = ws_ * (xa_(c) - y(off + c));
  }
  return dy.allFinite() ? 0 : 1;  // 1: recoverable, CVODE retries with a smaller step
}

int NonlinearPlant::jacobian(double t, const double* yp, double* Jp) noexcept {
  const int n = lay_.n, nc = lay_.nc;
  const Eigen::Map<const Vec> y(yp, lay_.n_states);
  Eigen::Map<Mat> J(Jp, lay_.n_states, lay_.n_states);
  const double omega = seg_w0_ + seg_alpha_ * (t - seg_t0_);
  J.setZero();
  J.block(0, n, n, n).setIdentity();
  J.block(n, 0, n, n) = -minv_k_;
  J.block(n, n, n, n) = -minv_c_ - omega * minv_g_;
  xa_.noalias() = sys_.actuator_disp * y.head(n);
  for (int c = 0; c < nc; ++c) {
    const double i = lay_.amplifier_lag ? y(lay_.coil_offset + c) : seg_u_[static_cast<size_t>(c)];
    double dfdx = 0, dfdi = sys_.ki_n_a(c);
    if (!magnets_.empty()) {
      const auto& m = magnets_[static_cast<size_t>(c)];
      const double gm = m.nominal_gap_m - xa_(c), gp = m.nominal_gap_m + xa_(c);
      const double ip = m.bias_current_a + i, im = m.bias_current_a - i;
      dfdx = 2 * m.k_force_n_m2_a2 * (ip * ip / (gm * gm * gm) + im * im / (gp * gp * gp));
      dfdi = 2 * m.k_force_n_m2_a2 * (ip / (gm * gm) + im / (gp * gp));
    }
    // d acc / d r += M^-1 a_c' dfdx a_c ; d acc / d i_c = M^-1 a_c' dfdi
    if (dfdx != 0)
      for (int col = 0; col < n; ++col) {
        const double s = dfdx * sys_.actuator_disp(c, col);
        for (int row = 0; row < n; ++row) J(n + row, col) += s * minv_at_(row, c);
      }
    if (lay_.amplifier_lag) J.block(n, lay_.coil_offset + c, n, 1) = dfdi * minv_at_.col(c);
  }
  int off = lay_.coil_offset;
  if (lay_.amplifier_lag) {
    for (int c = 0; c < nc; ++c) J(off + c, off + c) = -wa_;
    off += nc;
  }
  if (lay_.sensor_lag) {
    J.block(off, 0, nc, n) = ws_ * sys_.sensor_disp;
    for (int c = 0; c < nc; ++c) J(off + c, off + c) = -ws_;
  }
  return J.allFinite() ? 0 : -1;
}

StepStatus NonlinearPlant::step(const PlantInput& in) noexcept {
  if (cvode_ == nullptr) return StepStatus::kNotConfigured;
  if (!inputs_finite(in, lay_.nc)) return StepStatus::kNonFinite;
  auto y = static_cast<N_Vector>(y_);
  Eigen::Map<Vec> ymap(N_VGetArrayPointer(y), lay_.n_states);
  backup_ = ymap;

  const double t0 = static_cast<double>(k_) * ts_;
  for (size_t j = 0; j < steps_.size(); ++j) step_on_[j] = t0 >= steps_[j].t_on_s - 1e-12 * ts_;
  for (size_t j = 0; j < sines_.size(); ++j) sine_on_[j] = t0 >= sines_[j].t_on_s - 1e-12 * ts_;
  seg_t0_ = t0;
  seg_theta0_ = theta_;
  seg_w0_ = in.speed_start_rad_s;
  seg_alpha_ = (in.speed_end_rad_s - in.speed_start_rad_s) / ts_;

  auto integrate = [&](double ta, double tb, const std::array<double, kMaxChannels>& u) -> bool {
    seg_u_ = u;
    if (CVodeReInit(cvode_, ta, y) < 0) return false;
    if (CVodeSetStopTime(cvode_, tb) < 0) return false;
    realtype tret = ta;
    const int flag = CVode(cvode_, tb, y, &tret, CV_NORMAL);
    return flag >= 0 && std::abs(tret - tb) <= 1e-12 * std::max(1.0, std::abs(tb));
  };
  const double t1 = t0 + ts_;
  bool ok = true;
  if (lay_.split_delay) {
    const double ts = t0 + f_ * ts_;
    ok = integrate(t0, ts, in.previous_current_A) && integrate(ts, t1, in.current_A);
  } else {
    ok = integrate(t0, t1, in.current_A);
  }
  if (!ok || !ymap.allFinite()) {
    ymap = backup_;
    return StepStatus::kNonFinite;
  }
  const double omega_mid = 0.5 * (in.speed_start_rad_s + in.speed_end_rad_s);
  theta_ = advance_rotor_angle(theta_, omega_mid, ts_);
  speed_ = in.speed_end_rad_s;
  coil_held_ = in.current_A;
  ++k_;
  return StepStatus::kOk;
}

void NonlinearPlant::output(PlantOutput& out) const noexcept {
  begin_output(out, static_cast<double>(k_) * ts_, speed_, theta_);
  if (cvode_ == nullptr) return;
  const Eigen::Map<const Vec> y(N_VGetArrayPointer(static_cast<N_Vector>(y_)), lay_.n_states);
  const auto r = y.head(lay_.n);
  for (int c = 0; c < lay_.nc; ++c) {
    out.sensor_m[static_cast<size_t>(c)] = lay_.sensor_lag ? y(lay_.n_states - lay_.nc + c) : sys_.sensor_disp.row(c).dot(r);
    out.actuator_m[static_cast<size_t>(c)] = sys_.actuator_disp.row(c).dot(r);
    out.coil_current_A[static_cast<size_t>(c)] = lay_.amplifier_lag ? y(lay_.coil_offset + c) : coil_held_[static_cast<size_t>(c)];
  }
  for (int m = 0; m < lay_.nm; ++m) out.monitored_m[static_cast<size_t>(m)] = sys_.monitored_disp.row(m).dot(r);
}

long NonlinearPlant::cvode_steps() const noexcept {
  long n = 0;
  if (cvode_ != nullptr) CVodeGetNumSteps(cvode_, &n);
  return n;
}

std::array<double, kMaxChannels> NonlinearPlant::actuator_forces() const noexcept {
  std::array<double, kMaxChannels> f{};
  if (cvode_ == nullptr) return f;
  const Eigen::Map<const Vec> y(N_VGetArrayPointer(static_cast<N_Vector>(y_)), lay_.n_states);
  for (int c = 0; c < lay_.nc; ++c) {
    const double x = sys_.actuator_disp.row(c).dot(y.head(lay_.n));
    const double i = lay_.amplifier_lag ? y(lay_.coil_offset + c) : coil_held_[static_cast<size_t>(c)];
    f[static_cast<size_t>(c)] = force(c, x, i);
  }
  return f;
}

}  // namespace amb::plant
