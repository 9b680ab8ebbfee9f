#include "numerics/model/reduction.hpp"

#include <cmath>
#include <string>

#include "rt/core/error.hpp"

namespace amb::model {

PlaneModel plane_modal_model(const FemModel& m, const PlaneModelOptions& o) {
  const int np = 2 * m.n_nodes();
  if (o.n_modes < 1 || o.n_modes > np)
    throw ConfigError("/n_modes", "must be between 1 and " + std::to_string(np));
  if (!(o.flexible_zeta >= 0 && o.flexible_zeta < 1)) throw ConfigError("/flexible_zeta", "must be in [0, 1)");
  if (!(o.rigid_zeta >= 0 && o.rigid_zeta < 1)) throw ConfigError("/rigid_zeta", "must be in [0, 1)");
  for (size_t i = 0; i < o.force_nodes.size(); ++i)
    if (o.force_nodes[i] < 0 || o.force_nodes[i] >= m.n_nodes())
      throw ConfigError("/force_nodes/" + std::to_string(i), "no such node");

  const Mat Kp = m.K(o.boundary).topLeftCorner(np, np);
  const Mat Mp = m.M.topLeftCorner(np, np);
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(0.5 * (Kp + Kp.transpose()), Mp);
  if (es.info() != Eigen::Success) throw NumericError("plane_modal_model: eigensolver failed");
  const int n = o.n_modes;
  PlaneModel pm;
  pm.lambda = es.eigenvalues().head(n);
  pm.phi = es.eigenvectors().leftCols(n);

  const int na = static_cast<int>(m.amb_actuator_nodes.size());
  const int nf = static_cast<int>(o.force_nodes.size());
  const int nmon = static_cast<int>(m.monitor_nodes.size());
  Mat Bu = Mat::Zero(np, na + nf);
  for (int a = 0; a < na; ++a) Bu(m.dof_x(m.amb_actuator_nodes[static_cast<size_t>(a)]), a) = m.amb_ki_n_a[static_cast<size_t>(a)];
  for (int f = 0; f < nf; ++f) Bu(m.dof_x(o.force_nodes[static_cast<size_t>(f)]), na + f) = 1.0;
  Mat Cy = Mat::Zero(na + nmon, np);
  for (int a = 0; a < na; ++a) Cy(a, m.dof_x(m.amb_sensor_nodes[static_cast<size_t>(a)])) = 1.0;
  for (int k = 0; k < nmon; ++k) Cy(na + k, m.dof_x(m.monitor_nodes[static_cast<size_t>(k)])) = 1.0;

  // Rigid modes: the ones whose undamped eigenvalue is below the first
  // bending mode of the free-free rotor would be ambiguous; use the sign and
  // the AMB-levitated convention instead: negative lambda (unstable) or the
  // lowest two when the count of negatives is not two.
  int n_neg = 0;
  for (int j = 0; j < n; ++j) n_neg += pm.lambda(j) < 0;
  const int n_rigid = n_neg > 0 ? n_neg : std::min(2, n);
  Vec d(n);
  for (int j = 0; j < n; ++j)
    d(j) = 2.0 * (j < n_rigid ? o.rigid_zeta : o.flexible_zeta) * std::sqrt(std::abs(pm.lambda(j)));

  StateSpace& ss = pm.ss;
  ss.A = Mat::Zero(2 * n, 2 * n);
  ss.A.topRightCorner(n, n).setIdentity();
  ss.A.bottomLeftCorner(n, n) = (-pm.lambda).asDiagonal();
  ss.A.bottomRightCorner(n, n) = (-d).asDiagonal();
  ss.B = Mat::Zero(2 * n, na + nf);
  ss.B.bottomRows(n) = pm.phi.transpose() * Bu;
  ss.C = Mat::Zero(na + nmon, 2 * n);
  ss.C.leftCols(n) = Cy * pm.phi;
  ss.D = Mat::Zero(na + nmon, na + nf);
  for (int a = 0; a < na; ++a) ss.input_names.push_back("i_amb" + std::to_string(a + 1));
  for (int f = 0; f < nf; ++f) ss.input_names.push_back("f_node" + std::to_string(o.force_nodes[static_cast<size_t>(f)]));
  for (int a = 0; a < na; ++a) ss.output_names.push_back("y_sensor" + std::to_string(a + 1));
  for (int k = 0; k < nmon; ++k) ss.output_names.push_back("y_plane" + std::to_string(k + 1));
  pm.n_current_inputs = na;
  pm.n_sensor_outputs = na;
  return pm;
}

StateSpace full_state_space(const FemModel& m, Boundary b, double omega, const std::vector<int>& force_nodes) {
  const int nd = m.n_dof();
  for (size_t i = 0; i < force_nodes.size(); ++i)
    if (force_nodes[i] < 0 || force_nodes[i] >= m.n_nodes())
      throw ConfigError("/force_nodes/" + std::to_string(i), "no such node");
  Eigen::LLT<Mat> llt(m.M);
  if (llt.info() != Eigen::Success) throw NumericError("full_state_space: M not positive definite");
  const int nf = static_cast<int>(force_nodes.size());
  Mat F(nd, m.amb_current_input().cols() + 2 * nf);
  F.setZero();
  F.leftCols(m.amb_current_input().cols()) = m.amb_current_input();
  const Eigen::Index off = m.amb_current_input().cols();
  for (int f = 0; f < nf; ++f) {
    F(m.dof_x(force_nodes[static_cast<size_t>(f)]), off + f) = 1.0;
    F(m.dof_y(force_nodes[static_cast<size_t>(f)]), off + nf + f) = 1.0;
  }
  std::vector<int> out_nodes = m.amb_sensor_nodes;
  out_nodes.insert(out_nodes.end(), m.monitor_nodes.begin(), m.monitor_nodes.end());
  const Mat Cq = m.displacement_output(out_nodes);
  StateSpace ss;
  ss.A = Mat::Zero(2 * nd, 2 * nd);
  ss.A.topRightCorner(nd, nd).setIdentity();
  ss.A.bottomLeftCorner(nd, nd) = -llt.solve(m.K(b, omega));  // tabulated supports at the spin speed
  ss.A.bottomRightCorner(nd, nd) = -llt.solve(m.C(b, omega) + omega * m.G);
  ss.B = Mat::Zero(2 * nd, F.cols());
  ss.B.bottomRows(nd) = llt.solve(F);
  ss.C = Mat::Zero(Cq.rows(), 2 * nd);
  ss.C.leftCols(nd) = Cq;
  ss.D = Mat::Zero(Cq.rows(), F.cols());
  return ss;
}

}  // namespace amb::model
