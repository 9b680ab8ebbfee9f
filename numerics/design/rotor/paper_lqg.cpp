#include "numerics/design/rotor/paper_lqg.hpp"

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/balance.hpp"
#include "numerics/design/interconnect.hpp"
#include "numerics/design/modal.hpp"

namespace amb::design::rotor {

LqgPreset lqg_preset_from_string(const std::string& s, const std::string& field) {
  if (s == "LQG1" || s == "lqg1") return LqgPreset::kLqg1;
  if (s == "LQG2" || s == "lqg2") return LqgPreset::kLqg2;
  throw ConfigError(field, "unknown LQG preset '" + s + "' (LQG1, LQG2)");
}

const char* to_string(LqgPreset p) { return p == LqgPreset::kLqg1 ? "LQG1" : "LQG2"; }

RotorLqgDesign design_rotor_lqg(const PlanePlant& plant, const std::vector<PidAxis>& pid,
                                const RotorLqgOptions& o, const DigitalLoop& loop) {
  if (!(o.q_first >= 0 && o.q_second >= 0 && o.q_rest >= 0)) throw ConfigError("/q_first", "weights must be >= 0");
  if (!(o.r > 0)) throw ConfigError("/r", "must be > 0");
  if (!(o.re > 0)) throw ConfigError("/re", "must be > 0");
  if (!(o.qe_scale > 0)) throw ConfigError("/qe_scale", "must be > 0");
  if (!(o.gn_scale > 0)) throw ConfigError("/gn_scale", "must be > 0");
  RotorLqgDesign d;
  const auto stab = pid_stabilised(plant, pid);
  const Eigen::Index n = stab.continuous.n_states();
  if (!(o.output_scale > 0)) throw ConfigError("/output_scale", "must be > 0");
  StateSpace scaled = stab.continuous;
  scaled.C *= o.output_scale;
  scaled.D *= o.output_scale;
  if (o.plant_order > 0 && o.plant_order < n) {
    d.design_plant = reduce(scaled, o.plant_order, ReductionMethod::kSingularPerturbation).sys;
  } else {
    d.design_plant = scaled;
  }
  const ModalResult modal = modal_form(d.design_plant);
  const double f_max = 0.25 / loop.ts_s;
  for (Eigen::Index b = 0; b < modal.n_blocks(); ++b) {
    const double f = modal.omega_n_rad_s(b) / (2 * kPi);
    if (modal.block_size[static_cast<size_t>(b)] == 2 && modal.zeta(b) < 0.5 && f < f_max) {
      d.resonance_blocks.push_back(b);
      d.resonance_hz.push_back(f);
    }
  }
  if (d.resonance_blocks.empty()) throw ConfigError("/plant", "the stabilised plant shows no resonance to weight");
  auto block = [](double v, Eigen::Index size) {
    return size == 2 ? Mat(Mat::Constant(2, 2, v)) : Mat(Mat::Constant(1, 1, v));
  };
  LqgSpec spec;
  for (Eigen::Index b = 0; b < modal.n_blocks(); ++b) {
    const Eigen::Index size = modal.block_size[static_cast<size_t>(b)];
    double v = o.q_rest;
    if (b == d.resonance_blocks[0]) v = o.q_first;
    if (o.preset == LqgPreset::kLqg2)
      for (size_t k = 1; k < 3 && k < d.resonance_blocks.size(); ++k)
        if (b == d.resonance_blocks[k]) v = o.q_second;
    spec.q_mod.push_back(block(v, size));
  }
  const Eigen::Index nu = d.design_plant.n_inputs(), ny = d.design_plant.n_outputs();
  spec.r = o.r * Mat::Identity(nu, nu);
  spec.re = o.re * Mat::Identity(ny, ny);
  spec.qe_scale = o.qe_scale;
  spec.gn_scale = o.gn_scale;
  if (o.reduced_order > d.design_plant.n_states())
    throw ConfigError("/lqg/reduced_order", "is " + std::to_string(o.reduced_order) + ", above the design plant's " +
                                                std::to_string(d.design_plant.n_states()) + " states (/lqg/plant_order)");
  spec.reduced_order = o.reduced_order;
  spec.ts_s = loop.ts_s;
  spec.discretization = ControllerDiscretization::kTustin;
  d.lqg = design_lqg(d.design_plant, spec);
  // Back to metres at the controller input (v = K(s) * (scale * y)).
  for (auto* c : {&d.lqg.controller_full, &d.lqg.controller_reduced}) {
    c->B *= o.output_scale;
    c->D *= o.output_scale;
  }
  d.lqg.controller_discrete.B *= o.output_scale;
  d.lqg.controller_discrete.D *= o.output_scale;
  d.pid_plus_lqg = parallel(pid_realization(pid), d.lqg.controller_discrete);
  d.check = check_loop(plant.discrete, d.pid_plus_lqg);
  return d;
}

}  // namespace amb::design::rotor
