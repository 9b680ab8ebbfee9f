#include "numerics/model/fem.hpp"

#include <algorithm>
#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/model/amb.hpp"

namespace amb::model {

double shear_coefficient(double nu, double d_outer, double d_inner) {
  const double m = d_inner / d_outer;
  const double m2 = m * m, a = (1 + m2) * (1 + m2);
  return 6.0 * (1 + nu) * a / ((7 + 6 * nu) * a + (20 + 12 * nu) * m2);
}

BeamElementMatrices timoshenko_element(double L, double E, double Gs, double kappa, double A_k,
                                       double I_k, double rhoA, double rhoI, bool shear,
                                       bool rotary) {
  BeamElementMatrices e;
  const double phi = shear ? 12.0 * E * I_k / (kappa * Gs * A_k * L * L) : 0.0;
  e.shear_parameter = phi;
  const double p2 = phi * phi, L2 = L * L;
  const double ks = E * I_k / ((1 + phi) * L2 * L);
  e.K << 12, 6 * L, -12, 6 * L,                      //
      6 * L, (4 + phi) * L2, -6 * L, (2 - phi) * L2,  //
      -12, -6 * L, 12, -6 * L,                        //
      6 * L, (2 - phi) * L2, -6 * L, (4 + phi) * L2;
  e.K *= ks;

  const double m1 = 13.0 / 35 + 7 * phi / 10 + p2 / 3, m2 = 11.0 / 210 + 11 * phi / 120 + p2 / 24,
               m3 = 9.0 / 70 + 3 * phi / 10 + p2 / 6, m4 = 13.0 / 420 + 3 * phi / 40 + p2 / 24,
               m5 = 1.0 / 105 + phi / 60 + p2 / 120, m6 = 1.0 / 140 + phi / 60 + p2 / 120;
  e.M_translational << m1, m2 * L, m3, -m4 * L,  //
      m2 * L, m5 * L2, m4 * L, -m6 * L2,         //
      m3, m4 * L, m1, -m2 * L,                   //
      -m4 * L, -m6 * L2, -m2 * L, m5 * L2;
  e.M_translational *= rhoA * L / ((1 + phi) * (1 + phi));

  const double m7 = 6.0 / 5, m8 = 1.0 / 10 - phi / 2, m9 = 2.0 / 15 + phi / 6 + p2 / 3,
               m10 = 1.0 / 30 + phi / 6 - p2 / 6;
  e.M_rotary << m7, m8 * L, -m7, m8 * L,  //
      m8 * L, m9 * L2, -m8 * L, -m10 * L2,  //
      -m7, -m8 * L, m7, -m8 * L,            //
      m8 * L, -m10 * L2, -m8 * L, m9 * L2;
  e.M_rotary *= rotary ? rhoI / ((1 + phi) * (1 + phi) * L) : 0.0;
  return e;
}

int FemModel::node_at(double z, const std::string& field) const {
  for (int i = 0; i < n_nodes(); ++i)
    if (std::abs(node_z_m[static_cast<size_t>(i)] - z) < 1e-9) return i;
  throw ConfigError(field, "no node at z = " + std::to_string(z) + " m");
}

LoadPoint FemModel::load_point(double z, const std::string& field) const {
  const double L = node_z_m.empty() ? 0.0 : node_z_m.back();
  if (node_z_m.empty() || !std::isfinite(z) || z < -1e-12 || z > L + 1e-12)
    throw ConfigError(field, "position " + std::to_string(z) + " m is outside the shaft [0, " + std::to_string(L) +
                                 "] m");
  LoadPoint p;
  p.z_m = z;
  for (int i = 0; i < n_nodes(); ++i)
    if (std::abs(node_z_m[static_cast<size_t>(i)] - z) < 1e-9) {
      p.node = i;
      p.weights(0) = 1.0;
      return p;
    }
  for (size_t e = 0; e < elements.size(); ++e) {
    const double a = node_z_m[static_cast<size_t>(elements[e].node_left)];
    const double le = elements[e].length_m;
    if (z > a && z < a + le) {
      const double x = (z - a) / le, x2 = x * x, x3 = x2 * x, phi = elements[e].shear_parameter;
      p.element = static_cast<int>(e);
      p.xi = x;
      p.weights << 1 - 3 * x2 + 2 * x3 + phi * (1 - x), le * (x - 2 * x2 + x3 + phi * (x - x2) / 2),
          3 * x2 - 2 * x3 + phi * x, le * (-x2 + x3 - phi * (x - x2) / 2);
      p.weights /= 1 + phi;
      return p;
    }
  }
  throw ConfigError(field, "no element holds z = " + std::to_string(z) + " m");
}

Mat FemModel::K(Boundary b) const {
  switch (b) {
    case Boundary::kFreeFree: return K_struct;
    case Boundary::kSupported: return K_struct + K_support + K_amb_equivalent;
    case Boundary::kAmbLevitated: return K_struct + K_support + K_amb;
  }
  return K_struct;
}

Mat FemModel::C(Boundary b) const {
  switch (b) {
    case Boundary::kFreeFree: return C_struct;
    case Boundary::kSupported: return C_struct + C_support + C_amb_equivalent;
    case Boundary::kAmbLevitated: return C_struct + C_support;
  }
  return C_struct;
}

std::array<double, 8> TabulatedSupport::coefficients(double w) const {
  if (!amb_equivalent) {
    std::array<double, 8> c{};
    for (size_t k = 0; k < 8; ++k) c[k] = table.at(k, w);
    return c;
  }
  const double k = table.at(0, w), d = table.at(1, w);
  return {k, 0.0, 0.0, k, d, 0.0, 0.0, d};
}

namespace {

// Adds s x the 2x2 stiffness (first) or damping (second) block of a support
// at node n to a global matrix.
void add_support_block(Mat& A, const FemModel& m, int n, const double* k, double s) {
  const int x = m.dof_x(n), y = m.dof_y(n);
  A(x, x) += s * k[0];
  A(x, y) += s * k[1];
  A(y, x) += s * k[2];
  A(y, y) += s * k[3];
}

// Adds the change of each tabulated support from 0 to w: the stiffness
// (offset 0) or damping (offset 4) part.
Mat with_tabulated(const FemModel& m, Mat A, Boundary b, double w, size_t offset) {
  if (b == Boundary::kFreeFree) return A;
  for (const auto& t : m.tabulated_supports) {
    if (t.amb_equivalent && b != Boundary::kSupported) continue;
    const auto c0 = t.coefficients(0.0), cw = t.coefficients(w);
    std::array<double, 4> d{};
    for (size_t k = 0; k < 4; ++k) d[k] = cw[offset + k] - c0[offset + k];
    add_support_block(A, m, t.node, d.data(), 1.0);
  }
  return A;
}

}  // namespace

Mat FemModel::K(Boundary b, double w) const { return frequency_dependent() ? with_tabulated(*this, K(b), b, w, 0) : K(b); }

Mat FemModel::C(Boundary b, double w) const { return frequency_dependent() ? with_tabulated(*this, C(b), b, w, 4) : C(b); }

Mat FemModel::amb_current_input() const {
  const int na = static_cast<int>(amb_actuator_nodes.size());
  Mat B = Mat::Zero(n_dof(), 2 * na);
  for (int a = 0; a < na; ++a) {
    const int n = amb_actuator_nodes[static_cast<size_t>(a)];
    B(dof_x(n), a) = amb_ki_n_a[static_cast<size_t>(a)];
    B(dof_y(n), na + a) = amb_ki_n_a[static_cast<size_t>(a)];
  }
  return B;
}

Mat FemModel::displacement_output(const std::vector<int>& nodes) const {
  const int k = static_cast<int>(nodes.size());
  Mat Cm = Mat::Zero(2 * k, n_dof());
  for (int i = 0; i < k; ++i) {
    Cm(i, dof_x(nodes[static_cast<size_t>(i)])) = 1.0;
    Cm(k + i, dof_y(nodes[static_cast<size_t>(i)])) = 1.0;
  }
  return Cm;
}

namespace {

double circle_area(double d_o, double d_i) { return kPi / 4.0 * (d_o * d_o - d_i * d_i); }
double circle_inertia(double d_o, double d_i) {
  return kPi / 64.0 * (d_o * d_o * d_o * d_o - d_i * d_i * d_i * d_i);
}

// Adds a per-plane 4x4 element block to both planes of a global matrix.
void add_both_planes(Mat& G, const FemModel& m, int left, const Eigen::Matrix4d& e) {
  const int ix[4] = {m.dof_x(left), m.dof_tx(left), m.dof_x(left + 1), m.dof_tx(left + 1)};
  const int iy[4] = {m.dof_y(left), m.dof_ty(left), m.dof_y(left + 1), m.dof_ty(left + 1)};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      G(ix[r], ix[c]) += e(r, c);
      G(iy[r], iy[c]) += e(r, c);
    }
}

// Gyroscopic coupling block Gp between the planes: G[x, y] += Gp, G[y, x] -= Gp.
void add_gyro(Mat& G, const FemModel& m, int left, const Eigen::Matrix4d& gp) {
  const int ix[4] = {m.dof_x(left), m.dof_tx(left), m.dof_x(left + 1), m.dof_tx(left + 1)};
  const int iy[4] = {m.dof_y(left), m.dof_ty(left), m.dof_y(left + 1), m.dof_ty(left + 1)};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      G(ix[r], iy[c]) += gp(r, c);
      G(iy[r], ix[c]) -= gp(r, c);
    }
}

std::vector<double> mesh_nodes(const RotorDescription& r, const std::vector<double>& extra = {}) {
  // Mandatory breakpoints: section boundaries, every feature position and the
  // caller's extra nodes (loads placed on a node of their own).
  std::vector<double> br{0.0};
  br.insert(br.end(), extra.begin(), extra.end());
  double z = 0.0;
  for (const auto& s : r.sections) br.push_back(z += s.length_m);
  for (const auto& d : r.disks) br.push_back(d.position_m);
  for (const auto& p : r.point_masses) br.push_back(p.position_m);
  for (const auto& s : r.sleeves) {
    br.push_back(s.start_m);
    br.push_back(s.start_m + s.length_m);
  }
  if (r.coupling) br.push_back(r.coupling->position_m);
  for (const auto& b : r.bearings) br.push_back(b.position_m);
  for (const auto& a : r.ambs) {
    br.push_back(a.actuator_position_m);
    br.push_back(a.sensor_position_m);
  }
  for (const auto& p : r.monitor_planes) br.push_back(p.position_m);
  std::sort(br.begin(), br.end());
  std::vector<double> uniq;
  for (double b : br)
    if (uniq.empty() || b - uniq.back() > 1e-9) uniq.push_back(b);
  // Subdivide so that each section has at least its requested element count:
  // the target element length of a section is length / elements; every
  // interval between breakpoints is split into ceil(len / target) parts.
  std::vector<double> nodes{uniq.front()};
  double sec_start = 0.0;
  size_t sec = 0;
  for (size_t i = 1; i < uniq.size(); ++i) {
    const double a = uniq[i - 1], b = uniq[i], mid = 0.5 * (a + b);
    while (sec + 1 < r.sections.size() && mid > sec_start + r.sections[sec].length_m) {
      sec_start += r.sections[sec].length_m;
      ++sec;
    }
    const double target = r.sections[sec].length_m / r.sections[sec].elements;
    const int parts = std::max(1, static_cast<int>(std::ceil((b - a) / target - 1e-9)));
    for (int k = 1; k <= parts; ++k) nodes.push_back(a + (b - a) * k / parts);
  }
  nodes.back() = uniq.back();
  return nodes;
}

void allocate_matrices(FemModel& m) {
  const int nd = m.n_dof();
  m.M = Mat::Zero(nd, nd);
  m.K_struct = Mat::Zero(nd, nd);
  m.C_struct = Mat::Zero(nd, nd);
  m.G = Mat::Zero(nd, nd);
  m.K_support = Mat::Zero(nd, nd);
  m.C_support = Mat::Zero(nd, nd);
  m.K_amb = Mat::Zero(nd, nd);
  m.K_amb_equivalent = Mat::Zero(nd, nd);
  m.C_amb_equivalent = Mat::Zero(nd, nd);
}

// Shaft elements: the section (and sleeves) at each element's mid-point.
void add_shaft_elements(const RotorDescription& r, FemModel& m) {
  const int n = m.n_nodes();
  double sec_start = 0.0;
  size_t sec = 0;
  for (int e = 0; e + 1 < n; ++e) {
    const double a = m.node_z_m[static_cast<size_t>(e)], b = m.node_z_m[static_cast<size_t>(e + 1)];
    const double mid = 0.5 * (a + b), L = b - a;
    while (sec + 1 < r.sections.size() && mid > sec_start + r.sections[sec].length_m) {
      sec_start += r.sections[sec].length_m;
      ++sec;
    }
    const auto& s = r.sections[sec];
    const auto& mat = r.material(s.material);
    Element el;
    el.node_left = e;
    el.length_m = L;
    el.section = static_cast<int>(sec);
    el.stiffness_outer_d_m = s.outer_diameter_m;
    el.stiffness_inner_d_m = s.inner_diameter_m;
    double rhoA = mat.density_kg_m3 * circle_area(s.outer_diameter_m, s.inner_diameter_m);
    double rhoI = mat.density_kg_m3 * circle_inertia(s.outer_diameter_m, s.inner_diameter_m);
    for (size_t k = 0; k < r.sleeves.size(); ++k) {
      const auto& sl = r.sleeves[k];
      if (mid > sl.start_m && mid < sl.start_m + sl.length_m) {
        const auto& sm = r.material(sl.material);
        rhoA += sm.density_kg_m3 * circle_area(sl.outer_diameter_m, sl.inner_diameter_m);
        rhoI += sm.density_kg_m3 * circle_inertia(sl.outer_diameter_m, sl.inner_diameter_m);
        if (sl.effective_diameter_m > 0) el.stiffness_outer_d_m = sl.effective_diameter_m;
        el.sleeve = static_cast<int>(k);
      }
    }
    el.mass_per_length_kg_m = rhoA;
    el.rotary_per_length_kg_m = rhoI;
    const double G_shear = mat.youngs_modulus_pa / (2.0 * (1.0 + mat.poisson_ratio));
    const double kappa =
        shear_coefficient(mat.poisson_ratio, el.stiffness_outer_d_m, el.stiffness_inner_d_m);
    const auto em = timoshenko_element(
        L, mat.youngs_modulus_pa, G_shear, kappa,
        circle_area(el.stiffness_outer_d_m, el.stiffness_inner_d_m),
        circle_inertia(el.stiffness_outer_d_m, el.stiffness_inner_d_m), rhoA, rhoI,
        r.shear_deformation, r.rotary_inertia);
    el.shear_parameter = em.shear_parameter;
    add_both_planes(m.M, m, e, em.M_translational + em.M_rotary);
    add_both_planes(m.K_struct, m, e, em.K);
    // Gyroscopics are physical whatever the rotary-inertia switch says for M;
    // keep them consistent: off together.
    add_gyro(m.G, m, e, 2.0 * em.M_rotary);
    m.total_mass_kg += rhoA * L;
    m.elements.push_back(el);
  }
}

void add_disks(const RotorDescription& r, FemModel& m) {
  for (size_t i = 0; i < r.disks.size(); ++i) {
    const auto& d = r.disks[i];
    const int nd_i = m.node_at(d.position_m, "/disks/" + std::to_string(i) + "/position_m");
    double mass, ip, id;
    if (d.mass_kg) {
      mass = *d.mass_kg;
      ip = *d.polar_inertia_kg_m2;
      id = *d.diametral_inertia_kg_m2;
    } else {
      const double D = *d.outer_diameter_m, di = d.inner_diameter_m.value_or(0.0), h = *d.thickness_m;
      mass = r.material(d.material).density_kg_m3 * circle_area(D, di) * h;
      ip = mass * (D * D + di * di) / 8.0;
      id = ip / 2.0 + mass * h * h / 12.0;
    }
    m.M(m.dof_x(nd_i), m.dof_x(nd_i)) += mass;
    m.M(m.dof_y(nd_i), m.dof_y(nd_i)) += mass;
    m.M(m.dof_tx(nd_i), m.dof_tx(nd_i)) += id;
    m.M(m.dof_ty(nd_i), m.dof_ty(nd_i)) += id;
    m.G(m.dof_tx(nd_i), m.dof_ty(nd_i)) += ip;
    m.G(m.dof_ty(nd_i), m.dof_tx(nd_i)) -= ip;
    m.total_mass_kg += mass;
    m.disk_nodes.push_back(nd_i);
  }
}

void add_point_masses(const RotorDescription& r, FemModel& m) {
  for (size_t i = 0; i < r.point_masses.size(); ++i) {
    const auto& p = r.point_masses[i];
    const int k = m.node_at(p.position_m, "/point_masses/" + std::to_string(i) + "/position_m");
    m.M(m.dof_x(k), m.dof_x(k)) += p.mass_kg;
    m.M(m.dof_y(k), m.dof_y(k)) += p.mass_kg;
    m.total_mass_kg += p.mass_kg;
  }
}

// Structural damping (on the free-free structure).
void add_structural_damping(const RotorDescription& r, FemModel& m) {
  const int n = m.n_nodes();
  if (r.damping.kind == Damping::Kind::kRayleigh) {
    m.C_struct = r.damping.alpha_1_s * m.M + r.damping.beta_s * m.K_struct;
  } else if (r.damping.kind == Damping::Kind::kModal && r.damping.modal_zeta > 0) {
    const auto modes = planar_modes(m, Boundary::kFreeFree);
    const int np = 2 * n;
    Mat Cp = Mat::Zero(np, np);
    const Mat Mp = m.M.topLeftCorner(np, np);
    // Rigid-body modes (w ~ 0 relative to the first flexible one) get none.
    const double w_ref = modes.omega_rad_s.cwiseAbs().maxCoeff();
    for (Eigen::Index j = 0; j < modes.omega_rad_s.size(); ++j) {
      const double w = modes.omega_rad_s(j);
      if (std::abs(w) < 1e-6 * w_ref + 1e-3) continue;
      const Vec mphi = Mp * modes.shapes.col(j);
      Cp += 2.0 * r.damping.modal_zeta * std::abs(w) * mphi * mphi.transpose();
    }
    m.C_struct.topLeftCorner(np, np) = Cp;
    m.C_struct.bottomRightCorner(np, np) = Cp;
  }
}

// The coupling to the drive: translational and rotational springs and dampers.
void add_coupling(const RotorDescription& r, FemModel& m) {
  if (r.coupling) {
    const auto& c = *r.coupling;
    const int k = m.node_at(c.position_m, "/coupling/position_m");
    m.coupling_node = k;
    for (int d : {m.dof_x(k), m.dof_y(k)}) {
      m.K_support(d, d) += c.k_translational_n_m;
      m.C_support(d, d) += c.c_translational_ns_m;
    }
    for (int d : {m.dof_tx(k), m.dof_ty(k)}) {
      m.K_support(d, d) += c.k_rotational_nm_rad;
      m.C_support(d, d) += c.c_rotational_nms_rad;
    }
  }
}

// Bearings: constant ones as given, tabulated ones at 0 rad/s (see FemModel).
void add_bearings(const RotorDescription& r, FemModel& m) {
  for (size_t i = 0; i < r.bearings.size(); ++i) {
    const auto& b = r.bearings[i];
    const int k = m.node_at(b.position_m, "/bearings/" + std::to_string(i) + "/position_m");
    m.bearing_nodes.push_back(k);
    std::array<double, 8> c = {b.kxx, b.kxy, b.kyx, b.kyy, b.cxx, b.cxy, b.cyx, b.cyy};
    if (b.table) {
      m.tabulated_supports.push_back({k, false, *b.table});
      c = m.tabulated_supports.back().coefficients(0.0);
    }
    add_support_block(m.K_support, m, k, c.data(), 1.0);
    add_support_block(m.C_support, m, k, c.data() + 4, 1.0);
  }
}

// The AMBs: open-loop stiffness -kx (K_amb) and the equivalent bearings.
void add_ambs(const RotorDescription& r, FemModel& m) {
  for (size_t i = 0; i < r.ambs.size(); ++i) {
    const auto& a = r.ambs[i];
    const std::string f = "/ambs/" + std::to_string(i);
    const int ka = m.node_at(a.actuator_position_m, f + "/actuator_position_m");
    const int ks = m.node_at(a.sensor_position_m, f + "/sensor_position_m");
    AmbLinearisation lin;
    try {
      lin = amb_gains(a);
    } catch (const ConfigError& e) {
      throw ConfigError(f + "/magnet" + e.field(), e.detail());
    }
    m.amb_actuator_nodes.push_back(ka);
    m.amb_sensor_nodes.push_back(ks);
    m.amb_kx_n_m.push_back(lin.kx_n_m);
    m.amb_ki_n_a.push_back(lin.ki_n_a);
    m.K_amb(m.dof_x(ka), m.dof_x(ka)) -= lin.kx_n_m;
    m.K_amb(m.dof_y(ka), m.dof_y(ka)) -= lin.kx_n_m;
    double k_eq = a.equivalent_stiffness_n_m, c_eq = a.equivalent_damping_ns_m;
    if (a.equivalent_table) {
      m.tabulated_supports.push_back({ka, true, *a.equivalent_table});
      k_eq = a.equivalent_table->at(0, 0.0);
      c_eq = a.equivalent_table->at(1, 0.0);
    }
    for (int d : {m.dof_x(ka), m.dof_y(ka)}) {
      m.K_amb_equivalent(d, d) += k_eq;
      m.C_amb_equivalent(d, d) += c_eq;
    }
  }
}

void add_monitor_planes(const RotorDescription& r, FemModel& m) {
  for (size_t i = 0; i < r.monitor_planes.size(); ++i)
    m.monitor_nodes.push_back(
        m.node_at(r.monitor_planes[i].position_m, "/monitor_planes/" + std::to_string(i) + "/position_m"));
}

}  // namespace

std::vector<int> disk_nodes(const RotorDescription& r) {
  validate(r);
  FemModel m;
  m.node_z_m = mesh_nodes(r);
  std::vector<int> nodes;
  for (size_t i = 0; i < r.disks.size(); ++i)
    nodes.push_back(m.node_at(r.disks[i].position_m, "/disks/" + std::to_string(i) + "/position_m"));
  return nodes;
}

std::vector<double> mesh_node_positions(const RotorDescription& r, const std::vector<double>& extra_nodes_m) {
  validate(r);
  return mesh_nodes(r, extra_nodes_m);
}

int nearest_node(const std::vector<double>& node_z_m, double z, const std::string& field) {
  const double L = node_z_m.empty() ? 0.0 : node_z_m.back();
  if (node_z_m.empty() || z < -1e-12 || z > L + 1e-12)
    throw ConfigError(field, "position is outside the shaft [0, " + std::to_string(L) + "] m");
  size_t best = 0;
  for (size_t k = 1; k < node_z_m.size(); ++k)
    if (std::abs(node_z_m[k] - z) < std::abs(node_z_m[best] - z)) best = k;
  return static_cast<int>(best);
}

FemModel assemble(const RotorDescription& r, const std::vector<double>& extra_nodes_m) {
  validate(r);
  const double L = r.length_m();
  for (size_t i = 0; i < extra_nodes_m.size(); ++i)
    if (!std::isfinite(extra_nodes_m[i]) || extra_nodes_m[i] < -1e-12 || extra_nodes_m[i] > L + 1e-12)
      throw ConfigError("/extra_nodes_m/" + std::to_string(i), "position is outside the shaft [0, " +
                                                                    std::to_string(L) + "] m");
  FemModel m;
  m.node_z_m = mesh_nodes(r, extra_nodes_m);
  allocate_matrices(m);
  add_shaft_elements(r, m);
  add_disks(r, m);
  add_point_masses(r, m);
  add_structural_damping(r, m);
  add_coupling(r, m);
  add_bearings(r, m);
  add_ambs(r, m);
  add_monitor_planes(r, m);
  return m;
}

PlanarModes planar_modes(const FemModel& m, Boundary b) { return planar_modes(m, b, 0.0); }

PlanarModes planar_modes(const FemModel& m, Boundary b, double frequency_rad_s) {
  const int np = 2 * m.n_nodes();
  const Mat Kp = m.K(b, frequency_rad_s).topLeftCorner(np, np);
  const Mat Mp = m.M.topLeftCorner(np, np);
  // K may be unsymmetric only through cross-coupled bearings, which live in
  // the off-diagonal plane blocks; the x-plane block is symmetric.
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(0.5 * (Kp + Kp.transpose()), Mp);
  if (es.info() != Eigen::Success) throw NumericError("planar_modes: generalized eigensolver failed");
  PlanarModes pm;
  pm.omega_rad_s = es.eigenvalues().unaryExpr(
      [](double l) { return l >= 0 ? std::sqrt(l) : -std::sqrt(-l); });
  pm.shapes = es.eigenvectors();  // M-normalised by the solver
  return pm;
}

}  // namespace amb::model
