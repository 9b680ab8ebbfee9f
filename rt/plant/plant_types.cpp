#include "rt/plant/plant_types.hpp"

#include <cmath>
#include <string>

#include "rt/core/error.hpp"

namespace amb::plant {

void validate(const PlantOptions& o, const ModalSystem& sys) {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!finite_pos(o.ts_s)) throw ConfigError("/ts_s", "must be > 0");
  if (!finite_pos(o.cutoff_hz)) throw ConfigError("/cutoff_hz", "must be > 0");
  if (!(std::isfinite(o.max_speed_rpm) && o.max_speed_rpm >= 0))
    throw ConfigError("/max_speed_rpm", "must be >= 0");
  if (!finite_pos(o.speed_resolution_rpm)) throw ConfigError("/speed_resolution_rpm", "must be > 0");
  if (o.max_speed_rpm / o.speed_resolution_rpm > 1e5)
    throw ConfigError("/speed_resolution_rpm", "more than 1e5 grid speeds");
  if (!(std::isfinite(o.amplifier_bandwidth_hz) && o.amplifier_bandwidth_hz >= 0))
    throw ConfigError("/amplifier_bandwidth_hz", "must be >= 0 (0 = ideal)");
  if (!(std::isfinite(o.sensor_bandwidth_hz) && o.sensor_bandwidth_hz >= 0))
    throw ConfigError("/sensor_bandwidth_hz", "must be >= 0 (0 = ideal)");
  if (!(o.input_delay_fraction >= 0 && o.input_delay_fraction < 1))
    throw ConfigError("/input_delay_fraction", "must be in [0, 1)");
  for (size_t i = 0; i < o.unbalance.size(); ++i) {
    const auto& u = o.unbalance[i];
    const std::string f = "/unbalance/" + std::to_string(i);
    if (u.node < 0 || u.node >= sys.n_nodes()) throw ConfigError(f + "/node", "no such node");
    if (!std::isfinite(u.mass_eccentricity_kg_m)) throw ConfigError(f + "/mass_eccentricity_kg_m", "must be finite");
    if (!std::isfinite(u.phase_rad)) throw ConfigError(f + "/phase_rad", "must be finite");
  }
  for (size_t i = 0; i < o.disturbances.size(); ++i) {
    const auto& d = o.disturbances[i];
    const std::string f = "/disturbances/" + std::to_string(i);
    if (d.node < 0 || d.node >= sys.n_nodes()) throw ConfigError(f + "/node", "no such node");
    if (!std::isfinite(d.amplitude_n)) throw ConfigError(f + "/amplitude_n", "must be finite");
    if (!std::isfinite(d.t_on_s)) throw ConfigError(f + "/t_on_s", "must be finite");
    if (d.kind == ForceDisturbance::Kind::kSine) {
      if (!(std::isfinite(d.frequency_hz) && d.frequency_hz >= 0))
        throw ConfigError(f + "/frequency_hz", "must be >= 0");
      if (!std::isfinite(d.phase_rad)) throw ConfigError(f + "/phase_rad", "must be finite");
    }
  }
}

}  // namespace amb::plant
