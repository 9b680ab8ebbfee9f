#include "rt/plant/plant_layout.hpp"

#include <algorithm>

namespace amb::plant {

PlantLayout plant_layout(const ModalSystem& sys, const PlantOptions& o) {
  validate(sys);
  validate(o, sys);
  PlantLayout l;
  l.n = sys.n();
  l.nc = sys.n_channels();
  l.nm = sys.n_monitored();
  l.amplifier_lag = o.amplifier_bandwidth_hz > 0;
  l.sensor_lag = o.sensor_bandwidth_hz > 0;
  l.split_delay = o.input_delay_fraction > 0;
  l.coil_offset = 2 * l.n;
  l.sensor_offset = l.coil_offset + (l.amplifier_lag ? l.nc : 0);
  l.n_states = l.sensor_offset + (l.sensor_lag ? l.nc : 0);
  return l;
}

void split_disturbances(const std::vector<ForceDisturbance>& disturbances, std::vector<ForceDisturbance>& steps,
                        std::vector<ForceDisturbance>& sines) {
  steps.clear();
  sines.clear();
  for (const auto& d : disturbances) (d.kind == ForceDisturbance::Kind::kStep ? steps : sines).push_back(d);
}

Vec force_shape(const Mat& force_x, const Mat& force_y, const ForceDisturbance& d) {
  return d.axis == Axis::kX ? Vec(force_x.col(d.node)) : Vec(force_y.col(d.node));
}

CVec unbalance_shape(const Mat& force_x, const Mat& force_y, const std::vector<model::Unbalance>& unbalance) {
  CVec q = CVec::Zero(force_x.rows());
  const cdouble I(0.0, 1.0);
  for (const auto& u : unbalance)
    q += u.mass_eccentricity_kg_m * std::exp(I * u.phase_rad) *
         (force_x.col(u.node).cast<cdouble>() - I * force_y.col(u.node).cast<cdouble>());
  return q;
}

double modal_frequency_rad_s(const ModalSystem& sys, int j) { return std::sqrt(std::abs(sys.K(j, j) / sys.M(j, j))); }

double max_modal_frequency_rad_s(const ModalSystem& sys) {
  double wmax = 1.0;
  for (int j = 0; j < sys.n(); ++j) wmax = std::max(wmax, modal_frequency_rad_s(sys, j));
  return wmax;
}

}  // namespace amb::plant
