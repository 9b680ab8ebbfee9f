// The simulated rig behind the loop's I/O seam.
//
// SimBackend owns a plant engine (the linear ZOH engine for the 10 kHz loop,
// or the CVODE engine as the nonlinear reference), the sensor/actuator chain
// (true gains, lags, transport delay, noise, ADC, DAC limit), the speed
// profile and the unbalance and force disturbances, and plays them as
// hardware would: the loop cannot tell it from the rig except by its
// perfection where the chain is configured ideal.
//
// Timing (rt/loop/io_backend.hpp): read_sensors(t) first integrates the plant
// from its current tick to the tick of t (t / T rounded to the nearest
// integer; skipped ticks after an overrun are integrated too, with the held
// command), then samples it. write_currents(t, u) clips u to the DAC limit and
// records it as the command written at tick t / T; with a transport delay
// tau = d T + f T the plant sees it from t + tau on (the ring buffer supplies
// u[k-d] and u[k-d-1], the engine splits the hold at f T). Going back in time
// is an error (kIoError); so is an engine failure.
//
// Sensor frame: displacement_m = ADC(sensor after its lag + noise), in the
// channel order A x, A y, B x, B y; monitored_m = the true displacements at
// the monitored planes (the rig's separate monitoring probes, noise-free);
// current_A = the coil currents (after the amplifier lag); speed_rad_s = the
// shaft speed.
//
// RT safety: with the linear engine both calls are noexcept and allocation-
// free (tested with the counting allocator). The nonlinear engine is for
// reference runs and as-fast-as-possible simulation (see nonlinear_plant.hpp).
#pragma once

#include <cstdint>
#include <memory>

#include "rt/loop/io_backend.hpp"
#include "numerics/model/rotor.hpp"
#include "rt/plant/linear_plant.hpp"
#include "rt/plant/nonlinear_plant.hpp"
#include "rt/plant/sensor_actuator.hpp"
#include "rt/plant/speed_profile.hpp"

namespace amb::io {

struct SimBackendConfig {
  enum class Engine : std::uint8_t { kLinear, kNonlinear } engine = Engine::kLinear;
  model::RotorDescription rotor;     ///< the nominal rotor (gains are corrected by `chain`)
  /// Further mesh nodes (model::assemble's extra_nodes_m): where an unbalance
  /// acts between the rotor's own nodes, so that it sits on a node of its own
  /// (plant.unbalance's nodes index this split mesh).
  std::vector<double> extra_nodes_m;
  plant::PlantOptions plant;         ///< ts, cutoff, speed table, unbalance, disturbances;
                                     ///< lag and delay fields are taken from `chain`
  plant::ChainConfig chain;
  plant::SpeedProfileConfig speed;
  plant::NonlinearOptions nonlinear;
  /// Linear engine: add the truncated modes' static residual compliance
  /// (rt/plant/modal_system.hpp). The nonlinear engine has none (its basis
  /// excludes -kx and the feedthrough would be an algebraic loop through the
  /// magnet law); for impulsive inputs the two then differ by ~1.5 % (test).
  bool static_correction = true;
  /// Touchdown bearings (linear engine): when a noise-free sensor-plane
  /// displacement exceeds this gap the rotor is caught and held at rest
  /// (LinearPlant::land()) for as long as the commanded currents are all zero;
  /// the first non-zero command lifts it off again. The linear model has no
  /// contact law and no gravity, so "at rest" is the bearing centre. 0: none
  /// (the plant then diverges freely, as before).
  double touchdown_gap_m = 0.0;
};

class SimBackend final : public loop::IoBackend {
 public:
  /// Assembles and configures everything; throws ConfigError / NumericError.
  explicit SimBackend(const SimBackendConfig& config);
  ~SimBackend() override;
  SimBackend(const SimBackend&) = delete;
  SimBackend& operator=(const SimBackend&) = delete;

  loop::StepStatus read_sensors(double t_s, loop::SensorFrame& out) noexcept override;
  loop::StepStatus write_currents(double t_s, const loop::CurrentFrame& in) noexcept override;

  /// Back to the state right after construction (plant at rest in its
  /// equilibrium, tick 0, empty delay line, speed profile from its start),
  /// with the sensor noise restarted from `noise_seed`: a campaign point run
  /// from here is reproducible whatever ran before. Not for the RT path.
  void reset(std::uint64_t noise_seed);

  /// The exact discrete FRF the loop sees from the current command written at
  /// tick k (channel j, before the DAC clip) to the sensor read at later ticks
  /// (channel i), at f Hz and the grid speed nearest speed_rad_s: the plant's
  /// ZOH map with its amplifier and sensor lags and the fractional delay
  /// split (LinearPlant::current_to_sensor_frf) times z^-d for the whole
  /// samples of the transport delay. Noise, ADC and DAC clip are not in it.
  /// Linear engine only (ConfigError otherwise). Allocates.
  [[nodiscard]] CMat current_to_sensor_frf(double freq_hz, double speed_rad_s = 0.0) const;

  /// Noise-free plant output at the last read.
  [[nodiscard]] const plant::PlantOutput& truth() const noexcept { return truth_; }
  [[nodiscard]] std::int64_t tick() const noexcept { return k_; }
  [[nodiscard]] int n_states() const noexcept;
  [[nodiscard]] double ts_s() const noexcept { return ts_; }
  [[nodiscard]] const plant::Adc& adc() const noexcept { return adc_; }
  /// Resting on the touchdown bearings (see SimBackendConfig::touchdown_gap_m).
  [[nodiscard]] bool landed() const noexcept { return landed_; }
  /// Times the touchdown bearings caught the rotor.
  [[nodiscard]] std::uint64_t landings() const noexcept { return landings_; }

 private:
  void catch_on_touchdown_bearings() noexcept;

  SimBackendConfig::Engine engine_;
  plant::LinearPlant linear_;
  std::unique_ptr<plant::NonlinearPlant> nonlinear_;
  plant::SpeedProfile speed_profile_;
  plant::DelayLine delay_;
  plant::SensorNoise noise_;
  plant::Adc adc_;
  double ts_ = 0, dac_limit_ = 0, speed_ = 0, speed_command_ = 0, noise_rms_ = 0, touchdown_gap_m_ = 0;
  bool landed_ = false, command_zero_ = true;
  std::uint64_t landings_ = 0;
  int delay_whole_ = 0;
  std::int64_t k_ = 0;
  plant::PlantOutput truth_{};
};

}  // namespace amb::io
