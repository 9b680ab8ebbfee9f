// Real modal form; see modal.hpp for the conventions.
#include "numerics/design/modal.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "numerics/design/detail.hpp"
#include "numerics/design/slicot.hpp"

namespace amb::design {
namespace {

constexpr double kClusterRtol = 1e-8;

struct Mode {
  cdouble lambda;        // Im >= 0
  CVec v;                // right eigenvector (complex or real-valued)
};

/// Unit vector (2) along the dominant eigenvector of the 2x2 symmetric M.
Eigen::Vector2d dominant_direction(const Eigen::Matrix2d& M) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(M);
  return es.eigenvectors().col(1);  // eigenvalues ascending
}

/// The modal form of a system without states: itself, T = T^-1 = [].
ModalResult trivial_modal_form(const StateSpace& sys) {
  ModalResult out;
  out.sys = sys;
  out.T = out.Tinv = Mat(0, 0);
  return out;
}

void check_dimensions(const StateSpace& sys) {
  detail::require_square(sys.A, "/A");
  const auto n = sys.A.rows();
  if (sys.B.rows() != n) throw ConfigError("/B", "must have as many rows as A");
  if (sys.C.cols() != n) throw ConfigError("/C", "must have as many columns as A");
  detail::require_dims(sys.D, sys.C.rows(), sys.B.cols(), "/D");
}

/// The system in TB01ID's diagonal scaling, x = Ds xs.
struct ScaledSystem {
  Vec ds, dsi;  ///< Ds and its inverse (diagonals)
  Mat A, B, C;
};

// Diagonal pre-scaling (TB01ID on [A B; C 0]): companion-form FEM models
// ([q; q'] with w^2 next to 1) have eigenvectors [phi; lambda phi] whose
// entries differ by |lambda|; the scaling equalises them, which is what
// keeps the eigenvectors (and so T) accurate.
ScaledSystem diagonally_scaled(const StateSpace& sys) {
  ScaledSystem s;
  s.ds = slicot::tb01id(sys.A, sys.B, sys.C);
  s.dsi = s.ds.cwiseInverse();
  s.A = s.dsi.asDiagonal() * sys.A * s.ds.asDiagonal();
  s.B = s.dsi.asDiagonal() * sys.B;
  s.C = sys.C * s.ds.asDiagonal();
  return s;
}

/// Candidates: real eigenvalues and the Im > 0 member of each pair, ordered
/// by |lambda|, ties by the imaginary part.
std::vector<Eigen::Index> sorted_candidates(const CVec& lam) {
  std::vector<Eigen::Index> cand;
  for (Eigen::Index i = 0; i < lam.size(); ++i) {
    if (lam(i).imag() >= 0) cand.push_back(i);
  }
  std::stable_sort(cand.begin(), cand.end(), [&](Eigen::Index a, Eigen::Index b) {
    const double ma = std::abs(lam(a)), mb = std::abs(lam(b));
    if (ma != mb) return ma < mb;
    return lam(a).imag() < lam(b).imag();
  });
  return cand;
}

/// The modes of a cluster of k > 1 (nearly) equal eigenvalues cand[i, i + k):
/// an invariant-subspace basis from the null space of A - lambda I.
void add_cluster_modes(const Mat& A, const CVec& lam, const std::vector<Eigen::Index>& cand, std::size_t i,
                       Eigen::Index k, bool real, std::vector<Mode>& modes) {
  const auto n = A.rows();
  cdouble lmean = 0;
  for (std::size_t q = i; q < i + static_cast<std::size_t>(k); ++q) lmean += lam(cand[q]);
  lmean /= static_cast<double>(k);
  if (real) lmean = lmean.real();
  CMat M = A.cast<cdouble>();
  M.diagonal().array() -= lmean;
  Eigen::JacobiSVD<CMat> svd(M, Eigen::ComputeFullV);
  const Vec sv = svd.singularValues();
  const double smax = std::max(sv(0), 1e-300);
  if (sv(n - k) > 1e-6 * smax) {
    throw NumericError("modal_form: repeated eigenvalue without a full eigenvector set "
                       "(A is defective)");
  }
  for (Eigen::Index q = 0; q < k; ++q) {
    CVec v = svd.matrixV().col(n - k + q);
    if (real) {
      // real eigenvalue: the null space is spanned by real vectors; take
      // the real part of a unit-phase-rotated vector
      Eigen::Index imax = 0;
      v.cwiseAbs().maxCoeff(&imax);
      v *= std::conj(v(imax)) / std::abs(v(imax));
      v = v.real().cast<cdouble>();
    }
    modes.push_back(Mode{lam(cand[i + static_cast<std::size_t>(q)]), v});
  }
}

/// Groups (nearly) equal eigenvalues into clusters; one mode per vector of
/// each cluster's basis, in candidate order.
std::vector<Mode> clustered_modes(const Mat& A, const CVec& lam, const CMat& V, const std::vector<Eigen::Index>& cand,
                                  double anorm) {
  std::vector<Mode> modes;
  for (std::size_t i = 0; i < cand.size();) {
    std::size_t j = i + 1;
    const cdouble li = lam(cand[i]);
    const bool li_real = li.imag() == 0.0;
    while (j < cand.size()) {
      const cdouble lj = lam(cand[j]);
      const bool lj_real = lj.imag() == 0.0;
      const double tol = kClusterRtol * std::max(std::abs(li), 1e-14 * anorm);
      if (li_real == lj_real && std::abs(lj - li) <= tol) {
        ++j;
      } else {
        break;
      }
    }
    const auto k = static_cast<Eigen::Index>(j - i);
    if (k == 1) {
      Mode md{li, V.col(cand[i])};
      if (li_real) md.v = md.v.real().cast<cdouble>();
      modes.push_back(std::move(md));
    } else {
      add_cluster_modes(A, lam, cand, i, k, li_real, modes);
    }
    i = j;
  }
  return modes;
}

/// T: the columns [vr, vi] of each complex mode, v of each real one; records
/// the blocks in out.block_start / out.block_size.
Mat eigenvector_matrix(const std::vector<Mode>& modes, Eigen::Index n, ModalResult& out) {
  Mat T(n, n);
  Eigen::Index col = 0;
  for (const auto& md : modes) {
    out.block_start.push_back(col);
    if (md.lambda.imag() > 0) {
      if (col + 2 > n) throw NumericError("modal_form: inconsistent eigenvalue pairing");
      T.col(col) = md.v.real();
      T.col(col + 1) = md.v.imag();
      out.block_size.push_back(2);
      col += 2;
    } else {
      if (col + 1 > n) throw NumericError("modal_form: inconsistent eigenvalue pairing");
      T.col(col) = md.v.real();
      out.block_size.push_back(1);
      col += 1;
    }
  }
  if (col != n) throw NumericError("modal_form: eigenvalue pairing does not cover the state");
  return T;
}

/// T^-1, refusing a (nearly) singular eigenvector matrix.
Mat inverse_of_eigenvectors(const Mat& T) {
  // Column scaling to unit norm before inversion (conditioning).
  for (Eigen::Index c = 0; c < T.cols(); ++c) {
    const double nc = T.col(c).norm();
    if (nc == 0) throw NumericError("modal_form: zero eigenvector");
  }
  Eigen::PartialPivLU<Mat> lu(T);
  const double rc = lu.rcond();
  if (!(rc > 1e-13)) {
    throw NumericError("modal_form: eigenvector matrix is singular (A defective or nearly so)");
  }
  return lu.inverse();
}

/// The normalisation of one block (modal.hpp, rules 1-3): the scaled
/// rotation S with which the block's columns of T are multiplied.
Mat block_normalisation(const Mat& Bi, const Mat& Ci) {
  const auto sz = Bi.rows();
  const double nbB = Bi.norm(), nbC = Ci.norm();
  double s = 1.0;
  if (nbB > 0 && nbC > 0) s = std::sqrt(nbB / nbC);
  Mat S = Mat::Identity(sz, sz) * s;
  if (sz == 2) {
    Eigen::Vector2d dir;
    bool have = true;
    if (nbC > 0) {
      dir = dominant_direction(Ci.transpose() * Ci);
    } else if (nbB > 0) {
      dir = dominant_direction(Bi * Bi.transpose());
    } else {
      have = false;
    }
    if (have) {
      Eigen::Matrix2d R;
      R << dir(0), -dir(1), dir(1), dir(0);  // rotation, R e1 = dir
      S = s * R;
    }
  }
  // sign rule: largest entry of the first column of C_i S (or first row of S^-1 B_i) > 0
  const Mat CiS = Ci * S;
  double pick = 0;
  if (nbC > 0) {
    Eigen::Index r = 0;
    CiS.col(0).cwiseAbs().maxCoeff(&r);
    pick = CiS(r, 0);
  } else if (nbB > 0) {
    const Mat SB = S.inverse() * Bi;
    Eigen::Index c = 0;
    SB.row(0).cwiseAbs().maxCoeff(&c);
    pick = SB(0, c);
  }
  if (pick < 0) S = -S;
  return S;
}

/// Normalises each block of T (and so of T^-1) by its block_normalisation.
void normalise_blocks(const ScaledSystem& sc, const ModalResult& out, Mat& T, Mat& Tinv) {
  const Mat B0 = Tinv * sc.B;
  const Mat C0 = sc.C * T;
  for (Eigen::Index b = 0; b < out.n_blocks(); ++b) {
    const auto s0 = out.block_start[static_cast<std::size_t>(b)];
    const auto sz = out.block_size[static_cast<std::size_t>(b)];
    const Mat S = block_normalisation(B0.middleRows(s0, sz), C0.middleCols(s0, sz));
    T.middleCols(s0, sz) = T.middleCols(s0, sz) * S;
    Tinv.middleRows(s0, sz) = S.inverse() * Tinv.middleRows(s0, sz);
  }
}

/// The exactly block-diagonal modal A of Tinv A T (off-block entries are
/// rounding, checked by the caller) and each block's pole, natural frequency
/// and damping ratio.
Mat block_diagonal_form(const Mat& Am_full, ModalResult& out) {
  const auto n = Am_full.rows(), nb = out.n_blocks();
  Mat Am = Mat::Zero(n, n);
  out.poles.resize(nb);
  out.omega_n_rad_s.resize(nb);
  out.zeta.resize(nb);
  for (Eigen::Index b = 0; b < nb; ++b) {
    const auto s0 = out.block_start[static_cast<std::size_t>(b)];
    const auto sz = out.block_size[static_cast<std::size_t>(b)];
    cdouble p;
    if (sz == 2) {
      const auto blk = Am_full.block(s0, s0, 2, 2);
      const double sigma = 0.5 * (blk(0, 0) + blk(1, 1));
      const double w = 0.5 * (blk(0, 1) - blk(1, 0));
      Am(s0, s0) = sigma;
      Am(s0 + 1, s0 + 1) = sigma;
      Am(s0, s0 + 1) = w;
      Am(s0 + 1, s0) = -w;
      p = cdouble(sigma, std::abs(w));
    } else {
      Am(s0, s0) = Am_full(s0, s0);
      p = cdouble(Am_full(s0, s0), 0.0);
    }
    out.poles(b) = p;
    out.omega_n_rad_s(b) = std::abs(p);
    out.zeta(b) = std::abs(p) > 0 ? -p.real() / std::abs(p) : 1.0;
  }
  return Am;
}

}  // namespace

ModalResult modal_form(const StateSpace& sys) {
  check_dimensions(sys);
  const auto n = sys.A.rows();
  if (n == 0) return trivial_modal_form(sys);
  ModalResult out;
  const ScaledSystem sc = diagonally_scaled(sys);
  Eigen::EigenSolver<Mat> es(sc.A, true);
  if (es.info() != Eigen::Success) throw NumericError("modal_form: eigen-decomposition failed");
  const CVec lam = es.eigenvalues();
  const CMat V = es.eigenvectors();
  const double anorm = sc.A.norm();
  const std::vector<Mode> modes = clustered_modes(sc.A, lam, V, sorted_candidates(lam), anorm);

  Mat T = eigenvector_matrix(modes, n, out);
  Mat Tinv = inverse_of_eigenvectors(T);
  normalise_blocks(sc, out, T, Tinv);

  // Modal matrices. Off-block entries of Tinv A T are rounding (checked) and
  // are set to zero so that the realization is exactly block diagonal.
  const Mat Am_full = Tinv * sc.A * T;
  const Mat Am = block_diagonal_form(Am_full, out);
  const double off = (Am_full - Am).norm();
  if (off > 1e-6 * std::max(anorm, 1e-300)) {
    throw NumericError("modal_form: transformed A is not block diagonal (relative off-block " +
                       std::to_string(off / anorm) + "): A is defective or nearly so");
  }
  out.sys.A = Am;
  out.sys.B = Tinv * sc.B;
  out.sys.C = sc.C * T;
  out.sys.D = sys.D;
  out.sys.input_names = sys.input_names;
  out.sys.output_names = sys.output_names;
  out.T = sc.ds.asDiagonal() * T;          // x = Ds xs = Ds T xi
  out.Tinv = Tinv * sc.dsi.asDiagonal();
  out.cond_T = 1.0 / Eigen::PartialPivLU<Mat>(out.T).rcond();
  return out;
}

}  // namespace amb::design
