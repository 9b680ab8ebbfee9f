#include "numerics/campaign/runup.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "numerics/campaign/frf_campaign.hpp"
#include "rt/core/error.hpp"

namespace amb::campaign {

namespace {

double interpolate(const std::vector<RunupRow>& rows, int plane, double rpm) {
  if (rows.empty()) return 0.0;
  if (rpm <= rows.front().speed_rpm) return rows.front().planes[static_cast<size_t>(plane)].amp_m;
  for (size_t i = 1; i < rows.size(); ++i)
    if (rows[i].speed_rpm >= rpm) {
      const auto& a = rows[i - 1];
      const auto& b = rows[i];
      const double w = (rpm - a.speed_rpm) / std::max(1e-12, b.speed_rpm - a.speed_rpm);
      return (1 - w) * a.planes[static_cast<size_t>(plane)].amp_m + w * b.planes[static_cast<size_t>(plane)].amp_m;
    }
  return rows.back().planes[static_cast<size_t>(plane)].amp_m;
}

/// The API 684 evaluation (numerics/model/analysis.hpp) of the curve's
/// prominent local maxima: each prominent index matched to the nearest
/// find_peaks peak within 5 % of its speed.
std::vector<model::ResponsePeak> prominent_api684_peaks(const std::vector<double>& speeds,
                                                        const std::vector<double>& y, const RunupConfig& c) {
  std::vector<model::ResponsePeak> peaks;
  if (speeds.size() < 3) return peaks;
  const auto all = model::find_peaks(speeds, y, c.op_min_rpm, c.op_max_rpm, 0.0);
  for (size_t i : prominent_peaks(y, c.min_prominence)) {
    const model::ResponsePeak* best = nullptr;
    for (const auto& pk : all)
      if (!best || std::abs(pk.speed_rpm - speeds[i]) < std::abs(best->speed_rpm - speeds[i])) best = &pk;
    if (best && std::abs(best->speed_rpm - speeds[i]) < 0.05 * speeds[i]) peaks.push_back(*best);
  }
  return peaks;
}

std::atomic<std::uint64_t> g_plans_made{0};
}  // namespace

RunupPlan plan_runup(const RunupConfig& c) {
  validate(c);
  g_plans_made.fetch_add(1, std::memory_order_relaxed);
  RunupPlan plan{c, {}};
  if (c.speed_steps_rpm.empty()) {
    plan.legs.push_back({c.max_rpm, c.dwell_s});
  } else {
    for (double step : c.speed_steps_rpm) plan.legs.push_back({step, c.step_dwell_s});
  }
  return plan;
}

std::uint64_t runup_plans_made() noexcept { return g_plans_made.load(std::memory_order_relaxed); }

void validate(const RunupConfig& c) {
  if (!(c.max_rpm > 0) || !std::isfinite(c.max_rpm)) throw ConfigError("/max_rpm", "must be > 0");
  if (c.max_rpm > c.rated_rpm)
    throw ConfigError("/max_rpm", "speed " + std::to_string(c.max_rpm) + " rpm is above the rated " +
                                      std::to_string(c.rated_rpm) + " rpm");
  if (!(c.accel_rpm_s > 0) || !std::isfinite(c.accel_rpm_s)) throw ConfigError("/accel_rpm_s", "must be > 0");
  if (!(c.settle_s >= 0)) throw ConfigError("/settle_s", "must be >= 0");
  if (!(c.dwell_s >= 0)) throw ConfigError("/dwell_s", "must be >= 0");
  if (!(c.block_s > 0)) throw ConfigError("/block_s", "must be > 0");
  if (!(c.low_speed_rpm > 0) || c.low_speed_rpm >= c.max_rpm)
    throw ConfigError("/low_speed_rpm", "must be in (0, max_rpm)");
  if (!(c.resonance_window > 0 && c.resonance_window < 0.5)) throw ConfigError("/resonance_window", "must be in (0, 0.5)");
  for (size_t i = 0; i < c.speed_steps_rpm.size(); ++i) {
    const double v = c.speed_steps_rpm[i];
    if (!(v >= 0) || !std::isfinite(v)) throw ConfigError("/speed_steps_rpm/" + std::to_string(i), "must be >= 0");
    if (v > c.max_rpm)
      throw ConfigError("/speed_steps_rpm/" + std::to_string(i), "above max_rpm (" + std::to_string(c.max_rpm) + " rpm)");
    if (v > c.rated_rpm)
      throw ConfigError("/speed_steps_rpm/" + std::to_string(i), "speed " + std::to_string(v) + " rpm is above the rated " +
                                                                   std::to_string(c.rated_rpm) + " rpm");
  }
  if (!(c.step_dwell_s > 0)) throw ConfigError("/step_dwell_s", "must be > 0");
}

std::vector<size_t> prominent_peaks(const std::vector<double>& y, double min_prominence) {
  std::vector<size_t> out;
  const size_t n = y.size();
  for (size_t i = 1; i + 1 < n; ++i) {
    if (!(y[i] > y[i - 1] && y[i] >= y[i + 1])) continue;
    // Valley to the left until higher ground (or the end), likewise right.
    double left = y[i], right = y[i];
    bool higher_left = false, higher_right = false;
    for (size_t k = i; k-- > 0;) {
      if (y[k] > y[i]) { higher_left = true; break; }
      left = std::min(left, y[k]);
    }
    for (size_t k = i + 1; k < n; ++k) {
      if (y[k] > y[i]) { higher_right = true; break; }
      right = std::min(right, y[k]);
    }
    // Without higher ground on a side, that side's valley is the curve's end.
    const double base = higher_left && higher_right ? std::max(left, right)
                        : higher_left                ? left
                        : higher_right               ? right
                                                     : std::max(left, right);
    if (y[i] - base >= min_prominence * y[i]) out.push_back(i);
  }
  return out;
}

std::vector<Table3Row> table3(const std::vector<RunupRow>& rows, const RunupConfig& c,
                              std::vector<model::ResponsePeak>* peaks_out, const std::vector<double>* resonance_rpm) {
  std::vector<double> speeds, sum;
  for (const auto& r : rows) {
    if (r.speed_rpm < c.low_speed_rpm) continue;
    speeds.push_back(r.speed_rpm);
    sum.push_back(r.planes[0].amp_m + r.planes[1].amp_m + r.planes[2].amp_m);
  }
  const std::vector<model::ResponsePeak> peaks = prominent_api684_peaks(speeds, sum, c);
  if (peaks_out) *peaks_out = peaks;
  std::vector<double> at_speeds;
  if (resonance_rpm) at_speeds = *resonance_rpm;
  else
    for (const auto& p : peaks) at_speeds.push_back(p.speed_rpm);
  std::vector<Table3Row> t;
  for (int p = 0; p < 3; ++p) {
    Table3Row row;
    row.plane = kPlaneNames[static_cast<size_t>(p)];
    row.low_m = interpolate(rows, p, c.low_speed_rpm);
    for (size_t k = 0; k < std::min<size_t>(2, at_speeds.size()); ++k) {
      const double nc = at_speeds[k];
      double best = 0, at = nc;
      for (const auto& r : rows)
        if (std::abs(r.speed_rpm - nc) <= c.resonance_window * nc && r.planes[static_cast<size_t>(p)].amp_m > best) {
          best = r.planes[static_cast<size_t>(p)].amp_m;
          at = r.speed_rpm;
        }
      (k == 0 ? row.first_m : row.second_m) = best;
      (k == 0 ? row.first_rpm : row.second_rpm) = at;
    }
    t.push_back(row);
  }
  return t;
}

// --- the tracker -------------------------------------------------------------

RunupTracker::RunupTracker(const RunupConfig& c, double ts_s) : c_(c), ts_(ts_s) {}

void RunupTracker::open_block(double speed_rad_s) {
  const double revs = std::max(1.0, std::round(c_.block_s * speed_rad_s / (2 * kPi)));
  block_end_theta_ = theta_ + 2 * kPi * revs;
  fit_ = ident::SineFit<6>();
  t_sum_ = w_sum_ = 0;
  n_block_ = 0;
  radius_ = {};
  for (auto& v : block_orbit_.x_m) v.clear();
  for (auto& v : block_orbit_.y_m) v.clear();
  in_block_ = true;
}

// The cascade's line of this block: the sample rate from the ticks the block
// spans (a live loop may skip ticks), the spectrum of each plane's samples.
void RunupTracker::block_spectra(RunupRow& row) const {
  if (n_block_ < 4 || prev_tick_ <= block_first_tick_) return;
  const double fs = static_cast<double>(n_block_ - 1) / (static_cast<double>(prev_tick_ - block_first_tick_) * ts_);
  for (size_t p = 0; p < 3; ++p)
    row.spectrum[p] = full_spectrum(block_orbit_.x_m[p], block_orbit_.y_m[p], fs, c_.spectrum_max_hz);
}

void RunupTracker::close_block() {
  const auto r = fit_.solve();
  RunupRow row;
  row.index = static_cast<int>(out_.rows.size());
  row.t_s = t_sum_ / static_cast<double>(n_block_);
  row.speed_rpm = rad_s_to_rpm(w_sum_ / static_cast<double>(n_block_));
  for (size_t p = 0; p < 3; ++p) {
    const cdouble X = r.phasor[2 * p], Y = r.phasor[2 * p + 1];
    const cdouble j(0, 1);
    auto& pr = row.planes[p];
    pr.x_m = X;
    pr.y_m = Y;
    pr.amp_m = 0.5 * (std::abs(X + j * Y) + std::abs(X - j * Y));
    pr.phase_rad = std::arg(X);
    pr.radius_m = radius_[p];
  }
  block_spectra(row);
  out_.rows.push_back(row);
  block_orbit_.speed_rpm = row.speed_rpm;
  const double sum = row.planes[0].amp_m + row.planes[1].amp_m + row.planes[2].amp_m;
  if (!have_low_ && row.speed_rpm >= c_.low_speed_rpm) {
    low_orbit_ = block_orbit_;
    low_orbit_.label = "low_speed";
    have_low_ = true;
  }
  if (sum > max_sum_) {
    max_sum_ = sum;
    max_orbit_ = block_orbit_;
    max_orbit_.label = "max_response";
  }
  in_block_ = false;
}

bool RunupTracker::add(const loop::TelemetryFrame& f) {
  // Trapezoid over the ticks since the previous frame (more than one when a
  // live loop skipped ticks after an overrun).
  if (!first_frame_) theta_ += 0.5 * (prev_speed_ + f.speed_rad_s) * ts_ * static_cast<double>(f.tick - prev_tick_);
  first_frame_ = false;
  prev_speed_ = f.speed_rad_s;
  prev_tick_ = f.tick;
  out_.reached_rpm = std::max(out_.reached_rpm, rad_s_to_rpm(f.speed_rad_s));
  for (size_t p = 0; p < 3; ++p)
    out_.max_radius_m[p] = std::max(out_.max_radius_m[p], std::hypot(f.monitored_m[2 * p], f.monitored_m[2 * p + 1]));
  if (!in_block_) {
    if (rad_s_to_rpm(f.speed_rad_s) < c_.min_speed_rpm) return false;
    open_block(f.speed_rad_s);
    block_first_tick_ = f.tick;
  }
  std::array<double, 6> x{};
  for (size_t i = 0; i < 6; ++i) x[i] = f.monitored_m[i];
  fit_.add_phase(theta_, x);
  for (size_t p = 0; p < 3; ++p) {
    block_orbit_.x_m[p].push_back(x[2 * p]);
    block_orbit_.y_m[p].push_back(x[2 * p + 1]);
    radius_[p] = std::max(radius_[p], std::hypot(x[2 * p], x[2 * p + 1]));
  }
  t_sum_ += f.t_s;
  w_sum_ += f.speed_rad_s;
  ++n_block_;
  if (theta_ < block_end_theta_) return false;
  close_block();
  return true;
}

RunupResult RunupTracker::finish(std::int64_t ticks) && {
  if (!out_.rows.empty()) {
    OrbitSnapshot top = block_orbit_;
    top.label = "top_speed";
    if (have_low_) out_.orbits.push_back(low_orbit_);
    out_.orbits.push_back(max_orbit_);
    out_.orbits.push_back(top);
  }
  out_.ticks = ticks;
  out_.rig_time_s = static_cast<double>(ticks) * ts_;
  out_.table3 = table3(out_.rows, c_, &out_.peaks);
  for (size_t p = 0; p < 3; ++p) {
    std::vector<double> sp, a;
    for (const auto& r : out_.rows) {
      sp.push_back(r.speed_rpm);
      a.push_back(r.planes[p].amp_m);
    }
    out_.plane_peaks[p] = prominent_api684_peaks(sp, a, c_);
  }
  return std::move(out_);
}

// --- the schedule --------------------------------------------------------------

namespace {

/// Drives a rig through a plan's schedule in 50 ms chunks, every frame to
/// `sink`, the abort flag polled every chunk.
class ScheduleDriver {
 public:
  ScheduleDriver(RigDriver& s, const RunupConfig& c, const std::function<void(const loop::TelemetryFrame&)>& sink,
                 const std::atomic<bool>* abort)
      : s_(s), c_(c), sink_(sink), abort_(abort), chunk_(static_cast<std::int64_t>(std::llround(0.05 / s.ts_s()))) {}

  /// Settles at rest, then follows each leg.
  void run(const std::vector<SpeedLeg>& legs) {
    run_ticks(static_cast<std::int64_t>(std::llround(c_.settle_s / s_.ts_s())));
    cmd_ = s_.last_command();
    set_rpm_ = rad_s_to_rpm(cmd_.speed_command_rad_s);
    for (const auto& leg : legs) go_to(leg.target_rpm, leg.hold_s);
  }

 private:
  void run_ticks(std::int64_t n) {
    for (std::int64_t left = n; left > 0; left -= chunk_) {
      if (abort_ != nullptr && abort_->load()) throw CampaignAborted();
      s_.run(std::min(left, chunk_), sink_);
    }
  }
  void set_speed(double rpm) {
    cmd_.speed_command_rad_s = rpm_to_rad_s(rpm);
    s_.command(cmd_);
  }
  // To `target` at accel_rpm_s, then `hold` s there. A drive that ramps by
  // itself gets the target at once; otherwise the set-point is ramped every
  // chunk (50 ms steps of accel x 50 ms).
  void go_to(double target, double hold) {
    const double ramp = std::abs(target - set_rpm_) / c_.accel_rpm_s;
    if (s_.drive_ramps()) {
      set_speed(target);
      run_ticks(static_cast<std::int64_t>(std::ceil((ramp + hold) / s_.ts_s())));
    } else {
      const double from = set_rpm_;
      const auto ramp_ticks = static_cast<std::int64_t>(std::ceil(ramp / s_.ts_s()));
      for (std::int64_t done = 0; done < ramp_ticks; done += chunk_) {
        if (abort_ != nullptr && abort_->load()) throw CampaignAborted();
        const double frac = std::min(1.0, static_cast<double>(done + chunk_) / static_cast<double>(ramp_ticks));
        set_speed(from + (target - from) * frac);
        s_.run(std::min(chunk_, ramp_ticks - done), sink_);
      }
      set_speed(target);
      run_ticks(static_cast<std::int64_t>(std::ceil(hold / s_.ts_s())));
    }
    set_rpm_ = target;
  }

  RigDriver& s_;
  const RunupConfig& c_;
  const std::function<void(const loop::TelemetryFrame&)>& sink_;
  const std::atomic<bool>* abort_;
  std::int64_t chunk_;
  loop::LoopCommand cmd_{};
  double set_rpm_ = 0;
};

}  // namespace

RunupResult run_runup(const SimRig& rig_in, const RunupPlan& plan, const std::function<void(const RunupRow&)>& on_row,
                      const std::atomic<bool>* abort) {
  const RunupConfig& c = plan.config;
  SimRig rig = rig_in;
  rig.backend.speed.source = plant::SpeedProfileConfig::Source::kCommand;
  rig.backend.speed.max_accel_rad_s2 = rpm_to_rad_s(c.accel_rpm_s);
  if (rig.backend.plant.max_speed_rpm < c.max_rpm) rig.backend.plant.max_speed_rpm = c.max_rpm + 2 * rig.backend.plant.speed_resolution_rpm;
  RigSession s(rig);
  return run_runup_on(s, plan, on_row, abort);
}

RunupResult run_runup_on(RigDriver& s, const RunupPlan& plan, const std::function<void(const RunupRow&)>& on_row,
                         const std::atomic<bool>* abort) {
  const std::int64_t first_tick = s.tick();
  RunupTracker tracker(plan.config, s.ts_s());
  const std::function<void(const loop::TelemetryFrame&)> sink = [&](const loop::TelemetryFrame& f) {
    if (tracker.add(f) && on_row) on_row(tracker.last_row());
  };
  ScheduleDriver(s, plan.config, sink, abort).run(plan.legs);
  return std::move(tracker).finish(s.tick() - first_tick);
}

}  // namespace amb::campaign
