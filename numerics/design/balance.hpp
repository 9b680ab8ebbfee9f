// Balanced realizations and balanced model reduction.
//
// Why it is built this way: flexible modes of an AMB rotor are far less
// controllable and observable than the rigid ones, so a fair LQG design and a
// meaningful order reduction both need coordinates in which each state is as
// controllable as it is observable (Moore's balanced realization: Wc = Wo =
// diag(hsv)). The square-root method avoids forming Wc Wo: with Cholesky-type
// factors Wc = Lc Lc', Wo = Lo Lo' (Hammarling, SB03OD, in TB01ID-scaled
// coordinates) and the SVD Lo' Lc = U S V',
//   x = T x_bal,  T = Lc V S^-1/2,   T^-1 = S^-1/2 U' Lo',
// which balances exactly (T^-1 Wc T^-T = T' Wo T = S) and loses no digits in
// the small Hankel singular values the way sqrt(eig(Wc Wo)) does.
//
// Reduction is SLICOT's: AB09BD (singular perturbation approximation, the
// default: it keeps the DC gain, which is what the paper needs from the
// reduced LQG so that the parallel controller does not change the static
// stiffness set by the PID) or AB09AD (balanced truncation, exact at
// infinite frequency instead). Both guarantee
//   hsv(r) <= ||G - Gr||_inf <= 2 sum_{i>r} hsv(i),
// and we measure the achieved ||G - Gr||_inf with AB13DD on the error system
// so the caller sees the real number, not only the bound.
//
// An LQG controller need not be stable, and balanced methods need a stable
// system. reduce_stable_part (AB09ND / AB09MD) splits G = G_s + G_u, keeps the
// unstable part exactly and reduces the stable one, with the bound above on
// the stable part's Hankel singular values.
#pragma once

#include "rt/core/types.hpp"

namespace amb::design {

/// Balanced realization x = T x_bal of a stable, minimal system.
struct BalancedRealization {
  StateSpace sys;  ///< balanced: Wc = Wo = diag(hsv)
  Mat T, Tinv;     ///< x = T x_bal, x_bal = Tinv x
  Vec hsv;         ///< Hankel singular values, decreasing
  double balance_error = 0;  ///< max(||Wc_bal - S||, ||Wo_bal - S||)_F / hsv(0), check of the result
};

/// Square-root balanced realization of a stable continuous system.
/// Throws ConfigError on bad dimensions, NumericError if A is not stable or
/// the system is not minimal to working precision (smallest hsv <= 1e-14 *
/// largest: T would be singular -- reduce() the system instead).
BalancedRealization balanced_realization(const StateSpace& sys);

/// Hankel singular values of a stable system, decreasing (square-root method).
Vec hankel_singular_values(const StateSpace& sys);
Vec hankel_singular_values(const DiscreteStateSpace& sys);

enum class ReductionMethod {
  kSingularPerturbation,  ///< AB09BD, DC gain preserved (continuous: G(0) = Gr(0))
  kTruncation,            ///< AB09AD, plain balanced truncation (D preserved, G(inf) = Gr(inf))
};

/// Reduced model and its quality.
struct ReductionResult {
  StateSpace sys;              ///< reduced system, order <= requested
  Vec hsv;                     ///< hsv of the ORIGINAL system, decreasing
  double error_bound = 0;      ///< 2 * sum of the discarded hsv
  double hinf_error = 0;       ///< achieved ||G - Gr||_inf (AB13DD)
  double hinf_error_freq_rad_s = 0;  ///< where it is attained
  Eigen::Index unstable_order = 0;   ///< reduce_stable_part: unstable poles kept exactly
};

/// Reduce a stable continuous system to `order` states (0 <= order <= n).
/// If the system is not minimal the order may come out lower (SLICOT drops
/// states with hsv below n eps hsv(0)); error_bound uses the states actually
/// discarded. Throws ConfigError("/order") if out of range, NumericError if A
/// is not stable.
ReductionResult reduce(const StateSpace& sys, Eigen::Index order,
                       ReductionMethod method = ReductionMethod::kSingularPerturbation);

/// Reduce a system that may be unstable (SLICOT AB09ND / AB09MD): split
/// G = G_s + G_u additively (G_u: the poles with Re >= -sqrt(eps), kept exactly
/// in the leading unstable_order states of the result, upper real Schur form),
/// reduce G_s by the chosen method (singular perturbation keeps the DC gain of
/// G_s, hence G(0) = Gr(0) when G has no pole at 0), and return Gr = G_sr + G_u.
/// `order` counts all states, unstable ones included. hsv are the stable
/// part's, error_bound = 2 * sum of its discarded hsv, and hinf_error is the
/// measured ||G_s - G_sr||_inf = ||G - Gr||_inf (G_u cancels exactly).
/// Throws ConfigError("/order") if order is out of [0, n] or below the number
/// of unstable poles; NumericError when SLICOT cannot separate the stable and
/// unstable parts (eigenvalues too close across the boundary).
ReductionResult reduce_stable_part(const StateSpace& sys, Eigen::Index order,
                                   ReductionMethod method = ReductionMethod::kSingularPerturbation);

/// H-infinity norm (peak of sigma_max over frequency) of a stable system via
/// AB13DD, returning {norm, frequency [rad/s]}.
std::pair<double, double> hinf_norm(const StateSpace& sys);
/// Discrete: frequency in rad/s (rad/sample / ts_s).
std::pair<double, double> hinf_norm(const DiscreteStateSpace& sys);

}  // namespace amb::design
