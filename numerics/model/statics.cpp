#include "numerics/model/statics.hpp"

#include <cmath>

#include "numerics/model/amb.hpp"
#include "rt/core/error.hpp"

namespace amb::model {

namespace {

Vec gravity_load(const FemModel& m, const StaticOptions& o, StaticResult& r) {
  Vec a = Vec::Zero(m.n_dof());
  for (int n = 0; n < m.n_nodes(); ++n) {
    a(m.dof_x(n)) = o.gravity_x_m_s2;
    a(m.dof_y(n)) = o.gravity_y_m_s2;
  }
  Vec F = m.M * a;
  for (int n = 0; n < m.n_nodes(); ++n) {
    r.weight_x_n += F(m.dof_x(n));
    r.weight_y_n += F(m.dof_y(n));
  }
  return F;
}

AmbAxisPoint axis_point(const AmbLinearisation& lin, bool magnet, double x, double f) {
  AmbAxisPoint p;
  p.force_n = f;
  p.displacement_m = x;
  if (!magnet) {
    p.current_a = (f - lin.kx_n_m * x) / lin.ki_n_a;
    p.kx_n_m = lin.kx_n_m;
    p.ki_n_a = lin.ki_n_a;
    return p;
  }
  p.current_a = current_for_force(lin, x, f);
  const AmbLinearisation at = linearise_at(lin, x, p.current_a);
  p.kx_n_m = at.kx_n_m;
  p.ki_n_a = at.ki_n_a;
  return p;
}

// Levitated: the structure with the setpoint planes held at zero and the AMB
// forces unknown (see the header).
void solve_levitated(const RotorDescription& rotor, const FemModel& m, const StaticOptions& o, StaticResult& r) {
  const int na = static_cast<int>(m.amb_actuator_nodes.size());
  if (na == 0) throw ConfigError("/boundary", "amb-levitated needs at least one AMB");
  const int nd = m.n_dof();
  const Mat Ks = m.K_struct + m.K_support;
  Mat B = Mat::Zero(nd, 2 * na);
  for (int a = 0; a < na; ++a) {
    B(m.dof_x(m.amb_actuator_nodes[static_cast<size_t>(a)]), a) = 1.0;
    B(m.dof_y(m.amb_actuator_nodes[static_cast<size_t>(a)]), na + a) = 1.0;
  }
  const Mat S =
      m.displacement_output(o.setpoint == AmbSetpoint::kActuator ? m.amb_actuator_nodes : m.amb_sensor_nodes);
  // The border scaled to the stiffness (c ~ max K_ii): forces c f', rows c S,
  // so the LU's pivots are of one size (unscaled, the unit border next to
  // ~1e10 stiffness read as singular).
  const double c = Ks.diagonal().cwiseAbs().maxCoeff();
  Mat A = Mat::Zero(nd + 2 * na, nd + 2 * na);
  A.topLeftCorner(nd, nd) = Ks;
  A.topRightCorner(nd, 2 * na) = -c * B;
  A.bottomLeftCorner(2 * na, nd) = c * S;
  Vec rhs = Vec::Zero(nd + 2 * na);
  rhs.head(nd) = r.load;
  Eigen::FullPivLU<Mat> lu(A);
  if (!lu.isInvertible()) throw NumericError("static_deflection: the levitated rotor is not held (singular)");
  Vec sol = lu.solve(rhs);
  sol.tail(2 * na) *= c;
  r.q = sol.head(nd);
  for (int a = 0; a < na; ++a) {
    const auto& amb = rotor.ambs[static_cast<size_t>(a)];
    const AmbLinearisation lin = amb_gains(amb);
    AmbStaticPoint p;
    p.magnet_law = amb.magnet.has_value() && !amb.kx_n_m && !amb.ki_n_a;
    p.bias_current_a = lin.bias_current_a;
    const int n = m.amb_actuator_nodes[static_cast<size_t>(a)];
    p.x = axis_point(lin, p.magnet_law, r.q(m.dof_x(n)), sol(nd + a));
    p.y = axis_point(lin, p.magnet_law, r.q(m.dof_y(n)), sol(nd + na + a));
    r.ambs.push_back(p);
  }
}

}  // namespace

StaticResult static_deflection(const RotorDescription& rotor, const FemModel& m, const StaticOptions& o) {
  if (o.boundary == Boundary::kFreeFree)
    throw ConfigError("/boundary", "a free-free rotor has no static equilibrium: use supported or amb-levitated");
  if (!std::isfinite(o.gravity_x_m_s2) || !std::isfinite(o.gravity_y_m_s2))
    throw ConfigError("/gravity_m_s2", "must be finite");
  StaticResult r;
  r.load = gravity_load(m, o, r);
  for (size_t i = 0; i < o.loads.size(); ++i) {
    const auto& l = o.loads[i];
    if (!std::isfinite(l.fx_n) || !std::isfinite(l.fy_n))
      throw ConfigError("/loads/" + std::to_string(i), "forces must be finite");
    const LoadPoint p = m.load_point(l.position_m, "/loads/" + std::to_string(i) + "/position_m");
    m.add_point_force(p, l.fx_n, l.fy_n, r.load);
    r.load_points.push_back(p);
  }
  if (o.boundary == Boundary::kAmbLevitated) {
    solve_levitated(rotor, m, o, r);
    return r;
  }
  Eigen::FullPivLU<Mat> lu(m.K(o.boundary));
  if (!lu.isInvertible()) throw NumericError("static_deflection: the supported rotor is not held (K singular)");
  r.q = lu.solve(r.load);
  return r;
}

}  // namespace amb::model
