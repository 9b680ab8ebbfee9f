#include "rt/io/sim_batch.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "numerics/model/fem.hpp"
#include "rt/core/error.hpp"
#include "rt/plant/modal_system.hpp"

namespace amb::io {

using loop::StepStatus;

// One lane: SimBackend's chain (DAC clip, delay line, noise, ADC) around the
// shared plant's lane.
class SimBatch::Lane final : public loop::IoBackend {
 public:
  Lane(SimBatch& batch, int index, const SimBackendConfig& c, int n_channels, int n_monitored)
      : batch_(batch), index_(index), nc_(n_channels), nm_(n_monitored), follows_command_(c.speed.source == plant::SpeedProfileConfig::Source::kCommand),
        dac_limit_(c.chain.dac_limit_A), noise_rms_(c.chain.noise_rms_m),
        noise_(c.chain.noise_rms_m, c.chain.noise_seed), adc_(c.chain.adc_bits, c.chain.adc_range_m) {}

  void reset(std::uint64_t seed) {
    delay_.reset();
    noise_ = plant::SensorNoise(noise_rms_, seed);
    noise_next_ = noise_buffer_.size();
  }

  // The noise of the next reading: the generator's next draw, as SimBackend
  // takes it, drawn kNoiseBlock at a time (the same sequence; a tight loop
  // of draws overlaps their log and sqrt latencies, interleaved with the
  // loop's tick it does not).
  double next_noise() noexcept {
    if (noise_next_ == noise_buffer_.size()) {
      for (double& v : noise_buffer_) v = noise_();
      noise_next_ = 0;
    }
    return noise_buffer_[noise_next_++];
  }

  StepStatus read_sensors(double t_s, loop::SensorFrame& out) noexcept override {
    if (!std::isfinite(t_s) || std::llround(t_s / batch_.ts_) != batch_.k_) {
      batch_.broken_ = true;
      return StepStatus::kIoError;
    }
    const plant::ModalPlant& p = batch_.modal_;
    const int nc = nc_;
    for (int c = 0; c < static_cast<int>(out.displacement_m.size()); ++c) {
      const auto i = static_cast<size_t>(c);
      const double x = c < nc ? p.sensor(index_, c) : 0.0;
      out.displacement_m[i] = adc_(x + next_noise());
      out.current_A[i] = c < nc ? p.coil_current(index_, c) : 0.0;
    }
    const int nm = nm_;
    for (int m = 0; m < static_cast<int>(out.monitored_m.size()); ++m)
      out.monitored_m[static_cast<size_t>(m)] = m < nm ? p.monitored(index_, m) : 0.0;
    out.speed_rad_s = batch_.speed_;
    return StepStatus::kOk;
  }

  StepStatus write_currents(double t_s, const loop::CurrentFrame& in) noexcept override {
    if (!std::isfinite(t_s)) return StepStatus::kIoError;
    std::array<double, plant::kMaxChannels> u{};
    for (size_t c = 0; c < u.size(); ++c) {
      if (!std::isfinite(in.current_A[c])) return StepStatus::kIoError;
      u[c] = in.current_A[c];
    }
    const bool clipped = plant::saturate(u, dac_limit_);
    delay_.write(std::llround(t_s / batch_.ts_), u);
    if (follows_command_ && std::isfinite(in.speed_command_rad_s) &&
        std::max(0.0, in.speed_command_rad_s) != batch_.speed_) {
      batch_.broken_ = true;  // the drive would leave the batch's speed
      return StepStatus::kIoError;
    }
    return clipped ? StepStatus::kSaturated : StepStatus::kOk;
  }

  void load_commands(std::int64_t k, int delay_whole) noexcept {
    batch_.modal_.set_current(index_, delay_.at(k - delay_whole), delay_.at(k - delay_whole - 1));
  }

 private:
  SimBatch& batch_;
  int index_, nc_, nm_;
  bool follows_command_;
  double dac_limit_, noise_rms_;
  plant::DelayLine delay_;
  plant::SensorNoise noise_;
  static constexpr std::size_t kNoiseBlock = 1024;
  std::array<double, kNoiseBlock> noise_buffer_{};
  std::size_t noise_next_ = kNoiseBlock;
  plant::Adc adc_;
};

bool SimBatch::supports(const SimBackendConfig& c, std::string* why) {
  auto no = [&](const char* reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  if (c.engine != SimBackendConfig::Engine::kLinear) return no("the batched rig needs the linear engine");
  if (c.touchdown_gap_m != 0.0) return no("the batched rig has no touchdown bearings");
  if (c.speed.source == plant::SpeedProfileConfig::Source::kProfile)
    for (const auto& p : c.speed.points)
      if (p.speed_rad_s != c.speed.points.front().speed_rad_s) return no("the batched rig runs at a constant speed");
  return true;
}

SimBatch::SimBatch(const SimBackendConfig& c, int lanes, plant::KernelIsa isa) {
  std::string why;
  if (!supports(c, &why)) throw ConfigError("/engine", why);
  if (lanes < 1) throw ConfigError("/lanes", "must be >= 1");
  plant::validate(c.chain);
  plant::PlantOptions opt = c.plant;
  plant::apply_to_plant(c.chain, opt);
  ts_ = opt.ts_s;
  delay_whole_ = plant::split_delay(c.chain.delay_s, ts_).whole;
  const plant::SpeedProfile profile(c.speed);
  speed_ = profile.follows_command() ? 0.0 : profile.at(0.0);
  const model::FemModel truth = plant::scale_amb_gains(model::assemble(c.rotor, c.extra_nodes_m), c.chain.kx_scale, c.chain.ki_scale);
  dense_.configure(plant::rotor_modal_system(truth, opt.cutoff_hz, true, c.static_correction), opt);
  modal_.configure(dense_, speed_, lanes, isa);
  const plant::PlantLayout& lay = *dense_.tick_map(0).layout;
  for (int b = 0; b < lanes; ++b) lanes_.push_back(std::make_unique<Lane>(*this, b, c, lay.nc, lay.nm));
}

SimBatch::~SimBatch() = default;

void SimBatch::reset(std::span<const std::uint64_t> seeds) {
  if (seeds.size() != lanes_.size()) throw ConfigError("/seeds", "one noise seed per lane");
  modal_.reset();
  for (size_t b = 0; b < lanes_.size(); ++b) lanes_[b]->reset(seeds[b]);
  k_ = 0;
  broken_ = false;
}

loop::IoBackend& SimBatch::lane(int b) noexcept { return *lanes_[static_cast<size_t>(b)]; }

StepStatus SimBatch::advance() noexcept {
  if (broken_) return StepStatus::kIoError;
  for (auto& l : lanes_) l->load_commands(k_, delay_whole_);
  if (control::is_error(modal_.step())) return StepStatus::kIoError;
  ++k_;
  return StepStatus::kOk;
}

}  // namespace amb::io
