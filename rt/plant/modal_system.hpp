// The second-order modal system both plant engines integrate.
//
// Why a separate, generic description: the linear (ZOH) and the nonlinear
// (CVODE) engines integrate the same kind of equation,
//
//   M r'' + (C + Omega G) r' + K r = sum_c a_c' f_c + F_x' fx + F_y' fy,
//
// in generalised coordinates r (n of them), with the actuator forces f_c
// acting through the rows a_c of `actuator_disp` (channel c's displacement is
// x_c = a_c r, and by reciprocity its force enters as a_c' f_c), and external
// forces fx, fy at "nodes" entering through the columns of force_x / force_y.
// A rotor is one instance (r = the pseudo-modal coordinates of the FEM model
// q = T r, so every matrix is T' (.) T and every force shape a row/column of
// T), a textbook oscillator is another (n = 1, M = m, K = k, all shapes 1).
// Keeping the engines on this description lets the tests check them against
// closed forms and then run the identical code on the rotor.
//
// Rotor projection (pseudo-modal method, numerics/model/analysis.hpp): T holds the
// undamped planar modes of each plane whose natural frequency lies below the
// cutoff (the unstable AMB modes, reported with negative frequency, are always
// kept), x plane and y plane, laid out in the global DOF order; M, K, C and G
// are projected with T, so gyroscopic coupling between the planes is kept at
// every speed. Two variants differ only in the stiffness that defines the
// basis and the projected K:
//   - with_open_loop_stiffness = true:  K = K(Boundary::kAmbLevitated), i.e. the
//     structure, the supports and the AMB open-loop stiffness -kx. The linear
//     engine adds the actuator force ki i on top (paper Eq. 2).
//   - with_open_loop_stiffness = false: K = K_struct + K_support only; the
//     nonlinear engine adds the full magnet force f(x, i), which contains the
//     kx x term itself.
//
// Static correction: the truncated modes still respond quasi-statically, and
// near the antiresonances of the current-to-sensor FRF (500-721 Hz) that
// compliance is ~2 % of |G|. The basis therefore also carries the residual
// compliance R = K^-1 - T (T' K T)^-1 T' (exact for the truncated modes at
// zero frequency; their dynamic amplification below 721 Hz is < 15 % of this
// small term with a 2 kHz cutoff), which the linear engine adds as a
// feedthrough from the actuator and external forces to the outputs (and into
// the sensor lag). It needs K nonsingular; with_open_loop_stiffness = false
// systems (the nonlinear engine) carry none.
//
// Channel order of actuators and sensors: bearing A x, A y, B x, B y (the
// loop's channel order, rt/loop/io_backend.hpp), i.e. AMB 0 x, AMB 0 y,
// AMB 1 x, AMB 1 y. Monitored outputs: plane 0 x, plane 0 y, plane 1 x, ...
#pragma once

#include <vector>

#include "rt/core/types.hpp"
#include "numerics/model/fem.hpp"

namespace amb::plant {

/// Most current / sensor channels an engine supports (the loop's 4 axes).
inline constexpr int kMaxChannels = 4;
/// Most monitored displacement outputs (3 planes x 2).
inline constexpr int kMaxMonitored = 6;

struct ModalSystem {
  Mat M, C, K, G;        ///< n x n; G multiplies the spin speed Omega [rad/s]
  Mat actuator_disp;     ///< n_ch x n: displacement at each actuator channel [m per unit r]
  Vec ki_n_a;            ///< n_ch: current gain of each channel (linear engine) [N/A]
  Mat sensor_disp;       ///< n_ch x n: displacement at each sensor channel
  Mat monitored_disp;    ///< n_mon x n (<= kMaxMonitored rows)
  Mat force_x, force_y;  ///< n x n_nodes: generalised force of 1 N in x / y at a node
  Vec mode_freq_hz;      ///< natural frequency of each basis vector (signed; info only)
  /// Static residual compliance of the truncated modes (mode-acceleration
  /// correction), optional (0 columns = none). Rows: the outputs [sensors
  /// (n_ch); actuators (n_ch); monitored (n_mon)]; columns: a unit force at
  /// each actuator channel, resp. in x / y at each node [m/N].
  Mat residual_actuator, residual_force_x, residual_force_y;
  Mat basis;             ///< the projection T (n_dof x n) for rotor systems; empty otherwise

  [[nodiscard]] int n() const { return static_cast<int>(M.rows()); }
  [[nodiscard]] int n_channels() const { return static_cast<int>(actuator_disp.rows()); }
  [[nodiscard]] int n_monitored() const { return static_cast<int>(monitored_disp.rows()); }
  [[nodiscard]] int n_nodes() const { return static_cast<int>(force_x.cols()); }
};

/// Throws ConfigError naming the first inconsistent member ("/K", "/force_y")
/// if dimensions disagree, M is not symmetric positive definite, there are more
/// than kMaxChannels channels or kMaxMonitored monitored rows, or an entry is
/// not finite.
void validate(const ModalSystem& sys);

/// Pseudo-modal projection of an assembled rotor (see the header comment):
/// per plane, the planar modes with natural frequency < cutoff_hz. The
/// monitored outputs are the model's monitor planes (at most 3). Throws
/// ConfigError("/cutoff_hz") if cutoff_hz <= 0 or no mode lies below it,
/// ConfigError("/ambs") unless the model has exactly 2 AMBs, and
/// ConfigError("/monitor_planes") for more than 3 planes.
ModalSystem rotor_modal_system(const model::FemModel& fem, double cutoff_hz, bool with_open_loop_stiffness,
                               bool static_correction = true);

/// A copy of the nominal model as the "true" rig: AMB open-loop stiffness
/// scaled by kx_scale (K_amb and amb_kx_n_m), current gain by ki_scale
/// (amb_ki_n_a). Throws ConfigError("/kx_scale", "/ki_scale") unless > 0.
model::FemModel scale_amb_gains(const model::FemModel& fem, double kx_scale, double ki_scale);

}  // namespace amb::plant
