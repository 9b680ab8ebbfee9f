#include "app/activation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "rt/core/error.hpp"
#include "numerics/design/checks.hpp"
#include "numerics/design/interconnect.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"

namespace amb::app {

using nlohmann::json;

namespace {

constexpr double kRadSPerRpm = 2.0 * kPi / 60.0;

std::vector<double> speed_grid(double max_rpm, double current_rpm, int points) {
  std::vector<double> s;
  for (int i = 0; i < points; ++i) s.push_back(max_rpm * i / std::max(1, points - 1));
  if (current_rpm > 0) s.push_back(std::min(current_rpm, max_rpm));
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end(), [](double a, double b) { return std::abs(a - b) < 1e-6; }), s.end());
  return s;
}

// Worst of two channel reports: the larger sensitivity peak, the smaller margins.
void merge_worst(ChannelReport& into, const ChannelReport& c) {
  if (c.sensitivity_peak > into.sensitivity_peak) {
    into.sensitivity_peak = c.sensitivity_peak;
    into.sensitivity_freq_hz = c.sensitivity_freq_hz;
    into.zone = c.zone;
    into.at_speed_rpm = c.at_speed_rpm;
  }
  into.delay_margin_s = std::min(into.delay_margin_s, c.delay_margin_s);
  into.phase_margin_deg = std::min(into.phase_margin_deg, c.phase_margin_deg);
  into.gain_margin = std::min(into.gain_margin, c.gain_margin);
}

std::vector<ChannelReport> channel_checks(const DiscreteStateSpace& plant, const DiscreteStateSpace& ctrl,
                                          double speed_rpm, const std::vector<std::string>& names, int grid) {
  design::CheckOptions o;
  o.n_grid = grid;
  const auto margins = design::loop_margins(plant, ctrl, o);
  const auto peaks = design::sensitivity_peaks(plant, ctrl, o);
  std::vector<ChannelReport> out(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    ChannelReport& c = out[i];
    c.name = names[i];
    c.at_speed_rpm = speed_rpm;
    c.sensitivity_peak = peaks[i].peak;
    c.sensitivity_freq_hz = peaks[i].freq_rad_s / (2 * kPi);
    c.zone = peaks[i].zone;
    c.delay_margin_s = margins[i].delay_margin_s;
    c.phase_margin_deg = margins[i].phase_margin_deg;
    c.gain_margin = margins[i].gain_margin;
  }
  return out;
}

std::string ms(double s) {
  std::ostringstream os;
  os.precision(3);
  os << s * 1e3 << " ms";
  return os.str();
}

void decide(ActivationReport& r, const ActivationPolicy& policy, const std::optional<std::string>& override_reason) {
  auto unstable = std::find_if(r.speeds.begin(), r.speeds.end(), [](const SpeedReport& s) { return !s.stable; });
  auto worst_channel = std::max_element(r.channels.begin(), r.channels.end(), [](const auto& a, const auto& b) {
    return a.sensitivity_peak < b.sensitivity_peak;
  });
  auto tight = std::min_element(r.channels.begin(), r.channels.end(), [](const auto& a, const auto& b) {
    return a.delay_margin_s < b.delay_margin_s;
  });
  std::ostringstream d;
  if (unstable != r.speeds.end()) {
    r.decision = Decision::kRefuse;
    r.reason = "unstable";
    d << "the closed loop on " << r.profile_name << " (" << r.profile_source << ") is unstable at "
      << unstable->speed_rpm << " rpm (max pole modulus " << unstable->max_pole_modulus << ")";
  } else if (r.zone == 'D') {
    r.decision = Decision::kRefuse;
    r.reason = "iso14839_zone_D";
    d << "sensitivity peak " << worst_channel->sensitivity_peak << " on " << worst_channel->name << " at "
      << worst_channel->sensitivity_freq_hz << " Hz (" << worst_channel->at_speed_rpm << " rpm) is in ISO 14839-3 zone D";
  } else if (r.timing.deadline_paced && r.min_delay_margin_s < r.required_delay_margin_s) {
    r.decision = Decision::kRefuse;
    r.reason = "delay_margin";
    d << "delay margin " << ms(r.min_delay_margin_s) << " on " << tight->name << " is below the loop's own p99.9 "
      << "latency + compute time " << ms(r.required_delay_margin_s);
  } else if (r.zone == 'C' || r.min_delay_margin_s < policy.delay_margin_floor_s) {
    const bool zone_c = r.zone == 'C';
    r.decision = override_reason ? Decision::kAcceptWithOverride : Decision::kNeedsOverride;
    r.reason = zone_c ? "iso14839_zone_C" : "delay_margin_floor";
    if (zone_c)
      d << "sensitivity peak " << worst_channel->sensitivity_peak << " on " << worst_channel->name
        << " is in ISO 14839-3 zone C";
    else
      d << "delay margin " << ms(r.min_delay_margin_s) << " on " << tight->name << " is below the floor "
        << ms(policy.delay_margin_floor_s);
    d << (override_reason ? "; accepted by operator override" : "; an operator override with a reason is required");
  } else {
    r.decision = Decision::kAccept;
    r.reason = "ok";
    d << "stable from 0 to " << r.speeds.back().speed_rpm << " rpm, zone " << r.zone << ", delay margin "
      << ms(r.min_delay_margin_s);
  }
  r.overridable = r.decision == Decision::kNeedsOverride ||
                  (r.decision == Decision::kRefuse && policy.refusals_overridable);
  if (r.decision == Decision::kRefuse && override_reason && policy.refusals_overridable) {
    r.decision = Decision::kAcceptWithOverride;
    d << "; overridden by the operator (the trial window is the safety net)";
  }
  r.detail = d.str();
  if (r.decision == Decision::kAcceptWithOverride) r.override_reason = override_reason;
}

}  // namespace

const char* to_string(Decision d) noexcept {
  switch (d) {
    case Decision::kAccept: return "accepted";
    case Decision::kAcceptWithOverride: return "accepted_with_override";
    case Decision::kNeedsOverride: return "needs_override";
    case Decision::kRefuse: return "refused";
  }
  return "unknown";
}

std::vector<std::string> channel_names(int n_amb) {
  std::vector<std::string> n;
  for (const char* plane : {"x", "y"})
    for (int a = 1; a <= n_amb; ++a) n.push_back("AMB " + std::to_string(a) + " " + plane);
  return n;
}

DiscreteStateSpace two_plane_controller(const design::rotor::Controller& c, Eigen::Index n_amb) {
  DiscreteStateSpace k = design::rotor::controller_realization(design::rotor::pid_part(c), 2 * n_amb);
  if (!c.state_space) return k;
  const DiscreteStateSpace& ss = *c.state_space;
  if (ss.n_inputs() == n_amb && ss.n_outputs() == n_amb) return design::parallel(k, design::append(ss, ss));
  if (ss.n_inputs() == 2 * n_amb && ss.n_outputs() == 2 * n_amb) return design::parallel(k, ss);
  throw ConfigError("/controller/state_space", "must map " + std::to_string(n_amb) + " (one plane) or " +
                                                   std::to_string(2 * n_amb) + " sensors to as many currents");
}

ActivationReport check_activation(const RigProfile& profile, const design::rotor::Controller& controller,
                                  double current_speed_rpm, const LoopTiming& timing, const ActivationPolicy& policy,
                                  const std::optional<std::string>& override_reason) {
  const auto t0 = std::chrono::steady_clock::now();
  if (std::abs(controller.ts_s - profile.loop.ts_s) > 1e-9 * profile.loop.ts_s)
    throw ConfigError("/controller/ts_s", "the controller's sample time differs from the rig's loop");
  const model::FemModel fem = profile.fem();
  const auto n_amb = static_cast<Eigen::Index>(fem.amb_actuator_nodes.size());
  const DiscreteStateSpace K = two_plane_controller(controller, n_amb);
  ActivationReport r;
  r.profile_name = profile.name;
  r.profile_source = profile.source;
  r.profile_io = profile.io;
  r.rotor_mass_kg = fem.total_mass_kg;
  r.rotor_nodes = fem.n_nodes();
  r.timing = timing;
  r.delay_margin_floor_s = policy.delay_margin_floor_s;
  r.required_delay_margin_s = timing.deadline_paced ? timing.wake_latency_p999_s + timing.compute_p999_s : 0.0;
  const double current = std::clamp(current_speed_rpm, 0.0, profile.max_speed_rpm);
  const std::vector<double> speeds = speed_grid(profile.max_speed_rpm, current, policy.speed_points);
  std::vector<double> omegas;
  for (double rpm : speeds) omegas.push_back(rpm * kRadSPerRpm);
  const auto plants = design::rotor::plants_at_speeds(fem, profile.loop, omegas, profile.basis_modes);
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const auto st = design::closed_loop_stability(plants[i], K);
    r.speeds.push_back({speeds[i], st.stable, st.max_modulus, st.unstable_poles});
  }
  const bool all_stable = std::all_of(r.speeds.begin(), r.speeds.end(), [](const auto& s) { return s.stable; });
  if (all_stable) {
    // Margins where the rig is now and at the top of its range.
    const auto names = channel_names(static_cast<int>(n_amb));
    // The grid point nearest the current speed: speed_grid merges a current
    // speed within 1e-6 rpm of a grid point into it (3000.0000000000005 rpm
    // from the drive is the 3000 rpm point), so an exact find would miss.
    const auto nearest = std::min_element(speeds.begin(), speeds.end(), [current](double a, double b) {
      return std::abs(a - current) < std::abs(b - current);
    });
    const auto now = static_cast<std::size_t>(nearest - speeds.begin());
    r.channels = channel_checks(plants[now], K, speeds[now], names, policy.check_grid);
    if (policy.margins_at_top_speed && now + 1 != speeds.size()) {
      const auto at_top = channel_checks(plants.back(), K, speeds.back(), names, policy.check_grid);
      for (std::size_t i = 0; i < at_top.size(); ++i) merge_worst(r.channels[i], at_top[i]);
    }
    r.zone = 'A';
    r.min_delay_margin_s = std::numeric_limits<double>::infinity();
    for (const auto& c : r.channels) {
      r.zone = std::max(r.zone, c.zone);
      r.min_delay_margin_s = std::min(r.min_delay_margin_s, c.delay_margin_s);
    }
  }
  decide(r, policy, override_reason && !override_reason->empty() ? override_reason : std::nullopt);
  r.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

json to_json(const ActivationReport& r) {
  auto finite_or_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json speeds = json::array();
  for (const auto& s : r.speeds) {
    json poles = json::array();
    for (const auto& p : s.unstable_poles) poles.push_back({p.real(), p.imag()});
    speeds.push_back({{"speed_rpm", s.speed_rpm}, {"stable", s.stable}, {"max_pole_modulus", s.max_pole_modulus},
                      {"unstable_poles", poles}});
  }
  json channels = json::array();
  for (const auto& c : r.channels)
    channels.push_back({{"name", c.name}, {"sensitivity_peak", c.sensitivity_peak},
                        {"sensitivity_freq_hz", c.sensitivity_freq_hz}, {"zone", std::string(1, c.zone)},
                        {"delay_margin_s", finite_or_null(c.delay_margin_s)},
                        {"phase_margin_deg", finite_or_null(c.phase_margin_deg)},
                        {"gain_margin", finite_or_null(c.gain_margin)}, {"at_speed_rpm", c.at_speed_rpm}});
  const bool stable = std::all_of(r.speeds.begin(), r.speeds.end(), [](const auto& s) { return s.stable; });
  double worst = 0;
  for (const auto& s : r.speeds) worst = std::max(worst, s.max_pole_modulus);
  return {{"decision", to_string(r.decision)},
          {"reason", r.reason},
          {"detail", r.detail},
          {"stable", stable},
          {"max_pole_modulus", worst},
          {"iso14839_zone", r.channels.empty() ? json(nullptr) : json(std::string(1, r.zone))},
          {"min_delay_margin_s", r.channels.empty() ? json(nullptr) : finite_or_null(r.min_delay_margin_s)},
          {"required_delay_margin_s", r.required_delay_margin_s},
          {"delay_margin_floor_s", r.delay_margin_floor_s},
          {"timing",
           {{"deadline_paced", r.timing.deadline_paced},
            {"wake_latency_p999_s", r.timing.wake_latency_p999_s},
            {"compute_p999_s", r.timing.compute_p999_s}}},
          {"profile", {{"name", r.profile_name}, {"source", r.profile_source}, {"io", r.profile_io},
                       {"rotor_mass_kg", r.rotor_mass_kg}, {"rotor_nodes", r.rotor_nodes}}},
          {"override", r.override_reason ? json{{"reason", *r.override_reason}} : json(nullptr)},
          {"overridable", r.overridable},
          {"speeds", speeds},
          {"channels", channels},
          {"elapsed_s", r.elapsed_s}};
}

}  // namespace amb::app
