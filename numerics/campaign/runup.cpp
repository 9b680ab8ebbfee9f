#include "numerics/campaign/runup.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "numerics/campaign/frf_campaign.hpp"
#include "rt/core/error.hpp"
#include "numerics/ident/sine_fit.hpp"

namespace amb::campaign {

namespace {
constexpr double kRpm = 2 * kPi / 60;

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
}  // namespace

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
  std::vector<model::ResponsePeak> peaks;
  if (speeds.size() >= 3) {
    const auto all = model::find_peaks(speeds, sum, c.op_min_rpm, c.op_max_rpm, 0.0);
    for (size_t i : prominent_peaks(sum, c.min_prominence)) {
      const model::ResponsePeak* best = nullptr;
      for (const auto& pk : all)
        if (!best || std::abs(pk.speed_rpm - speeds[i]) < std::abs(best->speed_rpm - speeds[i])) best = &pk;
      if (best && std::abs(best->speed_rpm - speeds[i]) < 0.05 * speeds[i]) peaks.push_back(*best);
    }
  }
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
      if (k == 0) {
        row.first_m = best;
        row.first_rpm = at;
      } else {
        row.second_m = best;
        row.second_rpm = at;
      }
    }
    t.push_back(row);
  }
  return t;
}

RunupResult run_runup(const SimRig& rig_in, const RunupConfig& c, const std::function<void(const RunupRow&)>& on_row,
                      const std::atomic<bool>* abort) {
  validate(c);
  SimRig rig = rig_in;
  rig.backend.speed.source = plant::SpeedProfileConfig::Source::kCommand;
  rig.backend.speed.max_accel_rad_s2 = c.accel_rpm_s * kRpm;
  if (rig.backend.plant.max_speed_rpm < c.max_rpm) rig.backend.plant.max_speed_rpm = c.max_rpm + 2 * rig.backend.plant.speed_resolution_rpm;
  RigSession s(rig);
  return run_runup_on(s, c, on_row, abort);
}

RunupResult run_runup_on(RigDriver& s, const RunupConfig& c, const std::function<void(const RunupRow&)>& on_row,
                         const std::atomic<bool>* abort) {
  validate(c);
  const double ts = s.ts_s();
  const std::int64_t first_tick = s.tick();
  RunupResult out;

  // Tracking state.
  double theta = 0, prev_speed = 0;
  bool first_frame = true;
  bool in_block = false;
  double block_end_theta = 0, t_sum = 0, w_sum = 0;
  long n_block = 0;
  ident::SineFit<6> fit;
  std::array<double, 3> radius{};
  OrbitSnapshot block_orbit, low_orbit, max_orbit;
  double max_sum = -1;
  bool have_low = false;
  auto close_block = [&] {
    const auto r = fit.solve();
    RunupRow row;
    row.index = static_cast<int>(out.rows.size());
    row.t_s = t_sum / static_cast<double>(n_block);
    row.speed_rpm = w_sum / static_cast<double>(n_block) / kRpm;
    for (int p = 0; p < 3; ++p) {
      const cdouble X = r.phasor[static_cast<size_t>(2 * p)], Y = r.phasor[static_cast<size_t>(2 * p + 1)];
      const cdouble j(0, 1);
      auto& pr = row.planes[static_cast<size_t>(p)];
      pr.x_m = X;
      pr.y_m = Y;
      pr.amp_m = 0.5 * (std::abs(X + j * Y) + std::abs(X - j * Y));
      pr.phase_rad = std::arg(X);
      pr.radius_m = radius[static_cast<size_t>(p)];
    }
    out.rows.push_back(row);
    block_orbit.speed_rpm = row.speed_rpm;
    const double sum = row.planes[0].amp_m + row.planes[1].amp_m + row.planes[2].amp_m;
    if (!have_low && row.speed_rpm >= c.low_speed_rpm) {
      low_orbit = block_orbit;
      low_orbit.label = "low_speed";
      have_low = true;
    }
    if (sum > max_sum) {
      max_sum = sum;
      max_orbit = block_orbit;
      max_orbit.label = "max_response";
    }
    if (on_row) on_row(out.rows.back());
  };
  std::uint64_t prev_tick = 0;
  auto sink = [&](const loop::TelemetryFrame& f) {
    // Trapezoid over the ticks since the previous frame (more than one when a
    // live loop skipped ticks after an overrun).
    if (!first_frame) theta += 0.5 * (prev_speed + f.speed_rad_s) * ts * static_cast<double>(f.tick - prev_tick);
    first_frame = false;
    prev_speed = f.speed_rad_s;
    prev_tick = f.tick;
    out.reached_rpm = std::max(out.reached_rpm, f.speed_rad_s / kRpm);
    for (int p = 0; p < 3; ++p)
      out.max_radius_m[static_cast<size_t>(p)] = std::max(out.max_radius_m[static_cast<size_t>(p)],
          std::hypot(f.monitored_m[static_cast<size_t>(2 * p)], f.monitored_m[static_cast<size_t>(2 * p + 1)]));
    if (!in_block) {
      if (f.speed_rad_s / kRpm < c.min_speed_rpm) return;
      const double revs = std::max(1.0, std::round(c.block_s * f.speed_rad_s / (2 * kPi)));
      block_end_theta = theta + 2 * kPi * revs;
      fit = ident::SineFit<6>();
      t_sum = w_sum = 0;
      n_block = 0;
      radius = {};
      for (auto& v : block_orbit.x_m) v.clear();
      for (auto& v : block_orbit.y_m) v.clear();
      in_block = true;
    }
    std::array<double, 6> x{};
    for (size_t i = 0; i < 6; ++i) x[i] = f.monitored_m[i];
    fit.add_phase(theta, x);
    for (size_t p = 0; p < 3; ++p) {
      block_orbit.x_m[p].push_back(x[2 * p]);
      block_orbit.y_m[p].push_back(x[2 * p + 1]);
    }
    for (int p = 0; p < 3; ++p)
      radius[static_cast<size_t>(p)] = std::max(radius[static_cast<size_t>(p)], std::hypot(x[static_cast<size_t>(2 * p)], x[static_cast<size_t>(2 * p + 1)]));
    t_sum += f.t_s;
    w_sum += f.speed_rad_s;
    ++n_block;
    if (theta >= block_end_theta) {
      close_block();
      in_block = false;
    }
  };
  auto check_abort = [&] {
    if (abort != nullptr && abort->load()) throw CampaignAborted();
  };
  const auto chunk = static_cast<std::int64_t>(std::llround(0.05 / ts));
  // Settle at rest, then command the top speed and follow the ramp.
  for (std::int64_t left = static_cast<std::int64_t>(std::llround(c.settle_s / ts)); left > 0; left -= chunk) {
    check_abort();
    s.run(std::min(left, chunk), sink);
  }
  loop::LoopCommand cmd = s.last_command();
  double set_rpm = cmd.speed_command_rad_s / kRpm;
  // Go to `target` at accel_rpm_s and hold it `hold` seconds. A drive that
  // ramps by itself gets the target at once; otherwise the set-point is
  // ramped every chunk (50 ms steps of accel x 50 ms).
  auto go_to = [&](double target, double hold) {
    const double ramp = std::abs(target - set_rpm) / c.accel_rpm_s;
    if (s.drive_ramps()) {
      cmd.speed_command_rad_s = target * kRpm;
      s.command(cmd);
      for (std::int64_t left = static_cast<std::int64_t>(std::ceil((ramp + hold) / ts)); left > 0; left -= chunk) {
        check_abort();
        s.run(std::min(left, chunk), sink);
      }
    } else {
      const double from = set_rpm;
      const auto ramp_ticks = static_cast<std::int64_t>(std::ceil(ramp / ts));
      for (std::int64_t done = 0; done < ramp_ticks; done += chunk) {
        check_abort();
        const double frac = std::min(1.0, static_cast<double>(done + chunk) / static_cast<double>(ramp_ticks));
        cmd.speed_command_rad_s = (from + (target - from) * frac) * kRpm;
        s.command(cmd);
        s.run(std::min(chunk, ramp_ticks - done), sink);
      }
      cmd.speed_command_rad_s = target * kRpm;
      s.command(cmd);
      for (std::int64_t left = static_cast<std::int64_t>(std::ceil(hold / ts)); left > 0; left -= chunk) {
        check_abort();
        s.run(std::min(left, chunk), sink);
      }
    }
    set_rpm = target;
  };
  if (c.speed_steps_rpm.empty()) {
    go_to(c.max_rpm, c.dwell_s);
  } else {
    for (double step : c.speed_steps_rpm) go_to(step, c.step_dwell_s);
  }
  if (!out.rows.empty()) {
    OrbitSnapshot top = block_orbit;
    top.label = "top_speed";
    if (have_low) out.orbits.push_back(low_orbit);
    out.orbits.push_back(max_orbit);
    out.orbits.push_back(top);
  }
  out.ticks = s.tick() - first_tick;
  out.rig_time_s = static_cast<double>(out.ticks) * ts;
  out.table3 = table3(out.rows, c, &out.peaks);
  for (int p = 0; p < 3; ++p) {
    std::vector<double> sp, a;
    for (const auto& r : out.rows) {
      sp.push_back(r.speed_rpm);
      a.push_back(r.planes[static_cast<size_t>(p)].amp_m);
    }
    if (sp.size() < 3) continue;
    // API 684 evaluation (numerics/model/analysis.hpp) of every local maximum, kept
    // where the maximum is prominent.
    const auto all = model::find_peaks(sp, a, c.op_min_rpm, c.op_max_rpm, 0.0);
    for (size_t i : prominent_peaks(a, c.min_prominence)) {
      const model::ResponsePeak* best = nullptr;
      for (const auto& pk : all)
        if (!best || std::abs(pk.speed_rpm - sp[i]) < std::abs(best->speed_rpm - sp[i])) best = &pk;
      if (best && std::abs(best->speed_rpm - sp[i]) < 0.05 * sp[i]) out.plane_peaks[static_cast<size_t>(p)].push_back(*best);
    }
  }
  return out;
}

}  // namespace amb::campaign
