// Parallel LQG with modal weighting; see lqg.hpp for the steps.
#include "numerics/design/lqg.hpp"

#include <cmath>
#include <string>

#include "rt/core/error.hpp"
#include "numerics/design/detail.hpp"
#include "numerics/design/discretize.hpp"
#include "numerics/design/lqr.hpp"
#include "numerics/design/riccati.hpp"

namespace amb::design {

void validate_modal_weight(const Mat& q, Eigen::Index bs, const std::string& field) {
  if (q.rows() != bs || q.cols() != bs) {
    throw ConfigError(field, "must be " + std::to_string(bs) + "x" + std::to_string(bs) +
                                 " for this modal block");
  }
  if (!q.allFinite()) throw ConfigError(field, "contains NaN or Inf");
  const double scale = std::max(q.cwiseAbs().maxCoeff(), 1e-300);
  if (bs == 2 && std::abs(q(0, 1) - q(1, 0)) > 1e-12 * scale) {
    throw ConfigError(field, "must be symmetric");
  }
  for (Eigen::Index i = 0; i < bs; ++i) {
    if (q(i, i) < 0) throw ConfigError(field, "is indefinite (negative diagonal entry)");
  }
  if (bs == 2) {
    const double off = std::abs(q(0, 1));
    if (off > std::min(q(0, 0), q(1, 1))) {
      throw ConfigError(field,
                        "off-diagonal magnitude exceeds a diagonal entry: breaks the rule "
                        "|q12| <= q11, q22 that keeps Q_mod positive semi-definite");
    }
  }
}

namespace {

void validate_spec(const StateSpace& plant, const LqgSpec& s) {
  const auto n = plant.A.rows();
  if (plant.A.cols() != n || plant.B.rows() != n || plant.C.cols() != n ||
      plant.D.rows() != plant.C.rows() || plant.D.cols() != plant.B.cols() || n == 0) {
    throw ConfigError("/plant", "inconsistent or empty state-space model");
  }
  if (!plant.A.allFinite() || !plant.B.allFinite() || !plant.C.allFinite() ||
      !plant.D.allFinite()) {
    throw ConfigError("/plant", "contains NaN or Inf");
  }
  const auto nu = plant.B.cols(), ny = plant.C.rows();
  detail::require_dims(s.r, nu, nu, "/r");
  detail::require_spd(s.r, "/r");
  detail::require_dims(s.re, ny, ny, "/re");
  detail::require_spd(s.re, "/re");
  Eigen::Index nw = n;
  if (s.gn.size() && s.gn_plant.size()) throw ConfigError("/gn", "give gn in balanced or in plant coordinates, not both");
  if (s.gn_plant.size()) {
    if (s.gn_plant.rows() != n) throw ConfigError("/gn", "must have n = " + std::to_string(n) + " rows");
    detail::require_finite(s.gn_plant, "/gn");
    nw = s.gn_plant.cols();
  } else if (s.gn.size()) {
    if (s.gn.rows() != n) throw ConfigError("/gn", "must have n = " + std::to_string(n) + " rows");
    detail::require_finite(s.gn, "/gn");
    nw = s.gn.cols();
  } else if (!std::isfinite(s.gn_scale)) {
    throw ConfigError("/gn_scale", "must be finite");
  }
  if (s.qe.size()) {
    detail::require_dims(s.qe, nw, nw, "/qe");
    detail::require_symmetric(s.qe, "/qe");
    Eigen::SelfAdjointEigenSolver<Mat> es(s.qe, Eigen::EigenvaluesOnly);
    if (es.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, s.qe.norm())) {
      throw ConfigError("/qe", "must be positive semi-definite");
    }
  } else if (!std::isfinite(s.qe_scale) || s.qe_scale < 0) {
    throw ConfigError("/qe_scale", "must be finite and >= 0");
  }
  if (s.reduced_order < 0) throw ConfigError("/reduced_order", "must be >= 0");
  if (s.reduced_order > n)
    throw ConfigError("/reduced_order", "is " + std::to_string(s.reduced_order) + ", above the plant's order n = " +
                                            std::to_string(n) + " (the full-order controller has n states; 0 or n: no reduction)");
  if (s.q.size()) {
    if (!s.q_mod.empty() || s.q_default.size()) throw ConfigError("/q", "give q or q_mod / q_default, not both");
    detail::require_dims(s.q, n, n, "/q");
    detail::require_symmetric(s.q, "/q");
    Eigen::SelfAdjointEigenSolver<Mat> es(s.q, Eigen::EigenvaluesOnly);
    if (es.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, s.q.norm()))
      throw ConfigError("/q", "must be positive semi-definite");
  }
  if (!std::isfinite(s.ts_s) || s.ts_s <= 0) throw ConfigError("/ts_s", "must be > 0");
  if (!std::isfinite(s.prewarp_rad_s) || s.prewarp_rad_s < 0 ||
      s.prewarp_rad_s >= kPi / s.ts_s) {
    throw ConfigError("/prewarp_rad_s", "must be in [0, pi/ts_s)");
  }
  if (s.q_default.size() && (s.q_default.rows() != 2 || s.q_default.cols() != 2)) {
    throw ConfigError("/q_default", "must be 2x2");
  }
  if (s.q_default.size()) validate_modal_weight(s.q_default, 2, "/q_default");
  const double abscissa = detail::spectral_abscissa(plant.A);
  if (!(abscissa < 0)) {
    throw ConfigError("/plant", "must be stable (the PID-stabilised plant); max Re(pole) = " +
                                    std::to_string(abscissa));
  }
}

/// Q_mod: the spec's block weights on the plant's modal blocks in order,
/// q_default (if any) on the blocks after them, zero otherwise.
Mat modal_weight(const ModalResult& modal, const LqgSpec& spec) {
  const auto nb = modal.n_blocks();
  if (static_cast<Eigen::Index>(spec.q_mod.size()) > nb) {
    throw ConfigError("/q_mod", "has " + std::to_string(spec.q_mod.size()) +
                                    " blocks but the plant has only " + std::to_string(nb) +
                                    " modal blocks");
  }
  const auto n = modal.sys.A.rows();
  Mat Q_mod = Mat::Zero(n, n);
  for (Eigen::Index b = 0; b < nb; ++b) {
    const auto s0 = modal.block_start[static_cast<std::size_t>(b)];
    const auto bs = modal.block_size[static_cast<std::size_t>(b)];
    if (b < static_cast<Eigen::Index>(spec.q_mod.size())) {
      const Mat& q = spec.q_mod[static_cast<std::size_t>(b)];
      validate_modal_weight(q, bs, "/q_mod/" + std::to_string(b));
      Q_mod.block(s0, s0, bs, bs) = 0.5 * (q + q.transpose());
    } else if (spec.q_default.size()) {
      Q_mod.block(s0, s0, bs, bs) =
          bs == 2 ? Mat(0.5 * (spec.q_default + spec.q_default.transpose()))
                  : Mat::Constant(1, 1, spec.q_default(0, 0));
    }
  }
  return Q_mod;
}

/// LQR on the balanced system with Q_bal = T_b' Q_mod T_b (= T_bal^-T Q_mod T_bal^-1).
void design_regulator(const LqgSpec& spec, LqgResult& out) {
  const StateSpace& sb = out.balanced.sys;
  const Mat& Tb = out.balanced.T;
  out.Q_bal = Tb.transpose() * out.Q_mod * Tb;
  out.Q_bal = detail::symmetrized(out.Q_bal);
  const auto lq = lqr(sb.A, sb.B, out.Q_bal, spec.r);
  out.K = lq.K;
  out.X = lq.X;
  out.regulator_poles = lq.closed_loop_poles;
  out.lqr_residual = lq.residual_rel;
}

/// Kalman filter, noise on the balanced state through Gn.
void design_estimator(const LqgSpec& spec, LqgResult& out) {
  const StateSpace& sb = out.balanced.sys;
  const auto n = sb.A.rows();
  const Mat Gn = spec.gn_plant.size() ? Mat(out.T_plant_balanced.partialPivLu().solve(spec.gn_plant))
                 : spec.gn.size()     ? spec.gn
                                      : Mat(spec.gn_scale * Mat::Identity(n, n));
  const Mat Qe = spec.qe.size() ? spec.qe : Mat(spec.qe_scale * Mat::Identity(Gn.cols(), Gn.cols()));
  const auto kf = kalman(sb.A, Gn, sb.C, Qe, spec.re);
  out.L = kf.L;
  out.P = kf.P;
  out.estimator_poles = kf.estimator_poles;
  out.kalman_residual = kf.residual_rel;
}

/// The full-order controller y -> v (u_lqg = -v) of the regulator and the
/// estimator, named after the plant's signals.
StateSpace full_order_controller(const StateSpace& plant, const LqgResult& out) {
  const StateSpace& sb = out.balanced.sys;
  StateSpace k;
  k.A = sb.A - sb.B * out.K - out.L * sb.C + out.L * sb.D * out.K;
  k.B = out.L;
  k.C = out.K;
  k.D = Mat::Zero(out.K.rows(), plant.C.rows());
  k.input_names = plant.output_names;
  k.output_names = plant.input_names;
  return k;
}

/// The controller reduced to spec.reduced_order states (the full one when
/// that is 0 or not below n).
void reduce_controller(const LqgSpec& spec, LqgResult& out) {
  const StateSpace& k = out.controller_full;
  if (!(spec.reduced_order > 0 && spec.reduced_order < k.A.rows())) {
    out.controller_reduced = k;
    return;
  }
  ReductionResult red;
  try {
    // An LQG controller need not be stable (the regulator and the estimator
    // are, their interconnection K(s) not necessarily): its unstable poles are
    // kept exactly and only the stable part is reduced.
    red = reduce_stable_part(k, spec.reduced_order, spec.reduction);
  } catch (const ConfigError& e) {
    throw ConfigError("/reduced_order", std::string("cannot reduce the full-order controller: ") + e.what());
  } catch (const NumericError& e) {
    throw NumericError(std::string("design_lqg: reducing the full-order controller failed: ") + e.what());
  }
  out.controller_reduced = red.sys;
  out.controller_reduced.input_names = k.input_names;
  out.controller_reduced.output_names = k.output_names;
  out.hsv_controller = red.hsv;
  out.error_bound = red.error_bound;
  out.hinf_error = red.hinf_error;
  out.controller_unstable_poles = red.unstable_order;
}

}  // namespace

LqgResult design_lqg(const StateSpace& plant, const LqgSpec& spec) {
  validate_spec(plant, spec);
  LqgResult out;
  out.modal = modal_form(plant);
  out.Q_mod = spec.q.size() ? detail::symmetrized(Mat(out.modal.T.transpose() * spec.q * out.modal.T))
                            : modal_weight(out.modal, spec);
  // Balanced realization of the modal system, xi = T_b chi.
  out.balanced = balanced_realization(out.modal.sys);
  out.T_plant_balanced = out.modal.T * out.balanced.T;
  out.hsv_plant = out.balanced.hsv;
  design_regulator(spec, out);
  design_estimator(spec, out);
  out.controller_full = full_order_controller(plant, out);
  reduce_controller(spec, out);
  out.controller_discrete =
      spec.discretization == ControllerDiscretization::kTustin
          ? c2d_tustin(out.controller_reduced, spec.ts_s, spec.prewarp_rad_s)
          : c2d_zoh(out.controller_reduced, spec.ts_s);
  return out;
}

}  // namespace amb::design
