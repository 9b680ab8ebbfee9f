// Unbalance run-up (paper section 5, Figs. 12-15, Table 3): the rig spins
// from rest to the top speed under the drive's acceleration limit with an
// unbalance at the disk, and the synchronous (1x) response at the three
// monitored planes (AMB 1, disk, AMB 2) is tracked over speed.
//
// Tracking analysis: the rotor angle is integrated from the telemetry's
// speed by the trapezoid rule, which is the plant's own (exact) rule for a
// speed linear over a tick, so the phase reference is the unbalance's. Over
// blocks of whole revolutions (about block_s long, at least one) a
// least-squares fit of x = a cos(theta) + b sin(theta) + c per channel (rt/
// ident/sine_fit.hpp, exact for a steady 1x response) gives the 1x phasors X,
// Y of each plane. The 1x orbit is an ellipse with forward and backward
// circular parts |X + jY| / 2 and |X - jY| / 2; its semi-major axis (their
// sum) is the amplitude reported, the phase is that of X. The block's largest
// instantaneous radius is reported alongside (it includes non-synchronous
// motion).
//
// Resonances: peaks of the summed plane amplitudes over speed whose
// topographic prominence (height above the higher of the two valleys that
// separate it from higher ground) is at least `min_prominence` of their
// height -- the tracking of a fast sweep ripples (transient ringing beats
// with the 1x response), and a ripple is not a resonance. The first two
// above the low speed are the 1st and 2nd resonance of Table 3; each plane's
// value there is its largest amplitude within +-window of that speed. To
// compare controllers at the same modes (the paper's Table 3), pass the
// baseline's resonance speeds to table3(). API 684 figures (amplification
// factor, separation margin) are evaluated per plane on those peaks. The low-speed value is the
// amplitude interpolated at low_speed_rpm (900 rpm in the paper).
#pragma once

#include <array>
#include <atomic>
#include <complex>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "numerics/campaign/full_spectrum.hpp"
#include "numerics/campaign/rig_session.hpp"
#include "numerics/ident/sine_fit.hpp"
#include "numerics/model/analysis.hpp"

namespace amb::campaign {

struct RunupConfig {
  double max_rpm = 10000.0;          ///< at most the rated 10,000 rpm
  double accel_rpm_s = 10000.0 / 60; ///< drive ramp (60 s to the top speed)
  double settle_s = 0.5;             ///< levitated at rest before spinning
  double dwell_s = 0.2;              ///< held at the top speed at the end
  /// Steps instead of a ramp: the speed command goes to each value in turn
  /// (at accel_rpm_s) and is held step_dwell_s there; max_rpm is then the
  /// largest step. Empty = one ramp to max_rpm.
  std::vector<double> speed_steps_rpm;
  double step_dwell_s = 2.0;
  double block_s = 0.05;             ///< tracking block, whole revolutions
  double min_speed_rpm = 120.0;      ///< no 1x analysis below
  double low_speed_rpm = 900.0;      ///< Table 3's low speed
  double resonance_window = 0.1;     ///< +- fraction of the resonance speed
  double min_prominence = 0.3;       ///< fraction of a peak's height
  double op_min_rpm = 8000.0, op_max_rpm = 10000.0;  ///< API 684 operating range
  double rated_rpm = 10000.0;
  double spectrum_max_hz = 1000.0;   ///< the cascade's full spectra: bins up to +-this
};

/// Throws ConfigError (/max_rpm above rated, /accel_rpm_s <= 0, ...).
void validate(const RunupConfig& c);

inline constexpr std::array<const char*, 3> kPlaneNames = {"amb1", "disk", "amb2"};

struct PlaneResponse {
  std::complex<double> x_m{}, y_m{};  ///< 1x phasors: x = Re(X e^{j theta}), the 1x orbit
  double amp_m = 0.0;     ///< 1x semi-major axis
  double phase_rad = 0.0; ///< of the x phasor, relative to the unbalance
  double radius_m = 0.0;  ///< largest |(x, y)| in the block
};

struct RunupRow {
  int index = 0;
  double t_s = 0.0;        ///< block middle
  double speed_rpm = 0.0;  ///< block mean
  std::array<PlaneResponse, 3> planes{};
  /// The block's full spectrum per plane (full_spectrum.hpp: x + j y, Hann,
  /// the block's whole revolutions): one line of the cascade.
  std::array<FullSpectrum, 3> spectrum{};
};

/// Raw orbit samples of one tracking block (all motion, not only 1x).
struct OrbitSnapshot {
  std::string label;       ///< "low_speed", "max_response", "top_speed"
  double speed_rpm = 0.0;
  std::array<std::vector<double>, 3> x_m, y_m;
};

struct Table3Row {
  std::string plane;
  double low_m = 0.0;
  std::optional<double> first_m, first_rpm, second_m, second_rpm;
};

struct RunupResult {
  std::vector<RunupRow> rows;
  std::vector<model::ResponsePeak> peaks;  ///< of the summed amplitude
  std::array<std::vector<model::ResponsePeak>, 3> plane_peaks;  ///< API 684 per plane
  std::vector<Table3Row> table3;
  std::array<double, 3> max_radius_m{};
  std::vector<OrbitSnapshot> orbits;
  double reached_rpm = 0.0;
  std::int64_t ticks = 0;
  double rig_time_s = 0.0;
};

/// One leg of the speed schedule: to target_rpm at the drive's
/// acceleration, then held hold_s there.
struct SpeedLeg {
  double target_rpm = 0.0;
  double hold_s = 0.0;
};

/// A run-up, checked: the configuration and the schedule it implies (settle
/// at rest, then the legs). Made by plan_runup only -- the one validation of
/// a run-up: the run functions that take a plan do not check it again.
struct RunupPlan {
  RunupConfig config;
  std::vector<SpeedLeg> legs;  ///< one ramp to max_rpm, or one leg per speed step
};

/// validate(c), then the schedule. Throws ConfigError.
RunupPlan plan_runup(const RunupConfig& c);
/// How many run-ups this process has validated (plan_runup calls): a request
/// that enters once is validated once, and tests count it.
std::uint64_t runup_plans_made() noexcept;

/// The synchronous 1x tracker (see the header): every telemetry frame in
/// tick order goes to add(); a frame that completes a block of whole
/// revolutions closes a row. finish() adds the orbits, the resonances, the
/// API 684 peaks and Table 3. No rig, no clock: the same tracker reads a
/// simulated run-up, a live one, or stored frames.
class RunupTracker {
 public:
  RunupTracker(const RunupConfig& c, double ts_s);
  /// True when this frame closed a row (then last_row() is it).
  bool add(const loop::TelemetryFrame& f);
  [[nodiscard]] const RunupRow& last_row() const { return out_.rows.back(); }
  [[nodiscard]] RunupResult finish(std::int64_t ticks) &&;

 private:
  void open_block(double speed_rad_s);
  void close_block();
  void block_spectra(RunupRow& row) const;
  RunupConfig c_;
  double ts_;
  RunupResult out_;
  double theta_ = 0, prev_speed_ = 0;
  std::uint64_t prev_tick_ = 0;
  bool first_frame_ = true, in_block_ = false, have_low_ = false;
  double block_end_theta_ = 0, t_sum_ = 0, w_sum_ = 0, max_sum_ = -1;
  long n_block_ = 0;
  std::uint64_t block_first_tick_ = 0;
  ident::SineFit<6> fit_;
  std::array<double, 3> radius_{};
  OrbitSnapshot block_orbit_, low_orbit_, max_orbit_;
};

/// rig.backend must carry the unbalance; its speed source is set here
/// (the drive follows the loop's speed command at accel_rpm_s). on_row runs
/// on the calling thread for every block; abort is polled every block and
/// throws CampaignAborted. A rig fault throws RigFault.
RunupResult run_runup(const SimRig& rig, const RunupPlan& plan,
                      const std::function<void(const RunupRow&)>& on_row = {},
                      const std::atomic<bool>* abort = nullptr);

/// The same run-up on a rig driver (the live rig in real time): it spins
/// from the current speed set-point; the unbalance is the rig's own. The
/// schedule drives the speed command; the tracker reads every frame.
RunupResult run_runup_on(RigDriver& rig, const RunupPlan& plan,
                         const std::function<void(const RunupRow&)>& on_row = {},
                         const std::atomic<bool>* abort = nullptr);

/// plan_runup(config), then the run-up (library callers and tests).
inline RunupResult run_runup(const SimRig& rig, const RunupConfig& config,
                             const std::function<void(const RunupRow&)>& on_row = {},
                             const std::atomic<bool>* abort = nullptr) {
  return run_runup(rig, plan_runup(config), on_row, abort);
}
inline RunupResult run_runup_on(RigDriver& rig, const RunupConfig& config,
                                const std::function<void(const RunupRow&)>& on_row = {},
                                const std::atomic<bool>* abort = nullptr) {
  return run_runup_on(rig, plan_runup(config), on_row, abort);
}

/// Table 3 from rows (also used to recompute it from stored rows).
/// With `resonance_rpm` (e.g. the baseline run's resonances) the values are
/// taken around those speeds instead of this run's own peaks.
std::vector<Table3Row> table3(const std::vector<RunupRow>& rows, const RunupConfig& config,
                              std::vector<model::ResponsePeak>* peaks = nullptr,
                              const std::vector<double>* resonance_rpm = nullptr);

/// Indices of the prominent local maxima of a curve (see the header).
std::vector<size_t> prominent_peaks(const std::vector<double>& y, double min_prominence);

}  // namespace amb::campaign
