#include "numerics/design/rotor/controller.hpp"

#include "rt/core/error.hpp"
#include "numerics/design/interconnect.hpp"

namespace amb::design::rotor {

DiscreteStateSpace controller_realization(const Controller& c, Eigen::Index channels) {
  std::optional<DiscreteStateSpace> pid;
  if (!c.pid.empty()) {
    std::vector<PidAxis> axes;
    for (Eigen::Index k = 0; k < channels; ++k) axes.push_back(c.pid[static_cast<size_t>(k) % c.pid.size()]);
    pid = pid_realization(axes);
  }
  if (c.state_space) {
    if (c.state_space->n_inputs() != channels || c.state_space->n_outputs() != channels)
      throw ConfigError("/controller/state_space", "must map " + std::to_string(channels) + " sensors to " +
                                                       std::to_string(channels) + " currents");
    return pid ? parallel(*pid, *c.state_space) : *c.state_space;
  }
  return *pid;
}

DiscreteStateSpace plane_to_loop_layout(const DiscreteStateSpace& p) {
  if (p.n_inputs() != 2 || p.n_outputs() != 2)
    throw ConfigError("/controller/state_space", "a plane controller maps 2 sensors to 2 currents");
  const Eigen::Index n = p.n_states();
  DiscreteStateSpace s;
  s.ts_s = p.ts_s;
  s.A = Mat::Zero(2 * n, 2 * n);
  s.B = Mat::Zero(2 * n, 4);
  s.C = Mat::Zero(4, 2 * n);
  s.D = Mat::Zero(4, 4);
  const int ch[2][2] = {{0, 2}, {1, 3}};  // plane x: A x, B x; plane y: A y, B y
  for (int plane = 0; plane < 2; ++plane) {
    const Eigen::Index o = plane * n;
    s.A.block(o, o, n, n) = p.A;
    for (int a = 0; a < 2; ++a) {
      s.B.block(o, ch[plane][a], n, 1) = p.B.col(a);
      s.C.block(ch[plane][a], o, 1, n) = p.C.row(a);
      for (int b = 0; b < 2; ++b) s.D(ch[plane][a], ch[plane][b]) = p.D(a, b);
    }
  }
  return s;
}

namespace {

// The design PID's data as the RT PID's configuration: the same recursion
// (numerics/design/pid.hpp), per loop channel.
control::PidConfig rt_pid(const std::vector<PidAxis>& pid, double ts) {
  if (pid.size() != 2) throw ConfigError("/controller/pid", "the rig has two AMBs: give two PIDs (or one for both)");
  control::PidConfig c;
  c.ts_s = ts;
  for (int axis = 0; axis < 4; ++axis) {
    const auto& p = pid[static_cast<size_t>(axis / 2)];  // A x, A y -> AMB 1; B x, B y -> AMB 2
    auto& a = c.axis[static_cast<size_t>(axis)];
    a.kp_A_per_m = p.kp;
    a.ki_A_per_m_s = p.ki;
    a.kd_A_s_per_m = p.kd;
    a.derivative_cutoff_hz = p.derivative_cutoff_hz;
    a.u_min_A = -p.output_limit;
    a.u_max_A = p.output_limit;
    a.tustin_derivative = p.derivative == DerivativeDiscretization::kTustin;
    if (p.filters.size() > a.filters.size())
      throw ConfigError("/controller/pid/" + std::to_string(axis / 2) + "/filters",
                        "at most " + std::to_string(control::kMaxFilters) + " filter sections");
    a.n_filters = static_cast<int>(p.filters.size());
    for (size_t j = 0; j < p.filters.size(); ++j) a.filters[j] = p.filters[j];
  }
  return c;
}

}  // namespace

std::unique_ptr<control::Controller> rt_controller(const Controller& f, std::uint32_t id) {
  std::vector<PidAxis> pid = f.pid;
  if (pid.size() == 1) pid.push_back(pid.front());
  const auto cfg = rt_pid(pid, f.ts_s);
  if (!f.state_space) return std::make_unique<control::Controller>(control::make_pid_controller(id, cfg));
  control::OutputLimits lim;
  for (int i = 0; i < 4; ++i) {
    lim.u_min_A[i] = cfg.axis[static_cast<size_t>(i)].u_min_A;
    lim.u_max_A[i] = cfg.axis[static_cast<size_t>(i)].u_max_A;
  }
  DiscreteStateSpace ss = f.state_space->n_inputs() == 2 ? plane_to_loop_layout(*f.state_space) : *f.state_space;
  ss.ts_s = f.ts_s;
  // Controllers are in the design convention y -> v with u = -v; the RT
  // state-space block outputs the current itself (u = C x + D y).
  ss.C = -ss.C;
  ss.D = -ss.D;
  return std::make_unique<control::Controller>(control::make_parallel_controller(id, cfg, ss, lim));
}

Controller pid_part(const Controller& c) {
  Controller pid = c;
  pid.kind = "pid";
  pid.state_space.reset();
  return pid;
}

}  // namespace amb::design::rotor
