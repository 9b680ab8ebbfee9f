// Decoding a sweep request: the explicit base, the parameters and their
// pointers, the sample values (see sweep.hpp for why the base is made
// explicit first).
#include <cmath>

#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"
#include "app/codec/sweep.hpp"
#include "numerics/design/rotor/paper_lqg.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/model/amb.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

// The rotor as a description with every AMB's kx and ki explicit.
json explicit_rotor(const json& req) {
  json mreq = json::object();
  if (req.contains("rotor")) mreq["rotor"] = req.at("rotor");
  if (req.contains("preset")) mreq["preset"] = req.at("preset");
  if (mreq.empty()) mreq["preset"] = "paper-rig";
  model::RotorDescription rotor = request_rotor(mreq);
  for (auto& a : rotor.ambs) {
    const auto lin = model::amb_gains(a);
    a.kx_n_m = lin.kx_n_m;
    a.ki_n_a = lin.ki_n_a;
  }
  return to_json(rotor);
}

json explicit_loop(const json& req) {
  const auto l = design::rotor::paper_rig_loop();
  json loop = {{"ts_s", l.ts_s}, {"computation_delay_samples", l.computation_delay_samples},
               {"amplifier_bandwidth_hz", l.amplifier_bandwidth_hz}, {"sensor_bandwidth_hz", l.sensor_bandwidth_hz},
               {"pade_order", l.pade_order}};
  if (req.contains("loop")) loop.update(req.at("loop"));
  return loop;
}

json explicit_lqg(const json& lqg) {
  const design::rotor::RotorLqgOptions o;
  json j = {{"q_first", o.q_first}, {"q_second", o.q_second}, {"q_rest", o.q_rest}, {"r", o.r},
            {"qe_scale", o.qe_scale}, {"re", o.re}, {"gn_scale", o.gn_scale},
            {"plant_order", o.plant_order}, {"reduced_order", o.reduced_order}, {"output_scale", o.output_scale}};
  j.update(lqg);
  return j;
}

json explicit_base(const json& base) {
  json b = base;
  json& req = b.at("request");
  validate_schema("design_request", req, "/base/request");
  if (req.contains("plant")) throw ConfigError("/base/request/plant", "a sweep studies rotor plants (rotor or preset)");
  try {
    req["rotor"] = explicit_rotor(req);
  } catch (const ConfigError& e) {
    throw ConfigError("/base/request" + e.field(), e.detail());
  }
  req.erase("preset");
  req["loop"] = explicit_loop(req);
  if (req.contains("lqg")) req["lqg"] = explicit_lqg(req.at("lqg"));
  return b;
}

sweep::Distribution distribution_of(const json& j, const std::string& field) {
  sweep::Distribution d;
  const std::string type = j.at("type").get<std::string>();
  d.mean = j.value("mean", 0.0);
  d.std = j.value("std", 0.0);
  d.low = j.value("low", 0.0);
  d.high = j.value("high", 0.0);
  if (type == "uniform") {
    d.kind = sweep::DistributionKind::kUniform;
    if (!j.contains("low") || !j.contains("high") || !(d.high > d.low))
      throw ConfigError(field, "uniform needs low < high");
  } else if (type == "normal") {
    if (!j.contains("mean") || !j.contains("std")) throw ConfigError(field, "normal needs mean and std");
  } else {
    d.kind = sweep::DistributionKind::kTruncatedNormal;
    if (!j.contains("ci95")) throw ConfigError(field + "/ci95", "truncated_normal needs its 95 % interval ci95");
    d.low = j.at("ci95")[0].get<double>();
    d.high = j.at("ci95")[1].get<double>();
    if (!(d.high > d.low)) throw ConfigError(field + "/ci95", "needs low < high");
    d.mean = j.value("mean", 0.5 * (d.low + d.high));
    d.std = j.value("std", (d.high - d.low) / (2 * 1.959963984540054));
    if (!(d.mean >= d.low && d.mean <= d.high)) throw ConfigError(field + "/mean", "must lie in ci95");
  }
  if (d.kind != sweep::DistributionKind::kUniform && !(d.std > 0))
    throw ConfigError(field + "/std", "must be positive, got " + std::to_string(d.std));
  return d;
}

// The number a pointer names in the explicit base; ConfigError when it names
// nothing or something that is not a number.
const json& pointed_number(const json& base, const std::string& pointer, const std::string& field) {
  json::json_pointer p;
  try {
    p = json::json_pointer(pointer);
  } catch (const json::exception& e) {
    throw ConfigError(field, "is not a JSON pointer: " + std::string(e.what()));
  }
  if (!base.contains(p))
    throw ConfigError(field, "'" + pointer + "' names nothing in the base (after its preset, AMB gains, loop and LQG "
                             "weights are made explicit)");
  const json& v = base.at(p);
  if (!v.is_number())
    throw ConfigError(field, "'" + pointer + "' names a " + std::string(v.type_name()) + ", not a number");
  return v;
}

std::vector<double> grid_values(const json& j, const std::string& field) {
  if (j.contains("values")) return j.at("values").get<std::vector<double>>();
  if (!j.contains("range")) throw ConfigError(field + "/values", "a full-grid parameter needs values or range");
  const auto& r = j.at("range");
  const int n = r.value("count", 0);
  if (n < 1) throw ConfigError(field + "/range/count", "a full grid needs the count of its points");
  std::vector<double> v;
  const double a = r.at("from").get<double>(), b = r.at("to").get<double>();
  for (int k = 0; k < n; ++k) v.push_back(n == 1 ? a : a + (b - a) * k / (n - 1));
  return v;
}

SweepParameter parameter_of(const json& j, size_t i, const json& base, SweepMethod method) {
  const std::string field = "/parameters/" + std::to_string(i);
  SweepParameter p;
  if (j.contains("pointer") == j.contains("pointers")) throw ConfigError(field, "give pointer or pointers");
  p.pointers = j.contains("pointer") ? std::vector<std::string>{j.at("pointer").get<std::string>()}
                                     : j.at("pointers").get<std::vector<std::string>>();
  p.name = j.value("name", p.pointers.front());
  p.relative = j.value("relative", false);
  p.power = j.value("power", 1.0);
  for (size_t k = 0; k < p.pointers.size(); ++k) {
    const std::string f = j.contains("pointer") ? field + "/pointer" : field + "/pointers/" + std::to_string(k);
    const json& v = pointed_number(base, p.pointers[k], f);
    if (k == 0) p.integer = v.is_number_integer();
    p.base_values.push_back(v.get<double>());
  }
  if (method == SweepMethod::kMonteCarlo) {
    if (!j.contains("distribution")) throw ConfigError(field + "/distribution", "a monte-carlo parameter needs one");
    p.distribution = distribution_of(j.at("distribution"), field + "/distribution");
  } else if (method == SweepMethod::kFullGrid) {
    p.values = grid_values(j, field);
  } else {
    if (!j.contains("range")) throw ConfigError(field + "/range", "a latin-hypercube parameter needs its range");
    p.from = j.at("range").at("from").get<double>();
    p.to = j.at("range").at("to").get<double>();
  }
  return p;
}

SweepMethod method_of(const std::string& m) {
  if (m == "full-grid") return SweepMethod::kFullGrid;
  if (m == "latin-hypercube") return SweepMethod::kLatinHypercube;
  return SweepMethod::kMonteCarlo;
}

std::size_t sample_count(const SweepSpec& s, const json& req) {
  if (s.method != SweepMethod::kFullGrid) {
    if (!req.at("sampling").contains("samples")) throw ConfigError("/sampling/samples", "required for this method");
    return req.at("sampling").at("samples").get<std::size_t>();
  }
  double n = 1;
  for (const auto& p : s.parameters) n *= static_cast<double>(p.values.size());
  if (n > static_cast<double>(kMaxSweepSamples))
    throw ConfigError("/parameters", "the full grid has " + std::to_string(static_cast<long long>(n)) +
                                         " points, more than the limit of 1000000 samples");
  return static_cast<std::size_t>(n);
}

SlurmOptions slurm_of(const json& e) {
  SlurmOptions o;
  o.tasks = e.value("tasks", o.tasks);
  o.retries = e.value("retries", o.retries);
  o.work_dir = e.value("work_dir", o.work_dir);
  o.amb_path = e.value("amb", o.amb_path);
  o.partition = e.value("partition", o.partition);
  o.poll_s = e.value("poll_s", o.poll_s);
  o.timeout_s = e.value("timeout_s", o.timeout_s);
  o.threads_per_task = e.value("threads_per_task", o.threads_per_task);
  if (e.value("kind", "local") == "slurm" && o.work_dir.empty())
    throw ConfigError("/executor/work_dir", "the slurm executor needs a directory the array tasks share");
  return o;
}

std::string evaluate_of(const json& req) {
  if (req.contains("controller")) return "check";
  return req.contains("lqg") ? "design-lqg" : "design-pid";
}

SweepShard shard_of(const json& sh, std::size_t samples) {
  const bool range = sh.contains("first") || sh.contains("count"), indexed = sh.contains("index") || sh.contains("of");
  if (range == indexed) throw ConfigError("/shard", "give first and count, or index and of");
  SweepShard s;
  if (indexed) {
    if (!sh.contains("index") || !sh.contains("of")) throw ConfigError("/shard", "index needs of, and of needs index");
    const auto k = sh.at("index").get<std::size_t>(), n = sh.at("of").get<std::size_t>();
    if (k >= n) throw ConfigError("/shard/index", "must be below of (" + std::to_string(n) + ")");
    s = shard_range(samples, k, n);
  } else {
    if (!sh.contains("first") || !sh.contains("count")) throw ConfigError("/shard", "first needs count");
    s = {sh.at("first").get<std::size_t>(), sh.at("count").get<std::size_t>(), ""};
  }
  s.results_file = sh.at("results_file").get<std::string>();
  if (s.first + s.count > samples)
    throw ConfigError("/shard/count", "the shard ends after the sweep's last sample (" + std::to_string(samples) + ")");
  return s;
}


}  // namespace

SweepSpec sweep_spec_from_json(const json& req) {
  validate_schema("sweep_request", req);
  SweepSpec s;
  s.source = req;
  s.base = explicit_base(req.at("base"));
  s.evaluate = evaluate_of(s.base.at("request"));
  s.method = method_of(req.at("sampling").at("method").get<std::string>());
  const auto& params = req.at("parameters");
  for (size_t i = 0; i < params.size(); ++i) s.parameters.push_back(parameter_of(params[i], i, s.base, s.method));
  s.samples = sample_count(s, req);
  s.seed = req.value("seed", std::uint64_t{0});
  s.pareto = req.value("pareto", std::vector<std::string>{});
  s.threads = req.value("threads", 0);
  const json ex = req.value("executor", json{{"kind", "local"}});
  s.executor = ex.at("kind").get<std::string>();
  s.slurm = slurm_of(ex);
  if (req.contains("shard")) s.shard = shard_of(req.at("shard"), s.samples);
  s.import_rows = req.value("import_rows", std::vector<std::string>{});
  if (s.shard && !s.import_rows.empty()) throw ConfigError("/import_rows", "a shard evaluates; import_rows does not");
  if (s.method == SweepMethod::kLatinHypercube) s.lhs_strata = sweep::latin_hypercube_strata(s.seed, s.samples, s.parameters.size());
  return s;
}

SweepShard shard_range(std::size_t samples, std::size_t k, std::size_t n) {
  const std::size_t per = (samples + n - 1) / n;
  const std::size_t first = std::min(samples, k * per);
  return {first, std::min(samples, first + per) - first, ""};
}

std::uint64_t sample_seed(const SweepSpec& spec, std::size_t i) {
  return sweep::splitmix64(sweep::splitmix64(spec.seed) ^ static_cast<std::uint64_t>(i)) >> 1;
}

std::vector<double> sample_values(const SweepSpec& spec, std::size_t i) {
  std::vector<double> v(spec.parameters.size());
  std::vector<std::size_t> grid;
  if (spec.method == SweepMethod::kFullGrid) {
    std::vector<std::size_t> counts;
    for (const auto& p : spec.parameters) counts.push_back(p.values.size());
    grid = sweep::grid_indices(i, counts);
  }
  for (size_t j = 0; j < v.size(); ++j) {
    const auto& p = spec.parameters[j];
    const double u = sweep::uniform01(spec.seed, i, j, 0);
    if (spec.method == SweepMethod::kMonteCarlo) v[j] = sweep::quantile(p.distribution, u);
    else if (spec.method == SweepMethod::kFullGrid) v[j] = p.values[grid[j]];
    else v[j] = p.from + (p.to - p.from) * (spec.lhs_strata[j][i] + u) / static_cast<double>(spec.samples);
    if (p.integer && !p.relative) v[j] = std::round(v[j]);
  }
  return v;
}

json sample_document(const SweepSpec& spec, const std::vector<double>& values) {
  json doc = spec.base;
  for (size_t j = 0; j < values.size(); ++j) {
    const auto& p = spec.parameters[j];
    for (size_t k = 0; k < p.pointers.size(); ++k) {
      const double x = p.relative ? p.base_values[k] * std::pow(values[j], p.power) : values[j];
      const json::json_pointer ptr(p.pointers[k]);
      if (p.integer) doc[ptr] = static_cast<long long>(std::llround(x));
      else doc[ptr] = x;
    }
  }
  return doc;
}

}  // namespace amb::codec
