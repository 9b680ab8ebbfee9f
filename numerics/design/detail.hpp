// Internal helpers of amb_design (not a public API): argument checks that
// throw ConfigError naming the field, and small matrix utilities shared by
// several design modules.
#pragma once

#include <string>

#include "rt/core/error.hpp"
#include "rt/core/types.hpp"

namespace amb::design::detail {

inline void require_finite(const Mat& M, const std::string& field) {
  if (!M.allFinite()) throw ConfigError(field, "contains NaN or Inf");
}

inline void require_dims(const Mat& M, Eigen::Index rows, Eigen::Index cols,
                         const std::string& field) {
  if (M.rows() != rows || M.cols() != cols) {
    throw ConfigError(field, "expected " + std::to_string(rows) + "x" + std::to_string(cols) +
                                 ", got " + std::to_string(M.rows()) + "x" +
                                 std::to_string(M.cols()));
  }
  require_finite(M, field);
}

inline void require_square(const Mat& M, const std::string& field) {
  require_dims(M, M.rows(), M.rows(), field);
  if (M.rows() != M.cols()) throw ConfigError(field, "must be square");
}

/// Symmetric within a relative tolerance.
inline void require_symmetric(const Mat& M, const std::string& field, double rtol = 1e-10) {
  const double scale = std::max(M.norm(), 1e-300);
  if ((M - M.transpose()).norm() > rtol * scale) throw ConfigError(field, "must be symmetric");
}

/// Symmetric positive definite (Cholesky succeeds on the symmetric part).
inline void require_spd(const Mat& M, const std::string& field) {
  require_symmetric(M, field);
  Eigen::LLT<Mat> llt(0.5 * (M + M.transpose()));
  if (llt.info() != Eigen::Success || M.rows() == 0) {
    throw ConfigError(field, "must be symmetric positive definite");
  }
}

/// Symmetric square root factor F with M ~= F' F (negative eigenvalues clipped);
/// used only as a magnitude proxy for scaling.
inline Mat sqrt_factor(const Mat& M) {
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (M + M.transpose()));
  Vec ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return ev.asDiagonal() * es.eigenvectors().transpose();
}

/// (M + M')/2 as a new matrix (M = 0.5 * (M + M.transpose()) aliases in Eigen).
/// A, B, C, D of consistent dimensions and finite (fields "/A" .. "/D").
inline void require_state_space(const StateSpace& s) {
  require_square(s.A, "/A");
  const auto n = s.A.rows();
  if (s.B.rows() != n) throw ConfigError("/B", "must have as many rows as A");
  if (s.C.cols() != n) throw ConfigError("/C", "must have as many columns as A");
  require_dims(s.D, s.C.rows(), s.B.cols(), "/D");
  require_finite(s.B, "/B");
  require_finite(s.C, "/C");
}

inline Mat symmetrized(const Mat& M) {
  Mat t = M.transpose();
  t += M;
  t *= 0.5;
  return t;
}

/// Frobenius norm.
inline double fro(const Mat& M) { return M.norm(); }

/// Stable matrix exponent check helper: max real part of eigenvalues.
inline double spectral_abscissa(const Mat& A) {
  if (A.rows() == 0) return -1e300;
  Eigen::EigenSolver<Mat> es(A, false);
  return es.eigenvalues().real().maxCoeff();
}

inline double spectral_radius(const Mat& A) {
  if (A.rows() == 0) return 0.0;
  Eigen::EigenSolver<Mat> es(A, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

inline CVec eigenvalues(const Mat& A) {
  if (A.rows() == 0) return CVec(0);
  Eigen::EigenSolver<Mat> es(A, false);
  if (es.info() != Eigen::Success) throw NumericError("eigenvalue computation failed");
  return es.eigenvalues();
}

}  // namespace amb::design::detail
