#include "app/codec/calibration_json.hpp"

#include <cmath>

#include "app/codec/campaign_commands.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"
#include "numerics/model/presets.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {

using nlohmann::json;
using namespace amb::calibration;

namespace {

json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(); }

std::vector<Parameter> parameters_of(const json& req) {
  std::vector<Parameter> out;
  if (req.contains("parameters")) {
    for (const auto& p : req.at("parameters")) {
      Parameter q{p.at("path").get<std::string>(), {}, {}, Scale::kAuto};
      const double lo = p.value("lower", 0.0), hi = p.value("upper", 0.0);
      if (p.contains("lower") || p.contains("upper")) {
        if (!(lo == 0 && hi == 0)) {  // 0, 0 meant "the default bounds" before: still does
          q.lower = lo;
          q.upper = hi;
        }
      }
      const std::string s = p.value("scale", std::string("auto"));
      q.scale = s == "log" ? Scale::kLog : (s == "linear" ? Scale::kLinear : Scale::kAuto);
      out.push_back(q);
    }
  } else if (req.contains("preset")) {
    for (const auto& p : model::paper_update_parameters()) {
      Parameter q{p.path, {}, {}, Scale::kAuto};
      if (!(p.lower == 0 && p.upper == 0)) {
        q.lower = p.lower;
        q.upper = p.upper;
      }
      out.push_back(q);
    }
  } else {
    throw ConfigError("/parameters", "required (which parameters to fit)");
  }
  return out;
}

int plane_of(const json& j, const model::RotorDescription& rotor, const std::string& field) {
  if (j.is_number_integer()) return j.get<int>();
  const auto name = j.get<std::string>();
  for (size_t k = 0; k < rotor.monitor_planes.size(); ++k)
    if (rotor.monitor_planes[k].name == name) return static_cast<int>(k);
  throw ConfigError(field, "no monitor plane named '" + name + "'");
}

Measurement measurement_of(const json& x, const std::string& f, const model::RotorDescription& rotor) {
  Measurement m;
  m.field = f;
  m.weight = x.value("weight", 1.0);
  if (x.contains("sigma")) m.sigma = x.at("sigma").get<double>();
  const std::string kind = x.value("kind", std::string("natural_frequency"));
  if (kind == "natural_frequency") {
    m.what = NaturalFrequency{x.at("mode").get<int>(), x.at("freq_hz").get<double>()};
  } else if (kind == "critical_speed") {
    const std::string w = x.value("whirl", std::string("forward"));
    m.what = CriticalSpeed{x.value("index", 1), w == "backward" ? model::Whirl::kBackward : model::Whirl::kForward,
                           x.at("speed_rpm").get<double>()};
  } else if (kind == "frf") {
    FrfEntry e;
    e.freq_hz = x.at("freq_hz").get<double>();
    e.output = x.at("output").get<int>();
    e.input = x.at("input").get<int>();
    e.speed_rpm = x.value("speed_rpm", 0.0);
    e.transfer = x.value("transfer", std::string("plant")) == "pid-stabilised" ? FrfTransfer::kPidStabilised
                                                                              : FrfTransfer::kPlant;
    if (x.contains("value") == x.contains("magnitude"))
      throw ConfigError(f, "give the entry as value [re, im] or as magnitude (and phase_deg)");
    if (x.contains("value")) {
      e.value = {x.at("value")[0].get<double>(), x.at("value")[1].get<double>()};
    } else {
      e.value = std::polar(x.at("magnitude").get<double>(), x.value("phase_deg", 0.0) * kPi / 180.0);
    }
    m.what = e;
  } else {
    AmplitudeRatio a;
    a.speed_rpm = x.at("speed_rpm").get<double>();
    a.plane = plane_of(x.at("plane"), rotor, f + "/plane");
    a.reference_plane = plane_of(x.at("reference_plane"), rotor, f + "/reference_plane");
    a.ratio = x.at("ratio").get<double>();
    if (x.contains("unbalance_position_m")) a.unbalance_position_m = x.at("unbalance_position_m").get<double>();
    m.what = a;
  }
  return m;
}

std::vector<Measurement> measurements_of(const json& req, const model::RotorDescription& rotor) {
  std::vector<Measurement> out;
  for (const char* key : {"measured", "measurements"}) {
    if (!req.contains(key)) continue;
    const auto& list = req.at(key);
    for (size_t i = 0; i < list.size(); ++i)
      out.push_back(measurement_of(list[i], "/" + std::string(key) + "/" + std::to_string(i), rotor));
  }
  if (out.empty() && req.contains("preset")) {
    const auto test = model::paper_impulse_test();
    for (size_t i = 0; i < test.size(); ++i) {
      Measurement m;
      m.what = NaturalFrequency{test[i].mode, test[i].freq_hz};
      m.weight = test[i].weight;
      m.field = "/measured/" + std::to_string(i);
      out.push_back(m);
    }
  }
  if (out.empty()) throw ConfigError("/measured", "required (measured natural frequencies, or measurements)");
  return out;
}

// The PID the operating data were taken under: "pid" as design requests take
// it, a controller file's PID part, or the paper PID.
std::vector<design::PidAxis> pid_of(const json& req, size_t n_amb) {
  if (req.contains("pid") && req.contains("controller"))
    throw ConfigError("/pid", "give pid or controller, not both");
  design::rotor::Controller cf;
  if (req.contains("pid")) {
    json file = {{"format", "amb-controller/1"}, {"kind", "pid"}, {"ts_s", design::rotor::paper_rig_loop().ts_s},
                 {"pid", json::array()}};
    for (const auto& p : req.at("pid")) {
      json q = p;
      if (!q.contains("derivative_cutoff_hz")) q["derivative_cutoff_hz"] = 2000.0;
      if (!q.contains("output_limit")) q["output_limit"] = 2.0;
      file["pid"].push_back(q);
    }
    cf = controller_from_json(file, "");  // errors point at /pid/i/... as in the request
  } else {
    cf = request_controller(req);
    if (cf.state_space)
      throw ConfigError("/controller/state_space",
                        "calibration uses the controller's PID part only (the closed-loop Campbell diagram is "
                        "defined for PID loops): give a pid or pid-kind controller");
  }
  std::vector<design::PidAxis> pid = cf.pid;
  if (n_amb > 1 && pid.size() == 1) pid.resize(n_amb, pid.front());
  if (pid.size() != n_amb)
    throw ConfigError(req.contains("pid") ? "/pid" : "/controller/pid",
                      "needs one PID per AMB (" + std::to_string(n_amb) + "), got " + std::to_string(pid.size()));
  return pid;
}

Options options_of(const json& req, const model::RotorDescription& rotor, model::Boundary b) {
  Options o;
  o.boundary = b;
  if (!rotor.ambs.empty()) o.pid = pid_of(req, rotor.ambs.size());
  const json c = req.value("calibration", json::object());
  o.campbell_max_rpm = c.value("campbell_max_rpm", o.campbell_max_rpm);
  o.campbell_step_rpm = c.value("campbell_step_rpm", o.campbell_step_rpm);
  o.campbell_branches = c.value("branches", o.campbell_branches);
  o.basis_modes = c.value("basis_modes", o.basis_modes);
  o.undetermined_threshold = c.value("undetermined_threshold", o.undetermined_threshold);
  o.max_evaluations = c.value("max_evaluations", o.max_evaluations);
  return o;
}

}  // namespace

CalibrationRequest calibration_request(const json& req, const model::RotorDescription& rotor, model::Boundary b) {
  CalibrationRequest cr;
  cr.parameters = parameters_of(req);
  cr.measurements = measurements_of(req, rotor);
  cr.options = options_of(req, rotor, b);
  model::RotorDescription probe = rotor;
  for (size_t k = 0; k < cr.parameters.size(); ++k)
    (void)model::parameter_ref(probe, cr.parameters[k].path, "/parameters/" + std::to_string(k) + "/path");
  for (const auto& m : cr.measurements)
    if (!std::holds_alternative<NaturalFrequency>(m.what) && rotor.ambs.empty())
      throw ConfigError(m.field, "operating data need a rotor with AMBs");
  return cr;
}

void check_update_request(const json& req) {
  const model::RotorDescription rotor = request_rotor(req);
  const auto b = req.contains("boundary") ? boundary_from_string(req.at("boundary").get<std::string>(), "/boundary")
                                          : model::Boundary::kFreeFree;
  (void)calibration_request(req, rotor, b);
}

namespace {

json parameter_json(const ParameterEstimate& p) {
  json j = {{"path", p.path}, {"initial", p.initial}, {"value", p.value}, {"lower", p.lower}, {"upper", p.upper},
            {"scale", p.log_scale ? "log" : "linear"}, {"determined", p.determined}, {"at_bound", p.at_bound}};
  if (p.std_error) j["std_error"] = *p.std_error;
  if (p.ci95_low && p.ci95_high) j["ci95"] = {*p.ci95_low, *p.ci95_high};
  if (p.std_error_stated) j["std_error_stated"] = *p.std_error_stated;
  if (!p.note.empty()) j["note"] = p.note;
  return j;
}

json prediction_json(const PredictionRow& r) {
  const auto pct = [&](double v) { return finite_or_null(100.0 * (v / r.measured - 1.0)); };
  json j = {{"kind", r.kind}, {"field", r.field}, {"measured", r.measured}, {"initial", r.initial},
            {"fitted", r.fitted}, {"initial_error_pct", pct(r.initial)}, {"fitted_error_pct", pct(r.fitted)},
            {"weight", r.weight}, {"available", r.available}};
  if (r.kind == "frf")
    j["phase_deg"] = {{"measured", r.measured_phase_deg}, {"initial", r.initial_phase_deg},
                      {"fitted", r.fitted_phase_deg}};
  return j;
}

json identifiability_json(const Result& r) {
  json und = json::array(), names = json::array();
  for (const auto& u : r.undetermined) {
    json comb = json::array();
    for (size_t k = 0; k < u.components.size(); ++k)
      if (std::abs(u.components[k]) > 1e-3) comb.push_back({{"path", r.parameters[k].path}, {"component", u.components[k]}});
    und.push_back({{"singular_value", u.singular_value}, {"combination", comb}});
  }
  for (const auto& p : r.parameters)
    if (!p.determined) names.push_back(p.path);
  json sv = json::array();
  for (Eigen::Index j = 0; j < r.singular_values.size(); ++j) sv.push_back(r.singular_values(j));
  return {{"threshold", r.threshold}, {"singular_values", sv}, {"undetermined", und},
          {"undetermined_parameters", names}};
}

}  // namespace

json to_json(const Result& r, const std::vector<Measurement>& ms) {
  json j;
  j["parameters"] = json::array();
  for (const auto& p : r.parameters) j["parameters"].push_back(parameter_json(p));
  j["modes"] = json::array();
  j["measurements"] = json::array();
  for (size_t i = 0; i < ms.size(); ++i) {
    const auto& row = r.predictions[i];
    j["measurements"].push_back(prediction_json(row));
    if (const auto* f = std::get_if<NaturalFrequency>(&ms[i].what))
      j["modes"].push_back({{"mode", f->mode}, {"measured_hz", row.measured}, {"initial_hz", row.initial},
                            {"updated_hz", row.fitted}, {"initial_error_pct", 100.0 * (row.initial / row.measured - 1.0)},
                            {"updated_error_pct", 100.0 * (row.fitted / row.measured - 1.0)}});
  }
  j["correlation"] = json::array();
  for (Eigen::Index a = 0; a < r.correlation.rows(); ++a) {
    json row = json::array();
    for (Eigen::Index b = 0; b < r.correlation.cols(); ++b) row.push_back(finite_or_null(r.correlation(a, b)));
    j["correlation"].push_back(row);
  }
  j["identifiability"] = identifiability_json(r);
  j["statistics"] = {{"residuals", r.residuals},         {"parameters", r.parameters.size()},
                     {"dof", r.dof},                     {"variance_source", r.variance_source},
                     {"variance_factor", r.variance_factor}, {"quantile95", r.quantile95},
                     {"evaluations", r.evaluations},     {"solver_status", r.solver_status}};
  j["iterations"] = r.iterations;
  j["initial_cost"] = r.initial_cost;
  j["final_cost"] = r.final_cost;
  j["updated_rotor"] = to_json(r.updated);
  return j;
}

}  // namespace amb::codec
