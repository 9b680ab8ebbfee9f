#include "numerics/design/rotor/rotor_plant.hpp"

#include <cmath>
#include <optional>
#include <string>

#include "rt/core/error.hpp"
#include "numerics/design/discretize.hpp"
#include "numerics/design/interconnect.hpp"

namespace amb::design::rotor {

namespace {
constexpr double kTwoPi = 2.0 * kPi;

void finite_positive(double v, const char* field) {
  if (!(v > 0) || !std::isfinite(v)) throw ConfigError(field, "must be a finite number > 0");
}
}  // namespace

void validate(const DigitalLoop& l) {
  finite_positive(l.ts_s, "/ts_s");
  if (!(l.computation_delay_samples >= 0) || !std::isfinite(l.computation_delay_samples) ||
      l.computation_delay_samples > 20)
    throw ConfigError("/computation_delay_samples", "must be in [0, 20] samples");
  finite_positive(l.amplifier_bandwidth_hz, "/amplifier_bandwidth_hz");
  finite_positive(l.sensor_bandwidth_hz, "/sensor_bandwidth_hz");
  if (l.pade_order < 1 || l.pade_order > 8) throw ConfigError("/pade_order", "must be in 1..8");
}

StateSpace pade_delay(double tau, int n) {
  if (n < 1 || n > 8) throw ConfigError("/pade_order", "must be in 1..8");
  if (!(tau >= 0) || !std::isfinite(tau)) throw ConfigError("/delay_s", "must be >= 0");
  StateSpace ss;
  if (tau == 0.0) {
    ss.A = Mat::Zero(0, 0);
    ss.B = Mat::Zero(0, 1);
    ss.C = Mat::Zero(1, 0);
    ss.D = Mat::Ones(1, 1);
    return ss;
  }
  // e^{-p} ~ P(-p)/P(p), P(p) = sum c_k p^k, c_k = (2n-k)! n! / ((2n)! k! (n-k)!),
  // realised in the normalised variable p = s tau (well scaled), then
  // A = A_p / tau, B = B_p / tau.
  std::vector<double> c(static_cast<size_t>(n + 1));
  auto fact = [](int k) {
    double f = 1;
    for (int i = 2; i <= k; ++i) f *= i;
    return f;
  };
  for (int k = 0; k <= n; ++k)
    c[static_cast<size_t>(k)] = fact(2 * n - k) * fact(n) / (fact(2 * n) * fact(k) * fact(n - k));
  const double lead = c[static_cast<size_t>(n)];
  const double d0 = (n % 2 == 0) ? 1.0 : -1.0;
  Mat A = Mat::Zero(n, n), B = Mat::Zero(n, 1), C = Mat::Zero(1, n);
  for (int k = 0; k + 1 < n; ++k) A(k, k + 1) = 1.0;
  for (int k = 0; k < n; ++k) {
    const double a = c[static_cast<size_t>(k)] / lead;                      // denominator, monic
    const double num = c[static_cast<size_t>(k)] * ((k % 2) ? -1.0 : 1.0) / lead;  // numerator / lead
    A(n - 1, k) = -a;
    C(0, k) = num - d0 * a;
  }
  B(n - 1, 0) = 1.0;
  ss.A = A / tau;
  ss.B = B / tau;
  ss.C = C;
  ss.D = Mat::Constant(1, 1, d0);
  return ss;
}

StateSpace first_order_lag(double bw_hz, Eigen::Index n) {
  const double w = kTwoPi * bw_hz;
  StateSpace ss;
  ss.A = -w * Mat::Identity(n, n);
  ss.B = w * Mat::Identity(n, n);
  ss.C = Mat::Identity(n, n);
  ss.D = Mat::Zero(n, n);
  return ss;
}

StateSpace pid_continuous(const PidAxis& p) {
  validate(p);
  // kp + ki/s + kd s wf/(s + wf) = kp + kd wf + ki/s - kd wf^2/(s + wf).
  const double wf = kTwoPi * p.derivative_cutoff_hz;
  StateSpace ss;
  ss.A = Mat::Zero(2, 2);
  ss.A(1, 1) = -wf;
  ss.B = Mat::Ones(2, 1);
  ss.C = Mat(1, 2);
  ss.C << p.ki, -p.kd * wf * wf;
  ss.D = Mat::Constant(1, 1, p.kp + p.kd * wf);
  // The measurement filters' continuous prototypes before it (controllable
  // canonical form of (n2 s^2 + n1 s + n0) / (s^2 + d1 s + d0)).
  StateSpace f = static_gain(Mat::Identity(1, 1));
  for (const auto& spec : p.filters) {
    const control::ContinuousBiquad c = control::continuous_biquad(spec);
    StateSpace b;
    b.A = Mat(2, 2);
    b.A << 0.0, 1.0, -c.d0, -c.d1;
    b.B = Mat(2, 1);
    b.B << 0.0, 1.0;
    b.C = Mat(1, 2);
    b.C << c.n0 - c.n2 * c.d0, c.n1 - c.n2 * c.d1;
    b.D = Mat::Constant(1, 1, c.n2);
    f = series(f, b);
  }
  return p.filters.empty() ? ss : series(f, ss);
}

StateSpace pid_continuous(const std::vector<PidAxis>& axes) {
  if (axes.empty()) throw ConfigError("/pid", "at least one axis");
  StateSpace all = pid_continuous(axes[0]);
  for (size_t i = 1; i < axes.size(); ++i) all = append(all, pid_continuous(axes[i]));
  return all;
}

namespace {

// Command -> delay -> amplifier -> rotor (currents) -> sensor, for `n` channels;
// the rotor is given with exactly n current inputs and n sensor outputs. An
// element left out is a unit gain (no states).
StateSpace chain(const StateSpace& rotor, const DigitalLoop& l, Eigen::Index n, bool with_delay,
                 const LoopElements& e = {}) {
  const Mat I = Mat::Identity(n, n);
  StateSpace front = e.amplifier_lag ? first_order_lag(l.amplifier_bandwidth_hz, n) : static_gain(I);
  if (with_delay) {
    const double tau = (l.computation_delay_samples + 0.5) * l.ts_s;
    StateSpace d = pade_delay(tau, l.pade_order);
    StateSpace dn = d;
    for (Eigen::Index i = 1; i < n; ++i) dn = append(dn, d);
    front = series(dn, front);
  }
  return series(series(front, rotor), e.sensor_lag ? first_order_lag(l.sensor_bandwidth_hz, n) : static_gain(I));
}

StateSpace current_to_sensor(const model::PlaneModel& pm) {
  StateSpace s;
  const Eigen::Index na = pm.n_current_inputs;
  s.A = pm.ss.A;
  s.B = pm.ss.B.leftCols(na);
  s.C = pm.ss.C.topRows(na);
  s.D = pm.ss.D.topLeftCorner(na, na);
  return s;
}

}  // namespace

PlanePlant plane_plant(const model::FemModel& m, const DigitalLoop& l, const model::PlaneModelOptions& o) {
  validate(l);
  PlanePlant p;
  p.rotor = model::plane_modal_model(m, o);
  const StateSpace r = current_to_sensor(p.rotor);
  const Eigen::Index na = p.rotor.n_current_inputs;
  p.continuous = chain(r, l, na, true);
  // Exact: hold + fractional delay at the input of amplifier-rotor-sensor.
  p.discrete = c2d_zoh_delay(chain(r, l, na, false), l.ts_s, l.computation_delay_samples * l.ts_s);
  for (Eigen::Index i = 0; i < na; ++i) {
    p.continuous.input_names.push_back("i_cmd_amb" + std::to_string(i + 1));
    p.continuous.output_names.push_back("y_sensor" + std::to_string(i + 1));
  }
  p.discrete.input_names = p.continuous.input_names;
  p.discrete.output_names = p.continuous.output_names;
  return p;
}

StabilisedPlant pid_stabilised(const PlanePlant& p, const std::vector<PidAxis>& pid) {
  if (static_cast<Eigen::Index>(pid.size()) != p.continuous.n_inputs())
    throw ConfigError("/pid", "needs one PID per AMB (" + std::to_string(p.continuous.n_inputs()) + ")");
  StabilisedPlant s;
  s.continuous = feedback(p.continuous, pid_continuous(pid), -1);
  s.discrete = feedback(p.discrete, pid_realization(pid), -1);
  s.continuous.input_names = p.continuous.input_names;
  s.continuous.output_names = p.continuous.output_names;
  s.discrete.input_names = p.discrete.input_names;
  s.discrete.output_names = p.discrete.output_names;
  return s;
}

namespace {

// The rotor in a pseudo-modal basis at speed, current commands [x..., y...]
// -> sensor displacements [x..., y...] (first-order form, gyroscopics at w).
struct ProjectedRotor {
  Mat T, Mr, Kr, Cr, Gr, Bq, Cq;
  Eigen::LLT<Mat> llt;

  // Tabulated supports (bearings) read at coefficient_frequency_rad_s; the
  // basis is then taken from that stiffness.
  ProjectedRotor(const model::FemModel& m, int basis_modes, double coefficient_frequency_rad_s = 0.0) {
    const auto b = model::Boundary::kAmbLevitated;
    const Mat K = m.K(b, coefficient_frequency_rad_s);
    T = m.frequency_dependent() ? model::basis_of_stiffness(m, K, basis_modes) : model::pseudo_modal_basis(m, b, basis_modes);
    Mr = T.transpose() * m.M * T;
    Kr = T.transpose() * K * T;
    Cr = T.transpose() * m.C(b, coefficient_frequency_rad_s) * T;
    Gr = T.transpose() * m.G * T;
    llt.compute(Mr);
    Bq = T.transpose() * m.amb_current_input();
    Cq = m.displacement_output(m.amb_sensor_nodes) * T;
  }

  [[nodiscard]] StateSpace at(double w) const {
    const Eigen::Index nb = T.cols(), ni = Bq.cols(), no = Cq.rows();
    StateSpace r;
    r.A = Mat::Zero(2 * nb, 2 * nb);
    r.A.topRightCorner(nb, nb).setIdentity();
    r.A.bottomLeftCorner(nb, nb) = -llt.solve(Kr);
    r.A.bottomRightCorner(nb, nb) = -llt.solve(Cr + w * Gr);
    r.B = Mat::Zero(2 * nb, ni);
    r.B.bottomRows(nb) = llt.solve(Bq);
    r.C = Mat::Zero(no, 2 * nb);
    r.C.leftCols(nb) = Cq;
    r.D = Mat::Zero(no, ni);
    return r;
  }
};

}  // namespace

std::vector<DiscreteStateSpace> plants_at_speeds(const model::FemModel& m, const DigitalLoop& l,
                                                 const std::vector<double>& omegas_rad_s, int basis_modes) {
  validate(l);
  const Eigen::Index na = static_cast<Eigen::Index>(m.amb_actuator_nodes.size());
  const ProjectedRotor shared(m, basis_modes);
  std::vector<DiscreteStateSpace> out;
  for (double w : omegas_rad_s) {
    if (!std::isfinite(w) || w < 0) throw ConfigError("/speed", "must be finite and >= 0");
    // Tabulated bearings: the rotor assembled at this speed (its own basis).
    const StateSpace rotor = m.frequency_dependent() ? ProjectedRotor(m, basis_modes, w).at(w) : shared.at(w);
    DiscreteStateSpace p =
        c2d_zoh_delay(chain(rotor, l, 2 * na, false), l.ts_s, l.computation_delay_samples * l.ts_s);
    for (const char* plane : {"x", "y"}) {
      for (Eigen::Index i = 0; i < na; ++i) {
        p.input_names.push_back("i_cmd_amb" + std::to_string(i + 1) + plane);
        p.output_names.push_back("y_sensor" + std::to_string(i + 1) + plane);
      }
    }
    out.push_back(std::move(p));
  }
  return out;
}

DiscreteStateSpace plant_at_speed(const model::FemModel& m, const DigitalLoop& l, double omega_rad_s,
                                  int basis_modes) {
  return plants_at_speeds(m, l, {omega_rad_s}, basis_modes).front();
}

namespace {

// The closed-loop modes that are the rotor's: those a force on the rotor
// excites and its displacement shows. With V the right eigenvectors and
// W = V^-1 (so w_j v_j = 1 and the product is free of eigenvector scaling),
// mode j's participation is |w_j B_f| |T v_j|: B_f the rotor's force input
// (r' rows, Mr^-1 T'), T v_j its displacement. A mode of the controller that
// the loop cancels (a filter whose zeros sit on its poles, repeated on four
// axes) has a participation at rounding level; it is neither a branch nor a
// critical speed. 1e-6 of the largest: a physical mode's residue scales as
// |phi|^2 / omega, at most 1e2 apart over the modes a Campbell diagram shows.
std::vector<model::DampedMode> rotor_modes(const model::FemModel& m, const ProjectedRotor& rotor,
                                           const Eigen::EigenSolver<Mat>& es, Eigen::Index n_front) {
  const Eigen::Index nb = rotor.T.cols();
  const Eigen::MatrixXcd& V = es.eigenvectors();
  const Eigen::MatrixXcd W = V.partialPivLu().inverse();
  const Eigen::MatrixXcd force_in = rotor.llt.solve(rotor.T.transpose()).cast<cdouble>();
  std::vector<double> part(static_cast<size_t>(V.cols()), 0.0);
  double largest = 0;
  for (Eigen::Index j = 0; j < V.cols(); ++j) {
    if (es.eigenvalues()(j).imag() <= 0) continue;
    const double obs = (rotor.T.cast<cdouble>() * V.col(j).segment(n_front, nb)).norm();
    const double ctrl = (W.row(j).segment(n_front + nb, nb) * force_in).norm();
    part[static_cast<size_t>(j)] = obs * ctrl;
    largest = std::max(largest, obs * ctrl);
  }
  std::vector<model::DampedMode> modes;
  for (Eigen::Index j = 0; j < V.cols(); ++j) {
    if (es.eigenvalues()(j).imag() <= 0 || part[static_cast<size_t>(j)] < 1e-6 * largest) continue;
    modes.push_back(model::make_mode(m, es.eigenvalues()(j), rotor.T.cast<cdouble>() * V.col(j).segment(n_front, nb)));
  }
  return modes;
}

}  // namespace

model::CampbellResult closed_loop_campbell(const model::FemModel& m, const DigitalLoop& l,
                                           const std::vector<PidAxis>& pid, const std::vector<double>& speeds_rpm,
                                           int n_branches, int basis_modes, const LoopElements& elements) {
  validate(l);
  const Eigen::Index na = static_cast<Eigen::Index>(m.amb_actuator_nodes.size());
  if (static_cast<Eigen::Index>(pid.size()) != na)
    throw ConfigError("/pid", "needs one PID per AMB (" + std::to_string(na) + ")");
  const ProjectedRotor rotor(m, basis_modes > 0 ? basis_modes : 2 * m.n_nodes());
  std::vector<PidAxis> axes = pid;
  axes.insert(axes.end(), pid.begin(), pid.end());  // [1x, 2x, 1y, 2y]
  const StateSpace C = pid_continuous(axes);
  // State offset of the rotor inside chain(): delays then amplifiers.
  const Eigen::Index n_front = (elements.delay ? 2 * na * l.pade_order : 0) + (elements.amplifier_lag ? 2 * na : 0);
  return model::track_campbell(speeds_rpm, n_branches, [&](double w) {
    // Tabulated bearings read at the rotor speed: the rotor assembled there.
    std::optional<ProjectedRotor> assembled_here;
    if (m.frequency_dependent()) assembled_here.emplace(m, basis_modes > 0 ? basis_modes : 2 * m.n_nodes(), w);
    const ProjectedRotor& here = assembled_here ? *assembled_here : rotor;
    const StateSpace loop = feedback(chain(here.at(w), l, 2 * na, elements.delay, elements), C, -1);
    Eigen::EigenSolver<Mat> es(loop.A, true);
    if (es.info() != Eigen::Success) throw NumericError("closed_loop_campbell: eigensolver failed");
    return rotor_modes(m, here, es, n_front);
  });
}

namespace {

// The PID of design::PidAxis at s (continuous, as pid_continuous).
cdouble pid_at(const PidAxis& p, cdouble s) {
  const double wf = kTwoPi * p.derivative_cutoff_hz;
  cdouble filters = 1.0;
  for (const auto& spec : p.filters) {
    const control::ContinuousBiquad c = control::continuous_biquad(spec);
    filters *= (c.n2 * s * s + c.n1 * s + c.n0) / (s * s + c.d1 * s + c.d0);
  }
  return filters * (p.kp + p.ki / s + p.kd * s * wf / (s + wf));
}

cdouble lag_at(double bandwidth_hz, cdouble s) { return kTwoPi * bandwidth_hz / (s + kTwoPi * bandwidth_hz); }

}  // namespace

model::UnbalanceResponse closed_loop_unbalance_response(const model::FemModel& m, const DigitalLoop& l,
                                                        const std::vector<PidAxis>& pid,
                                                        const std::vector<double>& speeds_rpm,
                                                        const std::vector<model::Unbalance>& unb,
                                                        const std::vector<int>& nodes) {
  validate(l);
  const Eigen::Index na = static_cast<Eigen::Index>(m.amb_actuator_nodes.size());
  if (static_cast<Eigen::Index>(pid.size()) != na)
    throw ConfigError("/pid", "needs one PID per AMB (" + std::to_string(na) + ")");
  for (const auto& p : pid) validate(p);
  // The open-loop response of the levitated rotor to the unbalance and to the
  // AMB currents, then the loop closed on the sensors: Z Q = F + B u, u = -H Cs Q.
  const auto b = model::Boundary::kAmbLevitated;
  const Mat B = m.amb_current_input(), Cs = m.displacement_output(m.amb_sensor_nodes);
  const double tau = (l.computation_delay_samples + 0.5) * l.ts_s;
  model::UnbalanceResponse r;
  r.speeds_rpm = speeds_rpm;
  r.nodes = nodes;
  for (double rpm : speeds_rpm) {
    if (!(rpm > 0) || !std::isfinite(rpm)) throw ConfigError("/speed_rpm", "must be a finite speed > 0");
    const double w = rpm_to_rad_s(rpm);
    const Mat K = m.K(b, w), C = m.C(b, w);  // tabulated bearings at the response frequency
    const cdouble s(0.0, w);
    const cdouble chain = lag_at(l.amplifier_bandwidth_hz, s) * lag_at(l.sensor_bandwidth_hz, s) * std::exp(-s * tau);
    CVec h(2 * na);
    for (Eigen::Index k = 0; k < 2 * na; ++k) h(k) = chain * pid_at(pid[static_cast<size_t>(k % na)], s);
    CMat Z = (K - w * w * m.M).cast<cdouble>() + s * (C + w * m.G).cast<cdouble>();
    Z += B.cast<cdouble>() * h.asDiagonal() * Cs.cast<cdouble>();
    const CVec Q = Z.partialPivLu().solve(model::unbalance_force(m, unb, w));
    std::vector<model::OrbitResponse> row;
    for (int n : nodes) row.push_back(model::orbit(Q(m.dof_x(n)), Q(m.dof_y(n))));
    r.response.push_back(std::move(row));
  }
  return r;
}

DigitalLoop paper_rig_loop() { return DigitalLoop{}; }

std::vector<PidAxis> paper_rig_pid() {
  // Tuned on the updated paper rig (docs/PAPER_RIG.md, "Default PID"): a
  // stable discrete loop with the delays, ISO 14839-3 zones A and C, and the
  // closed-loop Campbell ordering of the paper's Fig. 9 (1st bending, then
  // two close bearing modes). Derivative filter discretised by Tustin (the RT
  // PID runs the same recursion, rt/control/pid.hpp tustin_derivative): with
  // backward Euler the 4th bending mode's sensitivity peak rises from 4.3
  // (zone C) to 8.1 (zone D).
  PidAxis p;
  p.kp = 1.25e4;
  p.ki = 1.0e5;
  p.kd = 16.0;
  p.derivative_cutoff_hz = 2000.0;
  p.output_limit = 2.0;
  p.ts_s = 1e-4;
  p.derivative = DerivativeDiscretization::kTustin;
  return {p, p};
}

}  // namespace amb::design::rotor
