#include "rt/io/sim_backend.hpp"

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/model/fem.hpp"
#include "rt/plant/modal_system.hpp"

namespace amb::io {

using loop::StepStatus;
static_assert(loop::kAxes == plant::kMaxChannels, "the plant's channels are the loop's axes");
static_assert(loop::kMonitoredChannels == plant::kMaxMonitored, "monitored channels differ");

SimBackend::SimBackend(const SimBackendConfig& c)
    : engine_(c.engine), speed_profile_(c.speed) {
  plant::validate(c.chain);
  plant::PlantOptions opt = c.plant;
  plant::apply_to_plant(c.chain, opt);
  ts_ = opt.ts_s;
  if (!(c.touchdown_gap_m >= 0.0)) throw ConfigError("/touchdown_gap_m", "must be >= 0");
  if (c.touchdown_gap_m > 0.0 && c.engine != SimBackendConfig::Engine::kLinear)
    throw ConfigError("/touchdown_gap_m", "touchdown bearings need the linear engine");
  touchdown_gap_m_ = c.touchdown_gap_m;
  delay_whole_ = plant::split_delay(c.chain.delay_s, ts_).whole;
  dac_limit_ = c.chain.dac_limit_A;
  noise_rms_ = c.chain.noise_rms_m;
  noise_ = plant::SensorNoise(c.chain.noise_rms_m, c.chain.noise_seed);
  adc_ = plant::Adc(c.chain.adc_bits, c.chain.adc_range_m);
  const model::FemModel nominal = model::assemble(c.rotor, c.extra_nodes_m);
  if (engine_ == SimBackendConfig::Engine::kLinear) {
    const model::FemModel truth = plant::scale_amb_gains(nominal, c.chain.kx_scale, c.chain.ki_scale);
    linear_.configure(plant::rotor_modal_system(truth, opt.cutoff_hz, true, c.static_correction), opt);
  } else {
    nonlinear_ = std::make_unique<plant::NonlinearPlant>();
    nonlinear_->configure(plant::rotor_modal_system(nominal, opt.cutoff_hz, false),
                          plant::rotor_magnet_laws(c.rotor, c.chain.kx_scale, c.chain.ki_scale), opt,
                          c.nonlinear);
  }
  speed_ = speed_profile_.follows_command() ? 0.0 : speed_profile_.at(0.0);
  truth_.speed_rad_s = speed_;
}

SimBackend::~SimBackend() = default;

void SimBackend::reset(std::uint64_t noise_seed) {
  if (engine_ != SimBackendConfig::Engine::kLinear)
    throw ConfigError("/engine", "reset() needs the linear engine (rebuild the nonlinear one instead)");
  linear_.reset();
  delay_.reset();
  noise_ = plant::SensorNoise(noise_rms_, noise_seed);
  k_ = 0;
  landed_ = false;
  command_zero_ = true;
  speed_command_ = 0.0;
  speed_ = speed_profile_.follows_command() ? 0.0 : speed_profile_.at(0.0);
  truth_ = plant::PlantOutput{};
  truth_.speed_rad_s = speed_;
}

CMat SimBackend::current_to_sensor_frf(double freq_hz, double speed_rad_s) const {
  if (engine_ != SimBackendConfig::Engine::kLinear)
    throw ConfigError("/engine", "the exact FRF is defined for the linear engine");
  const cdouble z = std::exp(cdouble(0.0, 2 * kPi * freq_hz * ts_));
  return linear_.current_to_sensor_frf(freq_hz, speed_rad_s) * std::pow(z, -delay_whole_);
}

int SimBackend::n_states() const noexcept {
  return engine_ == SimBackendConfig::Engine::kLinear ? linear_.n_states() : nonlinear_->n_states();
}

StepStatus SimBackend::read_sensors(double t_s, loop::SensorFrame& out) noexcept {
  if (!std::isfinite(t_s)) return StepStatus::kIoError;
  const auto target = static_cast<std::int64_t>(std::llround(t_s / ts_));
  if (target < k_) return StepStatus::kIoError;
  StepStatus status = StepStatus::kOk;
  plant::PlantInput in;
  while (k_ < target) {
    in.current_A = delay_.at(k_ - delay_whole_);
    in.previous_current_A = delay_.at(k_ - delay_whole_ - 1);
    in.speed_start_rad_s = speed_;
    const double t_end = static_cast<double>(k_ + 1) * ts_;
    in.speed_end_rad_s = speed_profile_.follows_command() ? speed_profile_.follow(speed_, speed_command_, ts_)
                                                          : speed_profile_.at(t_end);
    if (landed_ && command_zero_) {
      // Resting on the touchdown bearings: the state stays at rest, the shaft
      // keeps turning (the drive does not know).
      speed_ = in.speed_end_rad_s;
      ++k_;
      continue;
    }
    landed_ = false;
    const StepStatus s =
        engine_ == SimBackendConfig::Engine::kLinear ? linear_.step(in) : nonlinear_->step(in);
    if (control::is_error(s)) return StepStatus::kIoError;
    speed_ = in.speed_end_rad_s;
    ++k_;
  }
  if (engine_ == SimBackendConfig::Engine::kLinear)
    linear_.output(truth_);
  else
    nonlinear_->output(truth_);
  catch_on_touchdown_bearings();
  for (size_t c = 0; c < out.displacement_m.size(); ++c) {
    out.displacement_m[c] = adc_(truth_.sensor_m[c] + noise_());
    out.current_A[c] = truth_.coil_current_A[c];
  }
  for (size_t m = 0; m < out.monitored_m.size(); ++m) out.monitored_m[m] = truth_.monitored_m[m];
  out.speed_rad_s = speed_;
  return status;
}

void SimBackend::catch_on_touchdown_bearings() noexcept {
  if (touchdown_gap_m_ <= 0.0) return;
  bool contact = false;
  for (double x : truth_.sensor_m) contact = contact || !(std::abs(x) <= touchdown_gap_m_);
  if (!contact) return;
  linear_.land();
  delay_.reset();
  landed_ = true;
  ++landings_;
  const double speed = truth_.speed_rad_s;
  linear_.output(truth_);
  truth_.speed_rad_s = speed;
}

StepStatus SimBackend::write_currents(double t_s, const loop::CurrentFrame& in) noexcept {
  if (!std::isfinite(t_s)) return StepStatus::kIoError;
  std::array<double, plant::kMaxChannels> u{};
  for (size_t c = 0; c < u.size(); ++c) {
    if (!std::isfinite(in.current_A[c])) return StepStatus::kIoError;
    u[c] = in.current_A[c];
  }
  const bool clipped = plant::saturate(u, dac_limit_);
  command_zero_ = true;
  for (double v : u) command_zero_ = command_zero_ && v == 0.0;
  const auto m = static_cast<std::int64_t>(std::llround(t_s / ts_));
  delay_.write(m, u);
  if (std::isfinite(in.speed_command_rad_s)) speed_command_ = std::max(0.0, in.speed_command_rad_s);
  return clipped ? StepStatus::kSaturated : StepStatus::kOk;
}

}  // namespace amb::io
