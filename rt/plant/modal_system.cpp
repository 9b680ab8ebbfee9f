#include "rt/plant/modal_system.hpp"

#include <cmath>
#include <string>

#include "rt/core/error.hpp"

namespace amb::plant {

namespace {

void check_finite(const Mat& m, const char* field) {
  if (!m.allFinite()) throw ConfigError(field, "must be finite");
}

}  // namespace

void validate(const ModalSystem& s) {
  const Eigen::Index n = s.M.rows();
  if (n < 1 || s.M.cols() != n) throw ConfigError("/M", "must be square and non-empty");
  if (s.C.rows() != n || s.C.cols() != n) throw ConfigError("/C", "must be n x n");
  if (s.K.rows() != n || s.K.cols() != n) throw ConfigError("/K", "must be n x n");
  if (s.G.rows() != n || s.G.cols() != n) throw ConfigError("/G", "must be n x n");
  const Eigen::Index nc = s.actuator_disp.rows();
  if (nc < 1 || nc > kMaxChannels || s.actuator_disp.cols() != n)
    throw ConfigError("/actuator_disp", "must be n_channels x n with 1 <= n_channels <= 4");
  if (s.ki_n_a.size() != nc) throw ConfigError("/ki_n_a", "must have one gain per channel");
  if (s.sensor_disp.rows() != nc || s.sensor_disp.cols() != n)
    throw ConfigError("/sensor_disp", "must be n_channels x n");
  if (s.monitored_disp.rows() > kMaxMonitored || (s.monitored_disp.rows() > 0 && s.monitored_disp.cols() != n))
    throw ConfigError("/monitored_disp", "must be n_monitored x n with n_monitored <= 6");
  if (s.force_x.rows() != n || s.force_y.rows() != n || s.force_x.cols() != s.force_y.cols())
    throw ConfigError("/force_y", "force_x and force_y must both be n x n_nodes");
  if (s.residual_actuator.cols() > 0) {
    const Eigen::Index no = 2 * nc + s.monitored_disp.rows();
    if (s.residual_actuator.rows() != no || s.residual_actuator.cols() != nc)
      throw ConfigError("/residual_actuator", "must be (2 n_channels + n_monitored) x n_channels");
    if (s.residual_force_x.rows() != no || s.residual_force_y.rows() != no ||
        s.residual_force_x.cols() != s.force_x.cols() || s.residual_force_y.cols() != s.force_x.cols())
      throw ConfigError("/residual_force_x", "must be (2 n_channels + n_monitored) x n_nodes");
  }
  check_finite(s.M, "/M");
  check_finite(s.C, "/C");
  check_finite(s.K, "/K");
  check_finite(s.G, "/G");
  check_finite(s.actuator_disp, "/actuator_disp");
  check_finite(s.sensor_disp, "/sensor_disp");
  check_finite(s.force_x, "/force_x");
  check_finite(s.force_y, "/force_y");
  if (!s.ki_n_a.allFinite()) throw ConfigError("/ki_n_a", "must be finite");
  if ((s.M - s.M.transpose()).norm() > 1e-9 * s.M.norm()) throw ConfigError("/M", "must be symmetric");
  Eigen::LLT<Mat> llt(s.M);
  if (llt.info() != Eigen::Success) throw ConfigError("/M", "must be positive definite");
}

ModalSystem rotor_modal_system(const model::FemModel& fem, double cutoff_hz, bool with_kx, bool static_correction) {
  if (!(cutoff_hz > 0) || !std::isfinite(cutoff_hz)) throw ConfigError("/cutoff_hz", "must be > 0");
  if (fem.amb_actuator_nodes.size() != 2 || fem.amb_sensor_nodes.size() != 2)
    throw ConfigError("/ambs", "the plant needs exactly two AMBs (bearing A and B)");
  if (fem.monitor_nodes.size() > 3) throw ConfigError("/monitor_planes", "at most 3 monitored planes");

  const Mat K_full = with_kx ? fem.K(model::Boundary::kAmbLevitated)
                             : Mat(fem.K_struct + fem.K_support);
  const Mat C_full = fem.C(model::Boundary::kAmbLevitated);  // structure + supports, no AMB terms
  const int np = 2 * fem.n_nodes();
  const double w_cut = 2.0 * kPi * cutoff_hz;

  // Per-plane undamped modes (both planes: they are identical for isotropic
  // supports, but cross-coupled bearings are allowed to make them differ).
  std::vector<Mat> shapes(2);
  std::vector<Vec> freqs(2);
  for (int p = 0; p < 2; ++p) {
    const Mat Kp = K_full.block(p * np, p * np, np, np);
    const Mat Mp = fem.M.block(p * np, p * np, np, np);
    Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(0.5 * (Kp + Kp.transpose()), Mp);
    if (es.info() != Eigen::Success) throw NumericError("rotor_modal_system: eigensolver failed");
    int keep = 0;
    for (Eigen::Index j = 0; j < es.eigenvalues().size(); ++j) {
      const double l = es.eigenvalues()(j);
      const double w = l >= 0 ? std::sqrt(l) : -std::sqrt(-l);
      if (w < w_cut) ++keep;
    }
    if (keep == 0) throw ConfigError("/cutoff_hz", "no mode below the cutoff");
    shapes[static_cast<size_t>(p)] = es.eigenvectors().leftCols(keep);
    freqs[static_cast<size_t>(p)] = es.eigenvalues().head(keep).unaryExpr(
        [](double l) { return (l >= 0 ? std::sqrt(l) : -std::sqrt(-l)) / (2.0 * kPi); });
  }
  const int kx = static_cast<int>(shapes[0].cols()), ky = static_cast<int>(shapes[1].cols());
  Mat T = Mat::Zero(fem.n_dof(), kx + ky);
  T.block(0, 0, np, kx) = shapes[0];
  T.block(np, kx, np, ky) = shapes[1];

  ModalSystem s;
  s.basis = T;
  s.M = T.transpose() * fem.M * T;
  s.M = 0.5 * (s.M + s.M.transpose());
  s.K = T.transpose() * K_full * T;
  s.C = T.transpose() * C_full * T;
  s.G = T.transpose() * fem.G * T;
  s.mode_freq_hz.resize(kx + ky);
  s.mode_freq_hz << freqs[0], freqs[1];

  s.actuator_disp.resize(4, kx + ky);
  s.sensor_disp.resize(4, kx + ky);
  s.ki_n_a.resize(4);
  for (int a = 0; a < 2; ++a) {
    const int na = fem.amb_actuator_nodes[static_cast<size_t>(a)];
    const int ns = fem.amb_sensor_nodes[static_cast<size_t>(a)];
    s.actuator_disp.row(2 * a) = T.row(fem.dof_x(na));
    s.actuator_disp.row(2 * a + 1) = T.row(fem.dof_y(na));
    s.sensor_disp.row(2 * a) = T.row(fem.dof_x(ns));
    s.sensor_disp.row(2 * a + 1) = T.row(fem.dof_y(ns));
    s.ki_n_a(2 * a) = s.ki_n_a(2 * a + 1) = fem.amb_ki_n_a[static_cast<size_t>(a)];
  }
  const int nm = static_cast<int>(fem.monitor_nodes.size());
  s.monitored_disp.resize(2 * nm, kx + ky);
  for (int m = 0; m < nm; ++m) {
    const int node = fem.monitor_nodes[static_cast<size_t>(m)];
    s.monitored_disp.row(2 * m) = T.row(fem.dof_x(node));
    s.monitored_disp.row(2 * m + 1) = T.row(fem.dof_y(node));
  }
  s.force_x.resize(kx + ky, fem.n_nodes());
  s.force_y.resize(kx + ky, fem.n_nodes());
  for (int node = 0; node < fem.n_nodes(); ++node) {
    s.force_x.col(node) = T.row(fem.dof_x(node)).transpose();
    s.force_y.col(node) = T.row(fem.dof_y(node)).transpose();
  }
  if (static_correction && with_kx) {
    Eigen::PartialPivLU<Mat> lu(K_full);
    const Mat Kr_inv = s.K.partialPivLu().inverse();
    std::vector<int> out_dofs;
    for (int a = 0; a < 2; ++a) {
      out_dofs.push_back(fem.dof_x(fem.amb_sensor_nodes[static_cast<size_t>(a)]));
      out_dofs.push_back(fem.dof_y(fem.amb_sensor_nodes[static_cast<size_t>(a)]));
    }
    for (int a = 0; a < 2; ++a) {
      out_dofs.push_back(fem.dof_x(fem.amb_actuator_nodes[static_cast<size_t>(a)]));
      out_dofs.push_back(fem.dof_y(fem.amb_actuator_nodes[static_cast<size_t>(a)]));
    }
    for (int node : fem.monitor_nodes) {
      out_dofs.push_back(fem.dof_x(node));
      out_dofs.push_back(fem.dof_y(node));
    }
    const int no = static_cast<int>(out_dofs.size());
    // R(out, :) = (K^-1 - T Kr^-1 T')(out, :); K symmetric, so K^-1 rows are
    // solves with unit vectors.
    Mat E = Mat::Zero(fem.n_dof(), no);
    for (int r = 0; r < no; ++r) E(out_dofs[static_cast<size_t>(r)], r) = 1.0;
    Mat Tout(no, kx + ky);
    for (int r = 0; r < no; ++r) Tout.row(r) = T.row(out_dofs[static_cast<size_t>(r)]);
    const Mat R = lu.solve(E).transpose() - Tout * Kr_inv * T.transpose();  // no x n_dof
    s.residual_actuator.resize(no, 4);
    for (int c = 0; c < 4; ++c) s.residual_actuator.col(c) = R.col(out_dofs[static_cast<size_t>(4 + c)]);
    s.residual_force_x.resize(no, fem.n_nodes());
    s.residual_force_y.resize(no, fem.n_nodes());
    for (int node = 0; node < fem.n_nodes(); ++node) {
      s.residual_force_x.col(node) = R.col(fem.dof_x(node));
      s.residual_force_y.col(node) = R.col(fem.dof_y(node));
    }
  }
  validate(s);
  return s;
}

model::FemModel scale_amb_gains(const model::FemModel& fem, double kx_scale, double ki_scale) {
  if (!(kx_scale > 0) || !std::isfinite(kx_scale)) throw ConfigError("/kx_scale", "must be > 0");
  if (!(ki_scale > 0) || !std::isfinite(ki_scale)) throw ConfigError("/ki_scale", "must be > 0");
  model::FemModel out = fem;
  out.K_amb *= kx_scale;
  for (double& k : out.amb_kx_n_m) k *= kx_scale;
  for (double& k : out.amb_ki_n_a) k *= ki_scale;
  return out;
}

}  // namespace amb::plant
