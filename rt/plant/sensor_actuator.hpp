// The sensor/actuator chain: what makes the simulated rig behave like
// hardware rather than like the design model.
//
// Why separate: the rig a controller meets is never the model it was designed
// on. The chain is configured on its own (ChainConfig), independently of any
// design model, and holds the rig's own truth:
//  - true AMB gains as scale factors on the nominal model (kx_scale,
//    ki_scale; e.g. the FRF-validation rig: kx +12 %, ki -7 %). They are
//    applied when the plant is built (scale_amb_gains for the linear engine,
//    rotor_magnet_laws for the nonlinear one), because they are plant physics;
//  - first-order amplifier bandwidth (current command -> coil current) and
//    first-order sensor bandwidth: integrated exactly as plant states (see
//    rt/plant/plant_types.hpp), the chain only passes them on;
//  - a pure transport delay tau = d T + f T (d integer, 0 <= f < 1): the
//    integer part is the ring buffer of held commands below (DelayLine), the
//    fraction is the exact split of the hold inside the plant's ZOH
//    integration (the engine integrates u[k-d-1] over [0, fT) and u[k-d] over
//    [fT, T)). So the delay is exact for any fraction, not a Pade
//    approximation;
//  - DAC saturation of the current command (+- current limit), applied before
//    the delay (the DAC clips what the controller writes);
//  - sensor noise (Gaussian, seeded std::mt19937_64, rms in metres), added to
//    the sensor signal, then ADC quantisation (mid-tread, `adc_bits` over
//    [-range, +range), codes clamped at the ends).
// Everything here is RT-safe: fixed-size storage, no allocation after
// construction, noexcept.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "rt/core/error.hpp"
#include "rt/plant/plant_types.hpp"

namespace amb::plant {

struct ChainConfig {
  double kx_scale = 1.0;               ///< true kx / nominal kx
  double ki_scale = 1.0;               ///< true ki / nominal ki
  double amplifier_bandwidth_hz = 0.0; ///< 0 = ideal amplifier
  double sensor_bandwidth_hz = 0.0;    ///< 0 = ideal sensor
  double delay_s = 0.0;                ///< pure transport delay of the current command
  double noise_rms_m = 0.0;            ///< Gaussian sensor noise
  std::uint64_t noise_seed = 1;
  int adc_bits = 0;                    ///< 0 = no quantisation
  double adc_range_m = 0.5e-3;         ///< ADC full scale: [-range, +range)
  double dac_limit_A = std::numeric_limits<double>::infinity();  ///< |command| clip
};

/// Largest integer delay the ring buffer supports, in samples.
inline constexpr int kMaxDelaySamples = 64;

/// Integer and fractional parts of a delay in samples. Fractions within 1e-9
/// of a whole sample are rounded to it.
struct DelaySplit {
  int whole = 0;
  double fraction = 0.0;
};
inline DelaySplit split_delay(double delay_s, double ts_s) {
  if (!(delay_s >= 0) || !std::isfinite(delay_s)) throw ConfigError("/delay_s", "must be >= 0");
  const double s = delay_s / ts_s;
  double whole = std::floor(s);
  double frac = s - whole;
  if (frac > 1.0 - 1e-9) {
    whole += 1.0;
    frac = 0.0;
  } else if (frac < 1e-9) {
    frac = 0.0;
  }
  if (whole > kMaxDelaySamples) throw ConfigError("/delay_s", "more than 64 samples of delay");
  return {static_cast<int>(whole), frac};
}

inline void validate(const ChainConfig& c) {
  if (!(c.kx_scale > 0) || !std::isfinite(c.kx_scale)) throw ConfigError("/kx_scale", "must be > 0");
  if (!(c.ki_scale > 0) || !std::isfinite(c.ki_scale)) throw ConfigError("/ki_scale", "must be > 0");
  if (!(c.amplifier_bandwidth_hz >= 0)) throw ConfigError("/amplifier_bandwidth_hz", "must be >= 0");
  if (!(c.sensor_bandwidth_hz >= 0)) throw ConfigError("/sensor_bandwidth_hz", "must be >= 0");
  if (!(c.noise_rms_m >= 0) || !std::isfinite(c.noise_rms_m)) throw ConfigError("/noise_rms_m", "must be >= 0");
  if (c.adc_bits < 0 || c.adc_bits > 32) throw ConfigError("/adc_bits", "must be in [0, 32]");
  if (c.adc_bits > 0 && !(c.adc_range_m > 0)) throw ConfigError("/adc_range_m", "must be > 0");
  if (!(c.dac_limit_A > 0)) throw ConfigError("/dac_limit_A", "must be > 0");
}

/// Copies the chain's plant-side settings into the engine options.
inline void apply_to_plant(const ChainConfig& c, PlantOptions& o) {
  o.amplifier_bandwidth_hz = c.amplifier_bandwidth_hz;
  o.sensor_bandwidth_hz = c.sensor_bandwidth_hz;
  o.input_delay_fraction = split_delay(c.delay_s, o.ts_s).fraction;
}

/// DAC: clip each channel to +-limit. Returns true if any channel clipped.
inline bool saturate(std::array<double, kMaxChannels>& u, double limit_A) noexcept {
  bool clipped = false;
  for (double& v : u) {
    if (v > limit_A) {
      v = limit_A;
      clipped = true;
    } else if (v < -limit_A) {
      v = -limit_A;
      clipped = true;
    }
  }
  return clipped;
}

/// ADC, mid-tread: q = 2 range / 2^bits, code = round(x / q) clamped to
/// [-2^(bits-1), 2^(bits-1) - 1], value = code q. bits = 0: identity.
/// Non-finite input returns itself (the loop's sensor interlock sees it).
class Adc {
 public:
  Adc() = default;
  Adc(int bits, double range) : bits_(bits) {
    if (bits > 0) {
      step_ = 2.0 * range / std::ldexp(1.0, bits);
      code_max_ = std::ldexp(1.0, bits - 1) - 1.0;
    }
  }
  [[nodiscard]] double step() const noexcept { return step_; }
  /// The integer code of x (bits > 0, finite x).
  [[nodiscard]] double code(double x) const noexcept {
    const double c = std::nearbyint(x / step_);
    return std::min(std::max(c, -code_max_ - 1.0), code_max_);
  }
  [[nodiscard]] double operator()(double x) const noexcept {
    if (bits_ == 0 || !std::isfinite(x)) return x;
    return code(x) * step_;
  }

 private:
  int bits_ = 0;
  double step_ = 0.0, code_max_ = 0.0;
};

/// Seeded Gaussian noise, one draw per call.
class SensorNoise {
 public:
  SensorNoise() = default;
  SensorNoise(double rms, std::uint64_t seed) : rms_(rms), rng_(seed), dist_(0.0, 1.0) {}
  double operator()() noexcept { return rms_ > 0 ? rms_ * dist_(rng_) : 0.0; }
  void reseed(std::uint64_t seed) noexcept {
    rng_.seed(seed);
    dist_.reset();
  }

 private:
  double rms_ = 0.0;
  std::mt19937_64 rng_{1};
  std::normal_distribution<double> dist_{0.0, 1.0};
};

/// Ring buffer of the commands written at tick indices m (ZOH: a tick without
/// a write holds the previous command). at(m) is the command in force from
/// tick m on; before the first write it is zero.
class DelayLine {
 public:
  void reset() noexcept {
    count_ = 0;
    head_ = 0;
  }
  /// Record the command written at tick m (m must not decrease; a repeated m
  /// overwrites).
  void write(std::int64_t m, const std::array<double, kMaxChannels>& u) noexcept {
    if (count_ > 0 && entries_[head_].tick == m) {
      entries_[head_].u = u;
      return;
    }
    head_ = (head_ + 1) % kCap;
    entries_[head_] = {m, u};
    if (count_ < kCap) ++count_;
  }
  /// Command in force at tick m: the latest write at or before m.
  [[nodiscard]] std::array<double, kMaxChannels> at(std::int64_t m) const noexcept {
    for (int j = 0, i = head_; j < count_; ++j, i = (i + kCap - 1) % kCap)
      if (entries_[static_cast<size_t>(i)].tick <= m) return entries_[static_cast<size_t>(i)].u;
    if (count_ == kCap) return entries_[static_cast<size_t>((head_ + 1) % kCap)].u;  // older than kept: oldest
    return {};
  }

 private:
  struct Entry {
    std::int64_t tick = 0;
    std::array<double, kMaxChannels> u{};
  };
  static constexpr int kCap = kMaxDelaySamples + 4;
  std::array<Entry, kCap> entries_{};
  int head_ = 0, count_ = 0;
};

}  // namespace amb::plant
