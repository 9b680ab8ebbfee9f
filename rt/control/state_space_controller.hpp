// General discrete state-space controller for the RT thread.
//
//   x[k+1] = A x[k] + B y[k]
//   u[k]   = C x[k] + D y[k]
//
// n <= kMaxStates states, ny <= kMaxIo inputs (measurements, m), nu <= kMaxIo
// outputs (currents, A). This is the shape of the paper's LQG controller
// (estimator + state feedback, already discretised by numerics/design), running in
// parallel with the PID (parallel.hpp).
//
// Storage is Eigen's bounded dynamic type (Dynamic rows/cols, fixed maximum):
// the coefficients live inside the object, sizes are set once in
// make_state_space_params(), and nothing allocates afterwards. At configure
// time the four blocks are also packed into one matrix M = [C D; A B] of size
// (nu+n) x (n+ny), so a step is a single matrix-vector product z = M [x; y]
// (u = z.head(nu), x[k+1] = z.tail(n)), which is faster than four small
// products and needs no temporaries.
//
// The controller state is not saturated or anti-windup protected: an LQG
// controller is a linear filter, its state stays bounded for bounded y when it
// is stable, and its output is clipped together with the PID in parallel.hpp.
#pragma once

#include <Eigen/Core>
#include <string>

#include "rt/control/step_status.hpp"
#include "rt/core/error.hpp"
#include "rt/core/types.hpp"

namespace amb::control {

inline constexpr int kMaxStates = 24;
inline constexpr int kMaxIo = 8;

template <int MaxRows, int MaxCols>
using BoundedMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MaxRows, MaxCols>;
template <int MaxRows>
using BoundedVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, MaxRows, 1>;

struct StateSpaceParams {
  int n_states = 0, n_inputs = 0, n_outputs = 0;
  double ts_s = 0.0;
  BoundedMat<kMaxStates, kMaxStates> A;
  BoundedMat<kMaxStates, kMaxIo> B;
  BoundedMat<kMaxIo, kMaxStates> C;
  BoundedMat<kMaxIo, kMaxIo> D;
  /// [C D; A B], (n_outputs + n_states) x (n_states + n_inputs).
  BoundedMat<kMaxIo + kMaxStates, kMaxStates + kMaxIo> M;
};

struct StateSpaceState {
  BoundedVec<kMaxStates + kMaxIo> xy;       ///< [x[k]; y[k]] workspace, x part is the state
  BoundedVec<kMaxIo + kMaxStates> z;        ///< [u[k]; x[k+1]] workspace
  int n_states = 0;

  /// The controller state x[k].
  [[nodiscard]] auto x() noexcept { return xy.head(n_states); }
  [[nodiscard]] auto x() const noexcept { return xy.head(n_states); }
  void reset() noexcept { xy.setZero(); z.setZero(); }
};

/// Validates `sys` (sizes within the bounds, consistent, finite, ts_s > 0 and
/// equal to `expected_ts_s` within 1e-9 relative when that is > 0) and builds
/// the immutable parameters. Throws ConfigError naming the offending block.
inline StateSpaceParams make_state_space_params(const DiscreteStateSpace& sys, double expected_ts_s = 0.0) {
  const auto n = sys.A.rows(), ny = sys.B.cols(), nu = sys.C.rows();
  if (sys.A.cols() != n) throw ConfigError("/A", "A must be square");
  if (n > kMaxStates) throw ConfigError("/A", "at most " + std::to_string(kMaxStates) + " states");
  if (ny > kMaxIo || nu > kMaxIo) throw ConfigError("/B", "at most " + std::to_string(kMaxIo) + " inputs/outputs");
  if (sys.B.rows() != n) throw ConfigError("/B", "B must have as many rows as A");
  if (sys.C.cols() != n) throw ConfigError("/C", "C must have as many columns as A");
  if (sys.D.rows() != nu || sys.D.cols() != ny) throw ConfigError("/D", "D must be n_outputs x n_inputs");
  if (ny == 0 || nu == 0) throw ConfigError("/D", "need at least one input and one output");
  if (!sys.A.allFinite()) throw ConfigError("/A", "non-finite entry");
  if (!sys.B.allFinite()) throw ConfigError("/B", "non-finite entry");
  if (!sys.C.allFinite()) throw ConfigError("/C", "non-finite entry");
  if (!sys.D.allFinite()) throw ConfigError("/D", "non-finite entry");
  if (!(sys.ts_s > 0.0)) throw ConfigError("/ts_s", "sample time must be > 0");
  if (expected_ts_s > 0.0 && std::abs(sys.ts_s - expected_ts_s) > 1e-9 * expected_ts_s)
    throw ConfigError("/ts_s", "controller sample time differs from the loop period");
  StateSpaceParams p;
  p.n_states = static_cast<int>(n);
  p.n_inputs = static_cast<int>(ny);
  p.n_outputs = static_cast<int>(nu);
  p.ts_s = sys.ts_s;
  p.A = sys.A;
  p.B = sys.B;
  p.C = sys.C;
  p.D = sys.D;
  p.M.resize(nu + n, n + ny);
  p.M.topLeftCorner(nu, n) = sys.C;
  p.M.topRightCorner(nu, ny) = sys.D;
  p.M.bottomLeftCorner(n, n) = sys.A;
  p.M.bottomRightCorner(n, ny) = sys.B;
  return p;
}

/// A zero state sized for `p` (call at configure time).
inline StateSpaceState make_state_space_state(const StateSpaceParams& p) {
  StateSpaceState s;
  s.n_states = p.n_states;
  s.xy.setZero(p.n_states + p.n_inputs);
  s.z.setZero(p.n_outputs + p.n_states);
  return s;
}

/// One step: u = C x + D y, then x <- A x + B y. y and u must have the
/// configured sizes (kDimensionMismatch otherwise). A non-finite y gives
/// kNonFinite with u = 0 and the state untouched. Never allocates: y and u bind
/// to Eigen::Ref without copies for any contiguous double vector.
inline StepStatus state_space_step(const StateSpaceParams& p, StateSpaceState& s,
                                   const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> u) noexcept {
  if (y.size() != p.n_inputs || u.size() != p.n_outputs || s.n_states != p.n_states ||
      s.xy.size() != p.n_states + p.n_inputs) {
    return StepStatus::kDimensionMismatch;
  }
  if (!y.allFinite()) {
    u.setZero();
    return StepStatus::kNonFinite;
  }
  s.xy.tail(p.n_inputs) = y;
  s.z.noalias() = p.M * s.xy;
  u = s.z.head(p.n_outputs);
  s.xy.head(p.n_states) = s.z.tail(p.n_states);
  return StepStatus::kOk;
}

}  // namespace amb::control
