// LQG vibration-suppression controller with modal weighting (Jeon, Ahn, Han,
// Sec. 3, Eq. (9)), designed as a PARALLEL controller on a PID-stabilised
// plant.
//
// Why it is built this way: an LQG designed directly on the open-loop
// unstable AMB rotor has no guaranteed margins and its flexible-mode weights
// disturb the unstable rigid modes. The paper first stabilises the rotor with
// a PID, then designs an LQG for the resulting STABLE plant (input: a current
// added to the PID output; output: the sensors) in coordinates where every
// mode can be weighted separately and fairly:
//   1. modal form (modal.hpp): blocks ordered by natural frequency, with the
//      normalisation documented there (per-block ||B_i|| = ||C_i||, xi_1 =
//      the sensed coordinate);
//   2. balanced realization of the modal system (balance.hpp), xi = T_b chi
//      (the paper's T_bal is T_b^-1, chi = T_bal xi);
//   3. LQR in balanced coordinates with Eq. (9)'s weight
//        Q_bal = T_bal^-T Q_mod T_bal^-1 = T_b' Q_mod T_b,
//        Q_mod = blkdiag(q_1, q_2, ...), one symmetric block per modal block,
//      so chi' Q_bal chi = xi' Q_mod xi: q_i weights mode i;
//   4. Kalman filter in balanced coordinates: PROCESS NOISE ENTERS THE
//      BALANCED STATE through Gn (n x nw, default gn_scale * I_n, the paper's
//      Gn = 0.7 I), chi' = A chi + B u + Gn w, E[w w'] = Qe (default
//      qe_scale * I, the paper's 150 I), y = C chi + D u + v, E[v v'] = Re
//      (paper 0.05 I). Balanced coordinates make "equal noise on every state"
//      mean equal noise per unit of Hankel singular value, which is why the
//      paper can use scalar multiples of I;
//   5. controller (full order n):
//        chi^' = (A - B K - L C + L D K) chi^ + L y,   v = K chi^,
//      and the current ADDED TO THE PID OUTPUT is u_lqg = -v = -K chi^
//      (negative-feedback convention of checks.hpp: the LQG is a controller
//      y -> v with u = -v, and the PID+LQG controller is parallel(pid, lqg));
//   6. reduction to `reduced_order` states by singular perturbation (AB09BD,
//      keeps the controller's DC gain, hence the static stiffness the PID
//      sets plus the LQG's DC contribution) or balanced truncation;
//   7. discretisation of the reduced controller (Tustin, optionally
//      prewarped, or ZOH) at the loop's sample time.
// Inputs are validated first and errors name the spec field.
#pragma once

#include <vector>

#include "rt/core/types.hpp"
#include "numerics/design/balance.hpp"
#include "numerics/design/modal.hpp"

namespace amb::design {

enum class ControllerDiscretization { kTustin, kZoh };

/// LQG design parameters (field names are the JSON pointers in errors).
struct LqgSpec {
  /// "/q_mod/i": weight of modal block i (frequency order, real-pole blocks
  /// included, see ModalResult of the result): symmetric, 2x2 for a complex
  /// pair, 1x1 for a real pole, diagonal >= 0 and |off-diagonal| <= each
  /// diagonal entry (the paper's rule guaranteeing Q_mod >= 0).
  std::vector<Mat> q_mod;
  /// "/q_default": weight of blocks beyond q_mod.size() (2x2; a 1x1 block
  /// uses its (0,0) entry). Empty = zero weight.
  Mat q_default;
  /// "/q": the state weight as a full n x n matrix in the PLANT's own
  /// coordinates (symmetric positive semi-definite), instead of q_mod /
  /// q_default: x' q x = xi' (T' q T) xi in modal coordinates x = T xi.
  Mat q;
  Mat r;                        ///< "/r": nu x nu, symmetric positive definite
  Mat qe;                       ///< "/qe": nw x nw process noise covariance; empty = qe_scale * I
  double qe_scale = 150.0;      ///< "/qe_scale"
  Mat gn;                       ///< "/gn": n x nw noise coupling (balanced coords); empty = gn_scale * I_n
  double gn_scale = 0.7;        ///< "/gn_scale"
  /// Gn in the PLANT's coordinates (x' = A x + B u + Gn_plant w), instead of
  /// gn: converted to the balanced coordinates as Tbal^-1 Gn_plant. "/gn".
  Mat gn_plant;
  Mat re;                       ///< "/re": ny x ny measurement noise covariance, > 0
  Eigen::Index reduced_order = 6;  ///< "/reduced_order": 0 or n means no reduction; > n is refused
  ReductionMethod reduction = ReductionMethod::kSingularPerturbation;
  double ts_s = 1e-4;           ///< "/ts_s": controller sample time [s]
  ControllerDiscretization discretization = ControllerDiscretization::kTustin;
  double prewarp_rad_s = 0.0;   ///< "/prewarp_rad_s": Tustin prewarp (0 = none)
};

struct LqgResult {
  ModalResult modal;               ///< modal form of the plant (block order defines q_mod)
  BalancedRealization balanced;    ///< balanced realization of modal.sys (xi = T chi)
  Mat Q_mod, Q_bal;                ///< weights in modal and balanced coordinates
  Mat T_plant_balanced;            ///< x = T chi: plant coordinates from balanced ones (modal T times balanced T)
  Mat K;                           ///< nu x n regulator gain (balanced coords), u = -K chi^
  Mat L;                           ///< n x ny estimator gain (balanced coords)
  Mat X, P;                        ///< regulator / estimator Riccati solutions
  CVec regulator_poles;            ///< eig(A - B K)
  CVec estimator_poles;            ///< eig(A - L C)
  double lqr_residual = 0, kalman_residual = 0;
  StateSpace controller_full;      ///< y -> v (u_lqg = -v), n states, balanced coords
  StateSpace controller_reduced;   ///< y -> v, reduced_order states
  DiscreteStateSpace controller_discrete;  ///< discretised reduced controller, y -> v
  Vec hsv_plant;                   ///< Hankel singular values of the plant
  Vec hsv_controller;              ///< of the full controller's stable part (empty if not reduced)
  double error_bound = 0;          ///< 2 * sum of discarded controller hsv
  double hinf_error = 0;           ///< achieved ||K_full - K_red||_inf
  /// Unstable poles of the full-order controller (Re >= -sqrt(eps)): an LQG
  /// is not stable in general. They are kept exactly in the reduced one, and
  /// only the stable part is reduced (balance.hpp, reduce_stable_part).
  Eigen::Index controller_unstable_poles = 0;
};

/// Design the parallel LQG for a STABLE continuous plant (the PID-stabilised
/// plant from the added current input to the sensors).
/// Throws ConfigError naming the field ("/plant" unstable or malformed,
/// "/q_mod" too many blocks, "/q_mod/i" bad block, "/q_default", "/r", "/re",
/// "/qe", "/gn", "/reduced_order", "/ts_s", "/prewarp_rad_s"), NumericError
/// when a numerical step fails (e.g. the full controller is unstable and
/// cannot be reduced by balanced methods: then set reduced_order = 0).
LqgResult design_lqg(const StateSpace& plant, const LqgSpec& spec);

/// Validation of one modal weight block (exposed for the codecs).
/// Throws ConfigError(field, ...).
void validate_modal_weight(const Mat& q, Eigen::Index block_size, const std::string& field);

}  // namespace amb::design
