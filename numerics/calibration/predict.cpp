#include "numerics/calibration/predict.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "numerics/design/interconnect.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/updating.hpp"
#include "rt/core/error.hpp"

namespace amb::calibration {

namespace {

template <class T>
const T* as(const Measurement& m) {
  return std::get_if<T>(&m.what);
}

// The model's rows/columns of a loop channel [A x, A y, B x, B y]: the design
// plant orders them per plane, [1x, 2x, 1y, 2y].
Eigen::Index design_channel(int loop_channel, Eigen::Index n_amb) {
  return (loop_channel % 2) * n_amb + loop_channel / 2;
}

std::vector<design::PidAxis> pid_at_ts(const Options& o) {
  std::vector<design::PidAxis> pid = o.pid;
  for (auto& p : pid) p.ts_s = o.loop.ts_s;
  return pid;
}

void predict_criticals(const model::FemModel& m, const std::vector<Measurement>& ms, const Options& o,
                       std::vector<Prediction>& out) {
  const double top = campbell_top_rpm(ms, o);
  const int n = std::max(3, static_cast<int>(std::ceil(top / o.campbell_step_rpm)) + 1);
  std::vector<double> speeds(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) speeds[static_cast<size_t>(k)] = top * k / (n - 1);
  const auto camp =
      design::rotor::closed_loop_campbell(m, o.loop, pid_at_ts(o), speeds, o.campbell_branches, o.basis_modes);
  for (size_t j = 0; j < ms.size(); ++j) {
    const auto* c = as<CriticalSpeed>(ms[j]);
    if (!c) continue;
    int seen = 0;
    for (const auto& cs : camp.critical_speeds)  // in speed order
      if (cs.whirl == c->whirl && ++seen == c->index) out[j] = {true, cs.speed_rpm};
  }
}

void predict_frf(const model::FemModel& m, const std::vector<Measurement>& ms, const Options& o,
                 std::vector<Prediction>& out) {
  const Eigen::Index na = static_cast<Eigen::Index>(m.amb_actuator_nodes.size());
  std::map<std::pair<double, FrfTransfer>, DiscreteStateSpace> systems;
  for (size_t j = 0; j < ms.size(); ++j) {
    const auto* f = as<FrfEntry>(ms[j]);
    if (!f) continue;
    for (int ch : {f->output, f->input})
      if (ch < 0 || ch >= 2 * na)
        throw ConfigError(ms[j].field, "channel " + std::to_string(ch) + " is not one of the loop's " +
                                           std::to_string(2 * na) + " [A x, A y, B x, B y]");
    const auto key = std::make_pair(f->speed_rpm, f->transfer);
    auto it = systems.find(key);
    if (it == systems.end()) {
      DiscreteStateSpace p = design::rotor::plant_at_speed(m, o.loop, rpm_to_rad_s(f->speed_rpm), o.basis_modes);
      if (f->transfer == FrfTransfer::kPidStabilised) {
        std::vector<design::PidAxis> axes = pid_at_ts(o);
        axes.insert(axes.end(), axes.begin(), axes.end());  // [1x, 2x, 1y, 2y]
        p = design::feedback(p, design::pid_realization(axes), -1);
      }
      it = systems.emplace(key, std::move(p)).first;
    }
    const Vec w = Vec::Constant(1, 2 * kPi * f->freq_hz);
    const CMat G = design::frequency_response(it->second, w).front();
    out[j] = {true, G(design_channel(f->output, na), design_channel(f->input, na))};
  }
}

void predict_ratios(const model::FemModel& m, const std::vector<Measurement>& ms, const Options& o,
                    std::vector<Prediction>& out) {
  const int planes = static_cast<int>(m.monitor_nodes.size());
  for (size_t j = 0; j < ms.size(); ++j) {
    const auto* a = as<AmplitudeRatio>(ms[j]);
    if (!a) continue;
    for (int p : {a->plane, a->reference_plane})
      if (p < 0 || p >= planes)
        throw ConfigError(ms[j].field, "monitor plane " + std::to_string(p) + " does not exist (the rotor has " +
                                           std::to_string(planes) + ")");
    model::Unbalance ub{0, 1e-5, 0.0};
    if (a->unbalance_position_m) {
      // At its true position (through the element's shape functions between nodes).
      (void)m.load_point(*a->unbalance_position_m, ms[j].field + "/unbalance_position_m");
      ub = model::Unbalance::at(*a->unbalance_position_m, 1e-5);
    } else if (!m.disk_nodes.empty()) {
      ub.node = m.disk_nodes.front();
    } else {
      throw ConfigError(ms[j].field + "/unbalance_position_m", "required: the rotor has no disk");
    }
    const auto u = design::rotor::closed_loop_unbalance_response(m, o.loop, pid_at_ts(o), {a->speed_rpm}, {ub},
                                                                 m.monitor_nodes);
    const auto& row = u.response.front();
    const double ref = row[static_cast<size_t>(a->reference_plane)].major_m;
    if (ref > 0) out[j] = {true, row[static_cast<size_t>(a->plane)].major_m / ref};
  }
}

}  // namespace

cdouble measured_value(const Measurement& m) {
  if (const auto* f = as<NaturalFrequency>(m)) return f->freq_hz;
  if (const auto* c = as<CriticalSpeed>(m)) return c->speed_rpm;
  if (const auto* g = as<FrfEntry>(m)) return g->value;
  return std::get<AmplitudeRatio>(m.what).ratio;
}

double campbell_top_rpm(const std::vector<Measurement>& ms, const Options& o) {
  if (o.campbell_max_rpm > 0) return o.campbell_max_rpm;
  double top = 0;
  for (const auto& m : ms)
    if (const auto* c = as<CriticalSpeed>(m)) top = std::max(top, 1.25 * c->speed_rpm);
  return top;
}

std::vector<Prediction> predict(const model::RotorDescription& rotor, const std::vector<Measurement>& ms,
                                const Options& o) {
  const model::FemModel m = model::assemble(rotor);
  std::vector<Prediction> out(ms.size());
  int max_mode = 0;
  bool criticals = false;
  for (const auto& x : ms) {
    if (const auto* f = as<NaturalFrequency>(x)) max_mode = std::max(max_mode, f->mode);
    criticals = criticals || as<CriticalSpeed>(x);
  }
  if (max_mode > 0) {
    const auto f = model::bending_frequencies_hz(m, o.boundary, max_mode);
    for (size_t j = 0; j < ms.size(); ++j)
      if (const auto* n = as<NaturalFrequency>(ms[j]); n && static_cast<size_t>(n->mode) <= f.size())
        out[j] = {true, f[static_cast<size_t>(n->mode - 1)]};
  }
  if (criticals) predict_criticals(m, ms, o, out);
  predict_frf(m, ms, o, out);
  predict_ratios(m, ms, o, out);
  return out;
}

}  // namespace amb::calibration
