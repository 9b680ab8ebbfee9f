// Core numeric types shared by every layer of the numerical core.
//
// The core is plain Eigen: dynamic-size matrices for design-time work (model
// assembly, control design), and bounded fixed-capacity types for the
// real-time path (see rt/control), which must never allocate.
//
// Units are SI throughout (m, s, N, A, kg, rad); names carry the unit where it
// is not obvious (`omega_rad_s`, `gap_m`).
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "rt/core/units.hpp"

namespace amb {

using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;
using CMat = Eigen::MatrixXcd;
using CVec = Eigen::VectorXcd;
using cdouble = std::complex<double>;

/// Continuous-time LTI system  x' = A x + B u,  y = C x + D u.
struct StateSpace {
  Mat A, B, C, D;
  std::vector<std::string> input_names;   ///< optional, size B.cols() when set
  std::vector<std::string> output_names;  ///< optional, size C.rows() when set

  [[nodiscard]] Eigen::Index n_states() const { return A.rows(); }
  [[nodiscard]] Eigen::Index n_inputs() const { return B.cols(); }
  [[nodiscard]] Eigen::Index n_outputs() const { return C.rows(); }
};

/// Discrete-time LTI system  x[k+1] = A x[k] + B u[k],  y[k] = C x[k] + D u[k],
/// sample time `ts_s`.
struct DiscreteStateSpace {
  Mat A, B, C, D;
  double ts_s = 0.0;
  std::vector<std::string> input_names;
  std::vector<std::string> output_names;

  [[nodiscard]] Eigen::Index n_states() const { return A.rows(); }
  [[nodiscard]] Eigen::Index n_inputs() const { return B.cols(); }
  [[nodiscard]] Eigen::Index n_outputs() const { return C.rows(); }
};

}  // namespace amb
