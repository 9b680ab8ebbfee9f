#include "app/codec/design_commands.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include "rt/core/error.hpp"
#include "numerics/design/balance.hpp"
#include "numerics/design/discretize.hpp"
#include "numerics/design/interconnect.hpp"
#include "numerics/design/lqg.hpp"
#include "numerics/design/rotor/paper_lqg.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/model/fem.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"

namespace amb::codec {

using nlohmann::json;
using namespace amb::design;

const std::vector<std::string>& design_command_names() {
  static const std::vector<std::string> n = {"design-pid", "design-lqg", "check", "campbell-cl", "reduce-system"};
  return n;
}

namespace {

json cplx(const CVec& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back({v(i).real(), v(i).imag()});
  return a;
}

json vec(const Vec& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

json num(double v) { return std::isfinite(v) ? json(v) : json(); }

rotor::DigitalLoop loop_of(const json& req) {
  rotor::DigitalLoop l = rotor::paper_rig_loop();
  if (req.contains("loop")) {
    const auto& j = req.at("loop");
    l.ts_s = j.value("ts_s", l.ts_s);
    l.computation_delay_samples = j.value("computation_delay_samples", l.computation_delay_samples);
    l.amplifier_bandwidth_hz = j.value("amplifier_bandwidth_hz", l.amplifier_bandwidth_hz);
    l.sensor_bandwidth_hz = j.value("sensor_bandwidth_hz", l.sensor_bandwidth_hz);
    l.pade_order = j.value("pade_order", l.pade_order);
  }
  try {
    rotor::validate(l);
  } catch (const ConfigError& e) {
    throw ConfigError("/loop" + e.field(), e.detail());
  }
  return l;
}

// One measurement filter section (schema: pid_axis.filters items).
control::FilterSpec filter_of(const json& j) {
  control::FilterSpec f;
  const auto type = j.at("type").get<std::string>();
  f.type = type == "notch"    ? control::FilterType::kNotch
           : type == "biquad" ? control::FilterType::kBiquad
                              : control::FilterType::kLowPass;
  f.frequency_hz = j.at("frequency_hz").get<double>();
  f.damping = j.value("damping", f.type == control::FilterType::kLowPass ? 0.7071067811865476 : 0.1);
  f.depth_db = j.value("depth_db", 40.0);
  f.zero_frequency_hz = j.value("zero_frequency_hz", f.frequency_hz);
  f.zero_damping = j.value("zero_damping", f.damping);
  return f;
}

json filter_json(const control::FilterSpec& f) {
  const char* type = f.type == control::FilterType::kNotch    ? "notch"
                     : f.type == control::FilterType::kBiquad ? "biquad"
                                                              : "lowpass";
  json j = {{"type", type}, {"frequency_hz", f.frequency_hz}, {"damping", f.damping}};
  if (f.type == control::FilterType::kNotch) j["depth_db"] = f.depth_db;
  if (f.type == control::FilterType::kBiquad) {
    j["zero_frequency_hz"] = f.zero_frequency_hz;
    j["zero_damping"] = f.zero_damping;
  }
  return j;
}

std::vector<PidAxis> pid_of(const json& j, double ts, const std::string& field, size_t n_amb) {
  std::vector<PidAxis> out;
  for (size_t i = 0; i < j.size(); ++i) {
    PidAxis p;
    p.kp = j[i].at("kp").get<double>();
    p.ki = j[i].at("ki").get<double>();
    p.kd = j[i].at("kd").get<double>();
    p.derivative_cutoff_hz = j[i].value("derivative_cutoff_hz", 2000.0);
    p.output_limit = j[i].value("output_limit", 2.0);
    p.ts_s = ts;
    // Tustin derivative filter, as the RT PID runs it (rig_command maps it).
    p.derivative = DerivativeDiscretization::kTustin;
    if (j[i].contains("filters"))
      for (const auto& f : j[i].at("filters")) p.filters.push_back(filter_of(f));
    try {
      validate(p);
    } catch (const ConfigError& e) {
      throw ConfigError(field + "/" + std::to_string(i) + e.field(), e.detail());
    }
    out.push_back(p);
  }
  if (n_amb > 1 && out.size() == 1) out.resize(n_amb, out.front());  // one entry: every AMB alike
  if (n_amb > 0 && out.size() != n_amb)
    throw ConfigError(field, "needs one PID per AMB (" + std::to_string(n_amb) + "), got " + std::to_string(out.size()));
  return out;
}

json pid_json(const std::vector<PidAxis>& pid) {
  json a = json::array();
  for (const auto& p : pid) {
    json e = {{"kp", p.kp}, {"ki", p.ki}, {"kd", p.kd}, {"derivative_cutoff_hz", p.derivative_cutoff_hz},
              {"output_limit", p.output_limit}};
    if (!p.filters.empty()) {
      e["filters"] = json::array();
      for (const auto& f : p.filters) e["filters"].push_back(filter_json(f));
    }
    a.push_back(std::move(e));
  }
  return a;
}

json dss_json(const DiscreteStateSpace& s) {
  return {{"A", matrix_to_json(s.A)}, {"B", matrix_to_json(s.B)}, {"C", matrix_to_json(s.C)}, {"D", matrix_to_json(s.D)}};
}

struct RotorCase {
  model::FemModel model;
  rotor::DigitalLoop loop;
  rotor::PlanePlant plant;
  std::vector<PidAxis> pid;
};

RotorCase rotor_case(const json& req) {
  json mreq = json::object();
  if (req.contains("rotor")) mreq["rotor"] = req.at("rotor");
  if (req.contains("preset")) mreq["preset"] = req.at("preset");
  RotorCase c{model::assemble(request_rotor(mreq)), loop_of(req), {}, {}};
  if (c.model.amb_actuator_nodes.empty()) throw ConfigError("/rotor/ambs", "the rotor has no AMB to control");
  c.plant = rotor::plane_plant(c.model, c.loop);
  c.pid = req.contains("pid") ? pid_of(req.at("pid"), c.loop.ts_s, "/pid", c.model.amb_actuator_nodes.size())
                              : rotor::paper_rig_pid();
  for (auto& p : c.pid) p.ts_s = c.loop.ts_s;
  return c;
}

json loop_json(const rotor::DigitalLoop& l) {
  return {{"ts_s", l.ts_s}, {"computation_delay_samples", l.computation_delay_samples},
          {"amplifier_bandwidth_hz", l.amplifier_bandwidth_hz}, {"sensor_bandwidth_hz", l.sensor_bandwidth_hz},
          {"pade_order", l.pade_order}};
}

}  // namespace

std::string plant_hash(const DiscreteStateSpace& p) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ull;
    }
  };
  for (const Mat* m : {&p.A, &p.B, &p.C, &p.D}) {
    const Eigen::Index dims[2] = {m->rows(), m->cols()};
    mix(dims, sizeof dims);
    mix(m->data(), static_cast<size_t>(m->size()) * sizeof(double));
  }
  mix(&p.ts_s, sizeof p.ts_s);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, h);
  return buf;
}

json to_json(const LoopCheck& c) {
  json j;
  j["stable"] = c.stability.stable;
  j["max_pole_modulus"] = c.stability.max_modulus;
  j["unstable_poles"] = cplx(c.stability.unstable_poles);
  j["margins"] = json::array();
  for (const auto& m : c.margins)
    j["margins"].push_back({{"gain_margin", num(m.gain_margin)}, {"gain_margin_lower", num(m.gain_margin_lower)},
                            {"phase_margin_deg", num(m.phase_margin_deg)}, {"delay_margin_s", num(m.delay_margin_s)}});
  j["sensitivity"] = json::array();
  char worst = 'A';
  for (const auto& s : c.sensitivity) {
    j["sensitivity"].push_back({{"channel", s.channel}, {"peak", s.peak}, {"freq_hz", s.freq_rad_s / (2 * kPi)},
                                {"zone", std::string(1, s.zone)}});
    worst = std::max(worst, s.zone);
  }
  j["iso14839_zone"] = std::string(1, worst);
  return j;
}

namespace {

// Whether a designed PID+LQG may be handed on: the reduced controller in the
// loop with the delayed plant must be stable and in ISO 14839-3 zone C or
// better (the bar for both LQGs). The reason names the failing check.
json lqg_verdict(const LoopCheck& c) {
  char worst = 'A';
  const SensitivityPeak* worst_peak = nullptr;
  for (const auto& s : c.sensitivity)
    if (!worst_peak || s.peak > worst_peak->peak) {
      worst_peak = &s;
      worst = std::max(worst, s.zone);
    }
  std::string reason;
  if (!c.stability.stable) {
    reason = "the reduced loop is unstable: max pole modulus " + std::to_string(c.stability.max_modulus) + ", " +
             std::to_string(c.stability.unstable_poles.size()) + " poles on or outside the unit circle";
  } else if (worst == 'D' && worst_peak) {
    reason = "the reduced loop is in ISO 14839-3 zone D: sensitivity " + std::to_string(worst_peak->peak) +
             " at " + std::to_string(worst_peak->freq_rad_s / (2 * kPi)) + " Hz on channel " +
             std::to_string(worst_peak->channel);
  }
  json v = {{"accepted", reason.empty()}};
  if (!reason.empty()) v["reason"] = reason;
  return v;
}

}  // namespace

rotor::Controller controller_from_json(const json& j, const std::string& prefix) {
  validate_schema("controller", j, prefix);
  rotor::Controller c;
  c.name = j.value("name", "");
  c.kind = j.at("kind").get<std::string>();
  c.ts_s = j.at("ts_s").get<double>();
  if (j.contains("pid")) c.pid = pid_of(j.at("pid"), c.ts_s, prefix + "/pid", 0);
  if (c.kind != "state-space" && c.pid.empty()) throw ConfigError(prefix + "/pid", "required for kind " + c.kind);
  if (j.contains("state_space")) {
    const StateSpace s = state_space_from_json(j.at("state_space"), prefix + "/state_space");
    c.state_space = DiscreteStateSpace{s.A, s.B, s.C, s.D, c.ts_s, {}, {}};
  } else if (c.kind != "pid") {
    throw ConfigError(prefix + "/state_space", "required for kind " + c.kind);
  }
  c.plant_hash = j.value("plant_hash", "");
  return c;
}

json to_json(const rotor::Controller& c) {
  json j = {{"format", "amb-controller/1"}, {"kind", c.kind}, {"ts_s", c.ts_s}};
  if (!c.name.empty()) j["name"] = c.name;
  if (!c.pid.empty()) j["pid"] = pid_json(c.pid);
  if (c.state_space) j["state_space"] = dss_json(*c.state_space);
  if (!c.plant_hash.empty()) j["plant_hash"] = c.plant_hash;
  return j;
}

json to_json(const ControllerFile& f) {
  json j = to_json(f.controller);
  if (!f.design.is_null()) j["design"] = f.design;
  if (!f.checks.is_null()) j["checks"] = f.checks;
  return j;
}

namespace {

// The closed-loop Campbell diagram (paper Fig. 9), with the plane amplitudes
// of each critical speed's mode.
json campbell_cl(const json& req) {
  const RotorCase rc = rotor_case(req);
  json sreq = json::object();
  if (req.contains("speed_range")) sreq["speed_range"] = req.at("speed_range");
  const auto speeds = request_speeds(sreq);
  rotor::LoopElements el;
  if (req.contains("loop_elements")) {
    const auto& e = req.at("loop_elements");
    el = {e.value("delay", true), e.value("amplifier_lag", true), e.value("sensor_lag", true)};
  }
  const auto camp = branches_named([&] {
    return rotor::closed_loop_campbell(rc.model, rc.loop, rc.pid, speeds, req.value("branches", 8),
                                       req.value("basis_modes", 24), el);
  });
  json cj = to_json(camp);
  cj["loop_elements"] = {{"delay", el.delay}, {"amplifier_lag", el.amplifier_lag}, {"sensor_lag", el.sensor_lag}};
  cj["basis_modes"] = req.value("basis_modes", 24);
  // Which plane moves most in each critical speed's mode: the orbit's major
  // semi-axis at the monitored planes, relative to the largest of them.
  const auto& mon = rc.model.monitor_nodes;
  for (size_t i = 0; i < camp.critical_speeds.size(); ++i) {
    const CVec& q = camp.critical_speeds[i].shape;
    if (q.size() != rc.model.n_dof()) continue;
    std::vector<double> a;
    for (int n : mon) a.push_back(model::orbit(q(rc.model.dof_x(n)), q(rc.model.dof_y(n))).major_m);
    const double amax = a.empty() ? 0.0 : *std::max_element(a.begin(), a.end());
    for (double& v : a) v = amax > 0 ? v / amax : 0.0;
    cj["critical_speeds"][i]["plane_amplitude"] = a;
    cj["critical_speeds"][i]["mode_shape"] = shape_json(rc.model, q);
  }
  cj["stations"] = stations_json(rc.model);
  cj["monitor_planes_m"] = json::array();
  for (int n : mon) cj["monitor_planes_m"].push_back(rc.model.node_z_m[static_cast<size_t>(n)]);
  return {{"pid", pid_json(rc.pid)}, {"loop", loop_json(rc.loop)}, {"campbell", cj}};
}

}  // namespace

namespace {

// Each command: the request decoded once into typed options (after the
// schema check), then a typed design that returns the controller file.

ControllerFile pid_file(const RotorCase& rc) {
  const auto check = check_loop(rc.plant.discrete, pid_realization(rc.pid));
  ControllerFile c;
  c.controller.name = "PID";
  c.controller.kind = "pid";
  c.controller.ts_s = rc.loop.ts_s;
  c.controller.pid = rc.pid;
  c.design = {{"loop", loop_json(rc.loop)}, {"plant_states", rc.plant.discrete.n_states()}};
  c.controller.plant_hash = plant_hash(rc.plant.discrete);
  c.checks = to_json(check);
  return c;
}

/// design-lqg with a `plant`: any stable continuous plant and the LQG spec.
struct GenericLqgRequest {
  StateSpace plant;
  LqgSpec spec;
  std::set<std::string> include;  ///< "gains", "controllers"
};

// The design chain's size limit (docs/API.md): O(n^3) steps (Riccati, Lyapunov,
// balancing, reduction, H-infinity norm) take ~20 s at 400 states on a 2-core
// machine and grow 8x per doubling, so a larger plant is refused at once,
// with the limit named, instead of running for an hour.
constexpr Eigen::Index kMaxDesignStates = 500;
constexpr Eigen::Index kMaxReduceStates = 1000;

void check_size(const StateSpace& s, Eigen::Index limit, const char* field, const char* what) {
  if (s.A.rows() > limit)
    throw ConfigError(field, "has " + std::to_string(s.A.rows()) + " states; " + what + " takes at most " +
                                 std::to_string(limit) + " (the O(n^3) chain would run for tens of minutes): reduce it "
                                                         "first, e.g. amb reduce --system FILE --order N");
}

GenericLqgRequest generic_lqg_request(const json& req) {
  GenericLqgRequest g{state_space_from_json(req.at("plant"), "/plant"), {}, {}};
  check_size(g.plant, kMaxDesignStates, "/plant", "design-lqg");
  LqgSpec& spec = g.spec;
  const auto n = g.plant.A.rows();
  if (req.contains("q_mod"))
    for (size_t i = 0; i < req.at("q_mod").size(); ++i)
      spec.q_mod.push_back(matrix_from_json(req.at("q_mod")[i], "/q_mod/" + std::to_string(i)));
  if (req.contains("q_default")) spec.q_default = matrix_from_json(req.at("q_default"), "/q_default");
  if (req.contains("q")) spec.q = matrix_from_json(req.at("q"), "/q");
  if (!req.contains("q") && !req.contains("q_mod") && !req.contains("q_default"))
    throw ConfigError("/q", "required with a plant: q (n x n, plant coordinates) or q_mod / q_default (modal blocks)");
  if (!req.contains("r")) throw ConfigError("/r", "required with a plant");
  if (!req.contains("re")) throw ConfigError("/re", "required with a plant");
  spec.r = matrix_from_json(req.at("r"), "/r");
  spec.re = matrix_from_json(req.at("re"), "/re");
  if (req.contains("qe")) spec.qe = matrix_from_json(req.at("qe"), "/qe");
  if (req.contains("gn")) spec.gn_plant = matrix_from_json(req.at("gn"), "/gn");
  spec.qe_scale = req.value("qe_scale", spec.qe_scale);
  spec.gn_scale = req.value("gn_scale", spec.gn_scale);
  // The lqg object is the rotor path's; of it only reduced_order (the CLI's
  // --reduced-order) means the same here.
  if (req.contains("lqg")) {
    for (const auto& [k, v] : req.at("lqg").items())
      if (k != "reduced_order")
        throw ConfigError("/lqg/" + k, "is for rotor plants; with a plant give q or q_mod, r, re, qe, gn at the top level");
    if (req.contains("reduced_order")) throw ConfigError("/lqg/reduced_order", "given twice (also /reduced_order)");
  }
  const json* order = req.contains("reduced_order") ? &req.at("reduced_order")
                      : req.contains("lqg")         ? &req.at("lqg").at("reduced_order")
                                                    : nullptr;
  // Default 6 (the paper's), or no reduction for a plant of 6 states or fewer.
  spec.reduced_order = order ? order->get<Eigen::Index>() : (n > 6 ? 6 : 0);
  if (order && req.contains("lqg") && spec.reduced_order > n)
    throw ConfigError("/lqg/reduced_order", "is " + std::to_string(spec.reduced_order) + ", above the plant's order n = " +
                                                std::to_string(n));
  spec.ts_s = req.value("ts_s", 1e-4);
  if (req.value("reduction", std::string("singular-perturbation")) == "truncation")
    spec.reduction = ReductionMethod::kTruncation;
  for (const auto& k : req.value("include", json::array())) g.include.insert(k.get<std::string>());
  return g;
}

json ss_json(const StateSpace& s) {
  return {{"A", matrix_to_json(s.A)}, {"B", matrix_to_json(s.B)}, {"C", matrix_to_json(s.C)}, {"D", matrix_to_json(s.D)}};
}

// What `include` asks for: the gains and Riccati solutions, in the balanced
// coordinates the design works in and in the plant's own (x = T chi), and the
// continuous controllers.
void generic_lqg_extras(const GenericLqgRequest& g, const LqgResult& r, json& design) {
  const Mat& T = r.T_plant_balanced;
  if (g.include.count("gains")) {
    const Eigen::PartialPivLU<Mat> lu(T);
    const Mat Tinv = lu.inverse();
    design["gains"] = {
        {"coordinates", "u = -K x_hat; x = T chi (plant x, balanced chi); X and P the regulator and estimator Riccati solutions"},
        {"T", matrix_to_json(T)},
        {"balanced", {{"K", matrix_to_json(r.K)}, {"L", matrix_to_json(r.L)}, {"X", matrix_to_json(r.X)}, {"P", matrix_to_json(r.P)}}},
        {"plant", {{"K", matrix_to_json(Mat(r.K * Tinv))},
                   {"L", matrix_to_json(Mat(T * r.L))},
                   {"X", matrix_to_json(Mat(Tinv.transpose() * r.X * Tinv))},
                   {"P", matrix_to_json(Mat(T * r.P * T.transpose()))}}}};
  }
  if (g.include.count("controllers")) {
    design["controllers"] = {{"full_continuous", ss_json(r.controller_full)},
                             {"reduced_continuous", ss_json(r.controller_reduced)},
                             {"reduced_discrete", dss_json(r.controller_discrete)}};
  }
}

ControllerFile generic_lqg_file(const GenericLqgRequest& g) {
  const auto r = design_lqg(g.plant, g.spec);
  ControllerFile c;
  c.controller.name = "LQG";
  c.controller.kind = "state-space";
  c.controller.ts_s = g.spec.ts_s;
  c.controller.state_space = r.controller_discrete;
  c.design = {{"hsv_plant", vec(r.hsv_plant)}, {"hsv_controller", vec(r.hsv_controller)},
              {"error_bound", r.error_bound}, {"hinf_error", r.hinf_error},
              {"lqr_residual", r.lqr_residual}, {"kalman_residual", r.kalman_residual},
              {"regulator_poles", cplx(r.regulator_poles)}, {"estimator_poles", cplx(r.estimator_poles)},
              {"full_order", r.controller_full.n_states()}, {"reduced_order", r.controller_reduced.n_states()},
              {"controller_unstable_poles", r.controller_unstable_poles}};
  // Closed-loop poles, continuous with the full-order controller (the
  // separation principle: the regulator's and the estimator's poles) and
  // discrete with the reduced, discretised one (what runs).
  const StateSpace loop_full = feedback(g.plant, r.controller_full, -1);
  c.design["closed_loop_poles_full_continuous"] = cplx(loop_full.A.eigenvalues());
  generic_lqg_extras(g, r, c.design);
  const auto dplant = c2d_zoh(g.plant, g.spec.ts_s);
  c.controller.plant_hash = plant_hash(dplant);
  // The plant is stable on its own: the LQG closes a loop around it.
  const LoopCheck check = check_loop(dplant, r.controller_discrete);
  c.design["closed_loop_poles_discrete"] = cplx(check.stability.poles);
  c.checks = to_json(check);
  return c;
}

// `reduce-system` (the CLI's `reduce` with a system): a continuous system to a lower order, by balanced truncation,
// singular perturbation (DC gain kept) or to a minimal realisation (the
// states with Hankel singular values below n eps hsv(0) dropped). An unstable
// system keeps its unstable part exactly (reduce_stable_part).
json reduce_command(const json& req) {
  if (!req.contains("system")) throw ConfigError("/system", "required: the continuous state space {A, B, C, D} to reduce");
  const StateSpace sys = state_space_from_json(req.at("system"), "/system");
  check_size(sys, kMaxReduceStates, "/system", "reduce");
  const auto n = sys.A.rows();
  const std::string method = req.value("method", std::string("singular-perturbation"));
  if (method != "minimal" && !req.contains("order"))
    throw ConfigError("/order", "required for " + method + " (0 <= order <= " + std::to_string(n) + ")");
  const Eigen::Index order = method == "minimal" ? n : req.at("order").get<Eigen::Index>();
  if (order < 0 || order > n)
    throw ConfigError("/order", "must be in [0, n = " + std::to_string(n) + "], got " + std::to_string(order));
  const ReductionMethod how = method == "singular-perturbation" ? ReductionMethod::kSingularPerturbation
                                                                : ReductionMethod::kTruncation;
  const bool stable = n == 0 || sys.A.eigenvalues().real().maxCoeff() < 0;
  const ReductionResult red = stable ? reduce(sys, order, how) : reduce_stable_part(sys, order, how);
  auto dc = [](const StateSpace& s) -> json {
    Eigen::FullPivLU<Mat> lu(s.A);
    if (!lu.isInvertible()) return nullptr;
    return matrix_to_json(Mat(s.D - s.C * lu.solve(s.B)));
  };
  return {{"method", method},
          {"order", red.sys.n_states()},
          {"original_order", n},
          {"system", ss_json(red.sys)},
          {"hsv", vec(red.hsv)},
          {"error_bound", red.error_bound},
          {"hinf_error", red.hinf_error},
          {"hinf_error_freq_rad_s", red.hinf_error_freq_rad_s},
          {"unstable_order", red.unstable_order},
          {"dc_gain", {{"original", dc(sys)}, {"reduced", dc(red.sys)}}}};
}

/// The request's `lqg` object (defaults: LQG1 of Table 2).
rotor::RotorLqgOptions rotor_lqg_options(const json& req) {
  rotor::RotorLqgOptions o;
  if (!req.contains("lqg")) return o;
  const auto& j = req.at("lqg");
  if (j.contains("preset")) o.preset = rotor::lqg_preset_from_string(j.at("preset").get<std::string>(), "/lqg/preset");
  o.q_first = j.value("q_first", o.q_first);
  o.q_second = j.value("q_second", o.q_second);
  o.q_rest = j.value("q_rest", o.q_rest);
  o.r = j.value("r", o.r);
  o.qe_scale = j.value("qe_scale", o.qe_scale);
  o.re = j.value("re", o.re);
  o.gn_scale = j.value("gn_scale", o.gn_scale);
  o.plant_order = j.value("plant_order", o.plant_order);
  o.reduced_order = j.value("reduced_order", o.reduced_order);
  o.output_scale = j.value("output_scale", o.output_scale);
  return o;
}

ControllerFile rotor_lqg_file(const RotorCase& rc, const rotor::RotorLqgOptions& o) {
  const auto d = rotor::design_rotor_lqg(rc.plant, rc.pid, o, rc.loop);
  ControllerFile c;
  c.controller.name = std::string("PID+") + rotor::to_string(o.preset);
  c.controller.kind = "pid+lqg";
  c.controller.ts_s = rc.loop.ts_s;
  c.controller.pid = rc.pid;
  c.controller.state_space = d.lqg.controller_discrete;
  c.design = {{"preset", rotor::to_string(o.preset)}, {"loop", loop_json(rc.loop)},
              {"weights", {{"q_first", o.q_first}, {"q_second", o.q_second}, {"q_rest", o.q_rest}, {"r", o.r},
                           {"qe_scale", o.qe_scale}, {"re", o.re}, {"gn_scale", o.gn_scale},
                           {"output_scale", o.output_scale}}},
              {"resonance_hz", d.resonance_hz}, {"design_plant_states", d.design_plant.n_states()},
              {"full_order", d.lqg.controller_full.n_states()}, {"reduced_order", d.lqg.controller_reduced.n_states()},
              {"hsv_plant", vec(d.lqg.hsv_plant)}, {"hsv_controller", vec(d.lqg.hsv_controller)},
              {"error_bound", d.lqg.error_bound}, {"hinf_error", d.lqg.hinf_error},
              {"lqr_residual", d.lqg.lqr_residual}, {"kalman_residual", d.lqg.kalman_residual},
              {"controller_unstable_poles", d.lqg.controller_unstable_poles}, {"verdict", lqg_verdict(d.check)}};
  c.controller.plant_hash = plant_hash(rc.plant.discrete);
  c.checks = to_json(d.check);
  return c;
}

// check: the controller file against a plant, the request's (discretised at
// the controller's sample time) or the rotor's with the controller's PID.
json check_json(const json& req) {
  if (!req.contains("controller")) throw ConfigError("/controller", "required: the controller file to check");
  const rotor::Controller c = controller_from_json(req.at("controller"), "/controller");
  DiscreteStateSpace plant;
  if (req.contains("plant")) {
    plant = c2d_zoh(state_space_from_json(req.at("plant"), "/plant"), c.ts_s);
  } else {
    json r2 = req;
    r2["loop"] = req.value("loop", json::object());
    r2["loop"]["ts_s"] = c.ts_s;
    r2["pid"] = pid_json(c.pid.empty() ? rotor::paper_rig_pid() : c.pid);
    plant = rotor_case(r2).plant.discrete;
  }
  const auto check = check_loop(plant, rotor::controller_realization(c, plant.n_outputs()));
  json out = to_json(check);
  out["plant_hash"] = plant_hash(plant);
  out["designed_for_this_plant"] = !c.plant_hash.empty() && c.plant_hash == plant_hash(plant);
  return out;
}

}  // namespace

json run_design_command(const std::string& cmd, const json& req) {
  validate_schema("design_request", req);
  if (cmd == "design-pid") return to_json(pid_file(rotor_case(req)));
  if (cmd == "campbell-cl") return campbell_cl(req);
  if (cmd == "design-lqg") {
    if (req.contains("plant")) return to_json(generic_lqg_file(generic_lqg_request(req)));
    const RotorCase rc = rotor_case(req);
    return to_json(rotor_lqg_file(rc, rotor_lqg_options(req)));
  }
  if (cmd == "check") return check_json(req);
  if (cmd == "reduce-system") return reduce_command(req);
  throw ConfigError("", "unknown command '" + cmd + "'");
}

}  // namespace amb::codec
