#include "numerics/model/torsion.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "numerics/model/fem.hpp"
#include "rt/core/error.hpp"
#include "rt/core/units.hpp"

namespace amb::model {

namespace {

void add_bar(Mat& K, Mat& M, int left, double k, double m) {
  K(left, left) += k;
  K(left + 1, left + 1) += k;
  K(left, left + 1) -= k;
  K(left + 1, left) -= k;
  M(left, left) += m / 3;
  M(left + 1, left + 1) += m / 3;
  M(left, left + 1) += m / 6;
  M(left + 1, left) += m / 6;
}

Vec frequencies(const Mat& K, const Mat& M, const char* what) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(K, M, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) throw NumericError(std::string("torsional_axial_modes: ") + what + " eigensolver failed");
  return es.eigenvalues().unaryExpr([](double l) { return std::sqrt(std::max(l, 0.0)); });
}

}  // namespace

TorsionalAxialModel assemble_torsional_axial(const RotorDescription& r) {
  // The lateral model's mesh and elements (sections, sleeves, effective
  // diameters resolved once, in one place).
  const FemModel lat = assemble(r);
  const int n = lat.n_nodes();
  TorsionalAxialModel t;
  t.node_z_m = lat.node_z_m;
  t.M_torsion = t.K_torsion = t.M_axial = t.K_axial = Mat::Zero(n, n);
  for (const auto& el : lat.elements) {
    const auto& mat = r.material(r.sections[static_cast<size_t>(el.section)].material);
    const double G = mat.youngs_modulus_pa / (2 * (1 + mat.poisson_ratio));
    const double Do = el.stiffness_outer_d_m, Di = el.stiffness_inner_d_m, L = el.length_m;
    const double J = kPi / 32 * (Do * Do * Do * Do - Di * Di * Di * Di), A = kPi / 4 * (Do * Do - Di * Di);
    add_bar(t.K_torsion, t.M_torsion, el.node_left, G * J / L, 2 * el.rotary_per_length_kg_m * L);
    add_bar(t.K_axial, t.M_axial, el.node_left, mat.youngs_modulus_pa * A / L, el.mass_per_length_kg_m * L);
  }
  for (size_t i = 0; i < r.disks.size(); ++i) {
    const auto& d = r.disks[i];
    const int k = lat.disk_nodes[i];
    double mass, ip;
    if (d.mass_kg) {
      mass = *d.mass_kg;
      ip = *d.polar_inertia_kg_m2;
    } else {
      const double D = *d.outer_diameter_m, di = d.inner_diameter_m.value_or(0.0), h = *d.thickness_m;
      mass = r.material(d.material).density_kg_m3 * kPi / 4 * (D * D - di * di) * h;
      ip = mass * (D * D + di * di) / 8.0;
    }
    t.M_torsion(k, k) += ip;
    t.M_axial(k, k) += mass;
  }
  for (const auto& p : r.point_masses) {
    const int k = lat.node_at(p.position_m);
    t.M_axial(k, k) += p.mass_kg;
  }
  if (r.coupling) {
    const int k = lat.coupling_node;
    t.K_torsion(k, k) += r.coupling->k_torsional_nm_rad;
    t.K_axial(k, k) += r.coupling->k_axial_n_m;
  }
  return t;
}

TorsionalAxialModes torsional_axial_modes(const TorsionalAxialModel& t) {
  return {frequencies(t.K_torsion, t.M_torsion, "torsional"), frequencies(t.K_axial, t.M_axial, "axial")};
}

}  // namespace amb::model
