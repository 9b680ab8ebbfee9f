// The nonlinear rig engine: the same modal rotor integrated by SUNDIALS CVODE
// with the full magnet force law and speed-dependent gyroscopics.
//
// Why it exists: it is the reference the linear ZOH engine is checked against
// (small motions: the two agree; large motions: the magnet law stiffens), and
// it is selectable for runs that leave the linear range (touch-down, large
// unbalance, run-ups through criticals with large orbits).
//
// Model. The modal system is the pseudo-modal projection WITHOUT the AMB
// open-loop stiffness (rotor_modal_system(fem, cutoff, false): structure +
// coupling + linear bearings define the basis), and every actuator channel
// adds its differential magnet force (numerics/model/amb.hpp)
//   f = k [(i0 + i)^2 / (g0 - x)^2 - (i0 - i)^2 / (g0 + x)^2],
// at the actuator displacement x = a_c r, with i the coil current. The
// spin speed inside a tick is the linear ramp Omega(t) and enters C + Omega(t) G
// and the unbalance force m e Omega(t)^2 [cos, sin](theta(t) + phi) exactly;
// amplifier and sensor lags are states; a fractional input delay splits the
// tick into two integration segments. Steps and sines switch on at tick
// boundaries like the linear engine, so the two see the same inputs.
//
// Integration: BDF (default; the kept modes reach the cutoff, so the system
// is stiff relative to the tick) or Adams, dense direct linear solver with an
// analytic Jacobian, tight tolerances (rtol 1e-10 by default). Inputs jump at
// tick (and delay-split) boundaries, so each segment is a fresh initial-value
// problem: CVodeReInit + stop time at the segment end, which keeps CVODE from
// stepping across a discontinuity.
//
// C boundary: the RHS and Jacobian callbacks are noexcept, catch everything
// and return -1 (unrecoverable) instead of letting an exception through.
//
// Allocation: all CVODE memory (vectors, dense matrix, solver) is created in
// configure(); step() calls CVodeReInit/CVodeSetStopTime/CVode, which reuse it.
// The RHS uses preallocated Eigen work vectors. The "no allocation per step"
// claim is checked with the counting allocator in the tests; this engine is
// not meant for the 10 kHz budget (it costs tens of microseconds per tick).
#pragma once

#include <cstdint>
#include <vector>

#include "numerics/model/amb.hpp"
#include "numerics/model/rotor.hpp"
#include "rt/plant/plant_layout.hpp"

namespace amb::plant {

struct NonlinearOptions {
  enum class Method : std::uint8_t { kBdf, kAdams } method = Method::kBdf;
  double rtol = 1e-10;
  double atol_m = 1e-14;  ///< displacement-like states; velocities get atol_m * w_max
  long max_steps_per_segment = 200000;
};

/// The magnet law of each channel (A x, A y, B x, B y) of a rotor whose AMBs
/// are given by magnet geometry, with the "true rig" gains scaled: kx by
/// kx_scale, ki by ki_scale. Since ki = 4 k i0 / g0^2 and kx = 4 k i0^2 / g0^3,
/// the bias i0 is kept and the effective gap g0' = g0 ki_scale / kx_scale and
/// force constant k' = ki' g0'^2 / (4 i0) reproduce both. Throws
/// ConfigError("/ambs/<i>/magnet") for an AMB without magnet geometry.
std::vector<model::AmbLinearisation> rotor_magnet_laws(const model::RotorDescription& rotor,
                                                       double kx_scale = 1.0, double ki_scale = 1.0);

class NonlinearPlant {
 public:
  NonlinearPlant() = default;
  ~NonlinearPlant();
  NonlinearPlant(const NonlinearPlant&) = delete;
  NonlinearPlant& operator=(const NonlinearPlant&) = delete;

  /// `magnets`: one law per channel; empty = the linear force ki i of the
  /// system's ki_n_a (for checking the integrator against the ZOH engine).
  /// Throws ConfigError (sizes, options), NumericError (CVODE set-up).
  void configure(const ModalSystem& sys, const std::vector<model::AmbLinearisation>& magnets,
                 const PlantOptions& options, const NonlinearOptions& nl = {});
  [[nodiscard]] bool configured() const noexcept { return cvode_ != nullptr; }

  void reset() noexcept;
  void set_modal_state(const Vec& r, const Vec& r_dot);

  /// One tick. kNonFinite (state restored) for non-finite input or a CVODE
  /// failure, kNotConfigured before configure().
  StepStatus step(const PlantInput& in) noexcept;
  void output(PlantOutput& out) const noexcept;

  [[nodiscard]] int n_states() const noexcept { return lay_.n_states; }
  [[nodiscard]] std::int64_t tick() const noexcept { return k_; }
  [[nodiscard]] long cvode_steps() const noexcept;
  /// Actuator forces of the current state and coil currents [N].
  [[nodiscard]] std::array<double, kMaxChannels> actuator_forces() const noexcept;

  // Called from the C callbacks.
  int rhs(double t, const double* y, double* ydot) noexcept;
  int jacobian(double t, const double* y, double* J) noexcept;

 private:
  void destroy() noexcept;
  void store_model(const ModalSystem& sys, const PlantOptions& o);
  void create_cvode(const ModalSystem& sys, const NonlinearOptions& nl);
  double force(int c, double x, double i) const noexcept;

  ModalSystem sys_;
  std::vector<model::AmbLinearisation> magnets_;
  PlantLayout lay_;
  double ts_ = 0, f_ = 0, wa_ = 0, ws_ = 0;
  Mat minv_, minv_k_, minv_c_, minv_g_, minv_at_;  // M^-1 (.), minv_at_ = M^-1 A'
  Vec q_re_, q_im_;                                 // unbalance shape
  std::vector<ForceDisturbance> steps_, sines_;
  std::vector<Vec> step_shapes_, sine_shapes_;      // M^-1 applied
  // segment data read by rhs()
  double seg_t0_ = 0, seg_theta0_ = 0, seg_w0_ = 0, seg_alpha_ = 0;
  std::array<double, kMaxChannels> seg_u_{};
  std::array<bool, 8> step_on_{}, sine_on_{};
  // work
  mutable Vec xa_, fa_, gen_, acc_, tmpn_;
  Vec backup_;
  // RT state
  std::int64_t k_ = 0;
  double theta_ = 0, speed_ = 0;
  std::array<double, kMaxChannels> coil_held_{};
  // CVODE
  void* ctx_ = nullptr;  // SUNContext
  void* cvode_ = nullptr;
  void* y_ = nullptr;    // N_Vector
  void* abstol_ = nullptr;
  void* A_ = nullptr;    // SUNMatrix
  void* ls_ = nullptr;   // SUNLinearSolver
};

}  // namespace amb::plant
