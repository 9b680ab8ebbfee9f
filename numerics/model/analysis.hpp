// Rotordynamic analyses on the assembled FEM model: damped modes at a speed,
// the Campbell diagram with mode tracking, critical speeds, the steady-state
// unbalance response over speed, and the API 684 amplification factor and
// separation margin from its peaks.
//
// Damped modes come from the first-order form
//   [q; q']' = [0 I; -M^-1 K, -M^-1 (C + Omega G)] [q; q'],
// an eigenproblem of size 2 n_dof solved densely (Eigen's real Schur based
// EigenSolver): rotors of a few hundred DOF are the norm here, and the dense
// solve is exact and robust where shift-invert would need tuning.
//
// Whirl: for a mode e^{lambda t}, Im lambda > 0, with complex x and y
// amplitudes X, Y at a node, the orbit turns counter-clockwise (x towards y,
// the spin direction for Omega > 0) when Im(X conj(Y)) > 0 (X = 1, Y = -i is
// x = cos, y = sin). The amplitude-weighted directivity
//   D = sum 2 Im(X conj Y) / sum (|X|^2 + |Y|^2)  in [-1, 1]
// classifies the mode: D > 0.05 Forward, D < -0.05 Backward, else Mixed;
// real modes (overdamped, or the unstable rigid AMB modes) have no whirl.
//
// The Campbell diagram is computed in a pseudo-modal basis: the undamped
// planar modes of each plane (with supports, at standstill), the lowest
// `basis_modes` of them, onto which M, K, C and G(Omega) are projected. The
// lowest branches converge fast in the basis size (a test compares with the
// full model), and it turns a 400-state eigenproblem per speed into an
// 80-state one.
//
// Mode tracking along the Campbell diagram pairs the modes at consecutive
// speeds by the modal assurance criterion of their displacement shapes
// (greedy on the largest MAC), so crossing branches keep their identity.
//
// Only resonant modes are tracked and can give critical speeds: a mode of
// damping ratio zeta has the receptance 1/(wn^2 - W^2 + 2 i zeta wn W), whose
// magnitude has a maximum (at W = wn sqrt(1 - 2 zeta^2)) only for
// zeta < 1/sqrt(2); the unbalance response W^2/(...) likewise peaks (at
// W = wn / sqrt(1 - 2 zeta^2)) only then. A mode at or above that damping --
// an overdamped pair made slightly complex by gyroscopic coupling, the
// integrator pole of a PID-levitated rotor -- responds with no peak at any
// speed, so a crossing of its tiny "damped frequency" with the 1x line is not
// a critical speed (it showed up as criticals at ~0 and ~100-200 rpm).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "numerics/model/fem.hpp"

namespace amb::model {

enum class Whirl { kForward, kBackward, kMixed, kNone };
const char* to_string(Whirl w);

struct DampedMode {
  cdouble eigenvalue;         ///< 1/s
  double damped_freq_hz = 0;  ///< |Im lambda| / 2 pi
  double natural_freq_hz = 0; ///< |lambda| / 2 pi
  double zeta = 0;            ///< -Re lambda / |lambda|  (negative: unstable)
  Whirl whirl = Whirl::kNone;
  CVec shape;                 ///< displacement part, n_dof, max entry 1
  /// Mode-frequency evaluation of tabulated supports (CoefficientEvaluation):
  /// the frequency the tables were read at for this mode [rad/s], the fixed
  /// point's iterations (0: not iterated) and whether it converged.
  double coefficient_frequency_rad_s = 0;
  int coefficient_iterations = 0;
  bool coefficients_converged = true;
};

/// At which frequency tabulated support coefficients are read (see the header).
struct CoefficientEvaluation {
  enum class At { kRotorSpeed, kModeFrequency } at = At::kRotorSpeed;
  double tolerance = 1e-10;  ///< relative, on the mode's damped frequency (floor 1 rad/s)
  int max_iterations = 50;
};

/// ConfigError("/coefficients/...") for a tolerance outside (0, 1e-2] or an
/// iteration limit outside 1..1000.
void validate(const CoefficientEvaluation& e);

/// Modes at spin speed Omega [rad/s], with Im(lambda) >= 0 (one of each pair),
/// sorted by damped frequency, then natural frequency. At most `max_modes`
/// (all when <= 0).
/// Tabulated supports are read at Omega, or per mode as `evaluation` says
/// (the fixed point then runs on the lowest max_modes, or all, oscillatory modes).
std::vector<DampedMode> damped_modes(const FemModel& model, Boundary b, double omega_rad_s,
                                     int max_modes = 0, const CoefficientEvaluation& evaluation = {});

/// Damping ratio at and above which a mode has no resonance peak (see the
/// header): 1/sqrt(2). Such modes are not tracked in Campbell diagrams.
inline constexpr double kResonantZetaLimit = 0.70710678118654752;

/// True when the mode is oscillatory with a resonance peak: Im lambda > 0 and
/// zeta < kResonantZetaLimit (an unstable mode, zeta < 0, is resonant too).
bool is_resonant(const DampedMode& d);

struct CampbellBranch {
  std::vector<double> freq_hz;  ///< damped frequency at each speed
  std::vector<double> zeta;
  Whirl whirl = Whirl::kNone;    ///< dominant classification over speeds > 0
  /// Per speed, the mode's coefficient fixed point (DampedMode): iterations
  /// (0 when not iterated or no mode) and whether it converged.
  std::vector<int> coefficient_iterations;
  std::vector<bool> coefficients_converged;
};

struct CriticalSpeed {
  int branch = 0;
  double speed_rpm = 0;
  double freq_hz = 0;
  Whirl whirl = Whirl::kNone;
  CVec shape;  ///< the branch's displacement shape at the tracked speed nearer the crossing
};

struct CampbellResult {
  std::vector<double> speeds_rpm;
  std::vector<CampbellBranch> branches;  ///< ordered by frequency at the first speed
  /// Crossings of the branches with the 1x line f = rpm/60, in speed order;
  /// forward whirl branches are the ones unbalance excites.
  std::vector<CriticalSpeed> critical_speeds;
};

/// Campbell diagram: `n_branches` lowest resonant modes (is_resonant) tracked over the
/// given speeds (rpm, ascending). Throws ConfigError for an empty or
/// non-ascending speed list, and ConfigError("/n_branches") when fewer than
/// n_branches modes are resonant at the first speed (a branch is born there;
/// overdamped and real modes are never branches).
/// basis_modes <= 0 means the complete basis (all modes: the full model).
/// Tabulated supports are read as `evaluation` says (the header); the basis is
/// then taken at each speed from the stiffness there.
CampbellResult campbell(const FemModel& model, Boundary b, const std::vector<double>& speeds_rpm,
                        int n_branches, int basis_modes = 24, const CoefficientEvaluation& evaluation = {});

/// The mode tracking of campbell() for any speed-dependent system whose
/// modes can be given as displacement shapes in the model's DOFs (e.g. the
/// rotor in closed loop with its AMB controller, numerics/design/rotor):
/// `modes_at(omega_rad_s)` returns the modes at a speed (any order; only
/// resonant ones, is_resonant, are tracked). A branch with no resonant match
/// at a speed is NaN there; a critical speed is reported only between two
/// speeds where its branch is resonant. ConfigError("/n_branches") when the
/// first speed has fewer than n_branches resonant modes.
CampbellResult track_campbell(const std::vector<double>& speeds_rpm, int n_branches,
                              const std::function<std::vector<DampedMode>(double)>& modes_at);

/// A DampedMode from an eigenvalue and its displacement shape (n_dof,
/// normalised here), with frequency, damping and whirl filled in.
DampedMode make_mode(const FemModel& model, cdouble eigenvalue, CVec displacement_shape);

/// Projection basis of the pseudo-modal method: columns are the lowest
/// `modes_per_plane` undamped planar modes of the x and of the y plane, laid
/// out in the global DOF order (n_dof x 2 modes_per_plane).
Mat pseudo_modal_basis(const FemModel& model, Boundary b, int modes_per_plane);
/// The same basis from a given stiffness (e.g. K(b, w), the rotor assembled at w).
Mat basis_of_stiffness(const FemModel& model, const Mat& K, int modes_per_plane);

/// Unbalance m*e [kg m] at a node, angular position phase_rad at t = 0. With
/// position_m it acts at that axial position instead (node is then -1, see
/// at()): on the node there, or between nodes through the element's shape
/// functions (FemModel::load_point), never snapped to a node. The simulated
/// rig (rt/plant) takes node-based unbalances only; node -1 is refused there
/// as "no such node", never read as node 0.
struct Unbalance {
  int node = 0;
  double mass_eccentricity_kg_m = 0;
  double phase_rad = 0;
  std::optional<double> position_m = std::nullopt;

  static Unbalance at(double position_m, double mass_eccentricity_kg_m, double phase_rad = 0.0) {
    return {-1, mass_eccentricity_kg_m, phase_rad, position_m};
  }
};

struct OrbitResponse {
  cdouble x, y;             ///< complex amplitudes, m: x(t) = Re(X e^{i Omega t})
  double major_m = 0;       ///< orbit major semi-axis (the "orbit radius")
  double minor_m = 0;
  double forward_m = 0, backward_m = 0;  ///< circular components
};

struct UnbalanceResponse {
  std::vector<double> speeds_rpm;
  std::vector<int> nodes;
  /// response[speed][node]
  std::vector<std::vector<OrbitResponse>> response;
};

/// Orbit of a node from its complex x and y amplitudes.
OrbitResponse orbit(cdouble x, cdouble y);

/// The complex force amplitudes of the unbalance at spin speed omega [rad/s],
/// n_dof: F_x = m e W^2 e^{i phase}, F_y = -i F_x (a force turning with the rotor),
/// at the node or through the shape functions at position_m. ConfigError
/// ("/unbalance/<i>/node" or ".../position_m") for a node or position off the model.
CVec unbalance_force(const FemModel& model, const std::vector<Unbalance>& unbalance, double omega_rad_s);

/// Steady-state synchronous response: (K - W^2 M + i W (C + W G)) Q = F with
/// F_x = m e W^2 e^{i phase}, F_y = -i F_x (a force turning with the rotor);
/// tabulated supports read at W (the response frequency).
UnbalanceResponse unbalance_response(const FemModel& model, Boundary b,
                                     const std::vector<double>& speeds_rpm,
                                     const std::vector<Unbalance>& unbalance,
                                     const std::vector<int>& nodes);

/// API 684 (and API 617) evaluation of one response peak.
struct ResponsePeak {
  double speed_rpm = 0;     ///< Nc
  double amplitude_m = 0;
  std::optional<double> n1_rpm, n2_rpm;  ///< half-power (peak/sqrt 2) points, when inside the sweep
  std::optional<double> amplification_factor;  ///< AF = Nc / (N2 - N1)
  double separation_margin_pct = 0;   ///< distance to the operating range, % of the nearer limit
  double required_margin_pct = 0;     ///< API 617: 0 if AF < 2.5, else below-range
                                      ///< min(16, 17(1 - 1/(AF-1.5))), above-range
                                      ///< min(26, 10 + 17(1 - 1/(AF-1.5)))
  bool inside_operating_range = false;
  bool margin_ok = true;
};

/// Local maxima of an amplitude curve (rpm ascending) that stand above both
/// neighbours and above `min_prominence` x the curve's maximum, evaluated
/// against the operating range [op_min_rpm, op_max_rpm]. The peak is refined
/// by a parabola through the three points around it.
std::vector<ResponsePeak> find_peaks(const std::vector<double>& speeds_rpm,
                                     const std::vector<double>& amplitude_m, double op_min_rpm,
                                     double op_max_rpm, double min_prominence = 0.05);

}  // namespace amb::model
