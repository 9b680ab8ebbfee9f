// May this controller run on the rig now? The activation check of a
// controller swap, judged on the running RigProfile.
//
// What it checks, and why each part is there:
//  - Closed-loop stability of the discrete loop (u = -K(z) y) with the
//    two-plane plant at speed (design::rotor::plant_at_speed: gyroscopics,
//    amplifier and sensor lags, hold and the profile's computation delay) at
//    the current speed and on a grid over the whole speed range the rig may
//    reach: gyroscopics split forward and backward whirl, so a controller
//    stable at rest can be unstable at 8,000 rpm.
//  - Loop-at-a-time margins and ISO 14839-3 sensitivity peaks per channel
//    (AMB 1 x, AMB 2 x, AMB 1 y, AMB 2 y) at the current speed (and, with
//    margins_at_top_speed, also at the top of the range, the worst of the
//    two per channel). They cost most of the check (about 1 s on a quiet
//    2-core machine, mostly frequency-response evaluations of the ~70-state
//    two-plane plant in the peak and crossover refinement), hence one speed
//    by default; stability, the part gyroscopics can break, covers the range.
//  - The loop's measured timing (hardware only, i.e. deadline pacing): the
//    smallest delay margin must exceed the observed p99.9 wake latency plus
//    the p99.9 compute time, because that much extra delay the loop really
//    adds now and then. On a simulated rig paced by computed ticks the host's
//    lateness is not in the rig's physics; the timing is reported, not used.
// Decisions: refuse (unstable anywhere, zone D, delay margin below the
// timing), needs an operator override (zone C, or a delay margin below the
// configured floor), accept. An override (with a reason, logged) turns
// "needs override" into "accepted with override". It turns a refusal into an
// acceptance only where the policy allows it (refusals_overridable: ambd
// allows it while the loop's trial window is on, which then is the net
// under the swap: a model can be wrong, and the lab may know better; the
// loop falls back to the previous controller before a touchdown).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/rig_profile.hpp"
#include "rt/core/types.hpp"
#include "numerics/design/rotor/controller.hpp"

namespace amb::app {

struct ActivationPolicy {
  double delay_margin_floor_s = 2e-4;  ///< below: needs an override (2 samples at 10 kHz)
  int speed_points = 11;               ///< grid 0 .. max_speed_rpm for stability
  int check_grid = 1000;               ///< frequency points of margins / sensitivity (narrow bending peaks)
  bool refusals_overridable = false;   ///< an override may accept a refused controller
  bool margins_at_top_speed = false;   ///< margins and zones also at max_speed_rpm (doubles the cost)
};

/// The loop's timing measured so far (LoopStats histograms), seconds.
struct LoopTiming {
  bool deadline_paced = false;  ///< hardware: late ticks hold the current (they are physics)
  double wake_latency_p999_s = 0.0;
  double compute_p999_s = 0.0;
};

struct ChannelReport {
  std::string name;  ///< "AMB 1 x", ...
  double sensitivity_peak = 0.0, sensitivity_freq_hz = 0.0;
  char zone = 'D';
  double delay_margin_s = 0.0, phase_margin_deg = 0.0, gain_margin = 0.0;
  double at_speed_rpm = 0.0;  ///< the speed of the worst values above
};

struct SpeedReport {
  double speed_rpm = 0.0;
  bool stable = false;
  double max_pole_modulus = 0.0;
  CVec unstable_poles;
};

enum class Decision : std::uint8_t { kAccept, kAcceptWithOverride, kNeedsOverride, kRefuse };
const char* to_string(Decision d) noexcept;

struct ActivationReport {
  Decision decision = Decision::kRefuse;
  std::string reason;  ///< "ok", "unstable", "iso14839_zone_D", "delay_margin", "iso14839_zone_C", "delay_margin_floor"
  std::string detail;  ///< one sentence a person reads
  std::vector<SpeedReport> speeds;
  std::vector<ChannelReport> channels;
  char zone = 'D';                        ///< worst channel zone
  double min_delay_margin_s = 0.0;
  double required_delay_margin_s = 0.0;   ///< from the timing (0 on simulated pacing)
  double delay_margin_floor_s = 0.0;
  LoopTiming timing;
  std::string profile_name, profile_source, profile_io;
  double rotor_mass_kg = 0.0;  ///< of the FEM model the checks assembled (which rotor was judged)
  int rotor_nodes = 0;
  std::optional<std::string> override_reason;
  bool overridable = false;  ///< an override with a reason would be accepted
  double elapsed_s = 0.0;
};

/// Channel names of the checks' plant, design order [1x, 2x, 1y, 2y].
std::vector<std::string> channel_names(int n_amb);

/// The controller's realization on the two-plane plant (design convention
/// y -> v, u = -v): the PID per channel, plus a plane state-space part on
/// both planes. Throws ConfigError for a controller of another shape.
DiscreteStateSpace two_plane_controller(const design::rotor::Controller& c, Eigen::Index n_amb);

/// Runs the checks. `override_reason` (non-empty) is the operator's override.
/// Throws ConfigError for a controller that does not fit the profile (sample
/// time, channel count), NumericError when a check cannot be computed.
ActivationReport check_activation(const RigProfile& profile, const design::rotor::Controller& controller,
                                  double current_speed_rpm, const LoopTiming& timing,
                                  const ActivationPolicy& policy = {},
                                  const std::optional<std::string>& override_reason = std::nullopt);

nlohmann::json to_json(const ActivationReport& r);

}  // namespace amb::app
