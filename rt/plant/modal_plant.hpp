// The linear plant's one-tick map in modal form, stepped for several
// independent experiments at once: the offline (campaign) engine.
//
// Why: LinearPlant::step() is one dense product x+ = W [x; inputs], O(n^2) in
// the states (44 for the paper rig with its lags), and it is what a simulated
// FRF campaign spends most of its time on. At a fixed speed the map
// decouples: with Ad = W's state block and V its eigenvectors, z = V^-1 x
// steps as
//     z+ = Lambda z + V^-1 W_in w,      y = (C V) z + feedthrough,
// Lambda real block diagonal (1x1 for real eigenvalues, [[a, b], [-b, a]] for
// a pair a +- ib): O(n) for the state, O(n x inputs) for the inputs and O(n x
// outputs) for the outputs. It is the same exact ZOH (the columns of W are
// today's, only transformed), so it matches the dense step to rounding; the
// tests say how closely (rt/plant/modal_plant_test.cpp).
//
// How the eigenvectors are found robustly: the map is block triangular. The
// amplifier-lag states are sources (their rows of Ad hold only the diagonal),
// the sensor-lag states sinks (their columns hold only the diagonal), and the
// mechanical block splits into independent parts by its exact zeros (at
// standstill the x and y planes are exactly decoupled, with the same modes:
// repeated eigenvalues that a general eigensolver would mix). Only each
// mechanical part goes to an eigensolver; the lag states' eigenvectors follow
// in closed form. The decomposition is checked (residual of Ad V = V Lambda
// and the condition of V) and refused with ConfigError when it is not good
// enough; callers then stay on the dense engine.
//
// Batched: the state is n x B, each state's B lanes contiguous, so one tick
// of B experiments is three small matrix-matrix products done as loops over
// the lanes, which the compiler vectorises. The kernel is compiled twice, for
// the baseline x86-64 ISA and for AVX2 + FMA, and chosen at run time from the
// CPU (KernelIsa::kAuto); the two differ by rounding only (FMA), tested.
//
// Scope: one constant speed, exactly a speed-table entry (exact_grid_index),
// every lane at the same tick. Lanes differ in their current commands only
// (disturbances and unbalance are the plant's, the same in every lane). Not
// the live RT engine (that stays LinearPlant, one experiment), but step() is
// RT-safe all the same: noexcept, no allocation after configure (tested).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "rt/plant/linear_plant.hpp"

namespace amb::plant {

enum class KernelIsa : std::uint8_t {
  kAuto,     ///< the best the CPU supports
  kGeneric,  ///< baseline ISA (SSE2 on x86-64), portable C++
  kAvx2,     ///< AVX2 + FMA (x86-64 only; ConfigError where the CPU lacks it)
};

/// True when this CPU can run KernelIsa::kAvx2.
[[nodiscard]] bool cpu_has_avx2_fma() noexcept;

class ModalPlant {
 public:
  ModalPlant() = default;

  /// Modal form of `dense`'s map at exactly speed_rad_s (a table entry:
  /// dense.exact_grid_index(speed) >= 0), `lanes` experiments. Copies what it
  /// needs: `dense` may go away afterwards. Throws ConfigError (not configured,
  /// off-grid speed, lanes < 1, no well-conditioned modal form, kAvx2 on a CPU
  /// without it).
  void configure(const LinearPlant& dense, double speed_rad_s, int lanes, KernelIsa isa = KernelIsa::kAuto);
  [[nodiscard]] bool configured() const noexcept { return lanes_ > 0; }

  /// Every lane at rest, tick 0, rotor angle 0.
  void reset() noexcept;

  /// The commands lane b holds during the next step (as PlantInput's
  /// current_A and previous_current_A; the speed is the configured one).
  void set_current(int lane, const std::array<double, kMaxChannels>& late,
                   const std::array<double, kMaxChannels>& early) noexcept;
  /// Advance every lane one tick. kNonFinite (nothing stepped) when an input is not finite.
  StepStatus step() noexcept;

  /// Lane b at the current tick, as LinearPlant::output gives it.
  void output(int lane, PlantOutput& out) const noexcept;
  /// The loop's part of it, cheaper: sensors, coil currents, monitored outputs.
  [[nodiscard]] double sensor(int lane, int channel) const noexcept { return y_[idx(channel, lane)]; }
  [[nodiscard]] double coil_current(int lane, int channel) const noexcept { return y_[idx(lay_.nc + channel, lane)]; }
  [[nodiscard]] double monitored(int lane, int m) const noexcept { return y_[idx(2 * lay_.nc + m, lane)]; }

  [[nodiscard]] int lanes() const noexcept { return lanes_; }
  [[nodiscard]] int n_states() const noexcept { return n_; }
  [[nodiscard]] std::int64_t tick() const noexcept { return k_; }
  [[nodiscard]] double ts_s() const noexcept { return ts_; }
  [[nodiscard]] double speed_rad_s() const noexcept { return speed_; }
  [[nodiscard]] KernelIsa isa() const noexcept { return isa_; }
  /// Quality of the decomposition: ||Ad V - V Lambda|| / (||Ad|| ||V||) and cond(V) (1-norm estimate).
  [[nodiscard]] double decomposition_residual() const noexcept { return residual_; }
  [[nodiscard]] double basis_condition() const noexcept { return condition_; }
  /// Lane b's state in the dense plant's coordinates (x = V z). Allocates; for tests.
  [[nodiscard]] Vec dense_state(int lane) const;

  /// Lanes are stepped in chunks of this many (the lane stride is padded to a multiple).
  static constexpr int kLaneChunk = 8;
  /// A sparse row-major matrix (its exact zeros left out).
  struct SparseRows {
    std::vector<int> ptr, col;
    std::vector<double> val;
  };
  /// The batched kernel's arguments (modal_kernel.cpp); public for the kernel only.
  struct Kernel {
    int n = 0, stride = 0, rows = 0;
    const double *diag = nullptr, *off = nullptr;
    const int* partner = nullptr;
    const int *F_ptr = nullptr, *F_col = nullptr, *H_ptr = nullptr, *H_col = nullptr, *D_ptr = nullptr, *D_col = nullptr;
    const double *F_val = nullptr, *H_val = nullptr, *D_val = nullptr, *g = nullptr, *yc = nullptr;
    const double* z = nullptr;
    double* zn = nullptr;
    const double* u = nullptr;
    double* y = nullptr;
  };

 private:
  [[nodiscard]] std::size_t idx(int row, int lane) const noexcept {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(stride_) + static_cast<std::size_t>(lane);
  }
  void build_outputs(const LinearPlant::TickMap& m, const Mat& V);
  void common_inputs(double t) noexcept;
  void common_feedthrough(double t, double t1) noexcept;

  PlantLayout lay_;
  int n_ = 0, lanes_ = 0, stride_ = 0, nu_ = 0, rows_ = 0, n_common_ = 0;
  double ts_ = 0, speed_ = 0, theta_ = 0, residual_ = 0, condition_ = 0;
  std::int64_t k_ = 0;
  KernelIsa isa_ = KernelIsa::kGeneric;
  void (*kernel_)(const Kernel&) noexcept = nullptr;
  // modal form: z_new[i] = diag[i] z[i] + off[i] z[partner[i]] + g[i] + F(i, :) u
  std::vector<double> diag_, off_;
  std::vector<int> partner_;
  SparseRows F_;                 // n x nu (lane inputs: late, then early)
  Mat Fc_;                       // n x n_common (steps, unbalance, sines)
  SparseRows H_, D_;             // rows x n, rows x nu; rows: sensors, coils, monitored
  Mat Hact_;                     // nc x n: actuator displacements (output() only)
  Mat Dact_;                     // nc x nc: their current feedthrough (no amplifier lag)
  Mat Vmat_;                     // x = V z
  // common (lane-independent) inputs and feedthrough
  bool unbalance_ = false, residual_on_ = false;
  std::vector<ForceDisturbance> steps_, sines_;
  Mat res_step_, res_sine_;      // rows as H_ (+ actuator rows after them)
  Vec res_unb_re_, res_unb_im_;
  Vec wc_, g_, yc_;
  // lane state (row-major n x lanes) and work
  std::vector<double> z_, zn_, u_, y_;
};

}  // namespace amb::plant
