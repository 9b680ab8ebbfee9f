// Real modal form; see modal.hpp for the conventions.
#include "rt/design/modal.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "rt/design/detail.hpp"
#include "rt/design/slicot.hpp"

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

}  // namespace

ModalResult modal_form(const StateSpace& sys) {
  detail::require_square(sys.A, "/A");
  const auto n = sys.A.rows();
  if (sys.B.rows() != n) throw ConfigError("/B", "must have as many rows as A");
  if (sys.C.cols() != n) throw ConfigError("/C", "must have as many columns as A");
  detail::require_dims(sys.D, sys.C.rows(), sys.B.cols(), "/D");
  ModalResult out;
  if (n == 0) {
    out.sys = sys;
    out.T = out.Tinv = Mat(0, 0);
    return out;
  }
  // Diagonal pre-scaling (TB01ID on [A B; C 0]): companion-form FEM models
  // ([q; q'] with w^2 next to 1) have eigenvectors [phi; lambda phi] whose
  // entries differ by |lambda|; the scaling equalises them, which is what
  // keeps the eigenvectors (and so T) accurate. x = Ds xs.
  const Vec ds = slicot::tb01id(sys.A, sys.B, sys.C);
  const Vec dsi = ds.cwiseInverse();
  const Mat A = dsi.asDiagonal() * sys.A * ds.asDiagonal();
  const Mat Bsc = dsi.asDiagonal() * sys.B;
  const Mat Csc = sys.C * ds.asDiagonal();
  Eigen::EigenSolver<Mat> es(A, true);
  if (es.info() != Eigen::Success) throw NumericError("modal_form: eigen-decomposition failed");
  const CVec lam = es.eigenvalues();
  const CMat V = es.eigenvectors();

  // Candidates: real eigenvalues and the Im > 0 member of each pair.
  std::vector<Eigen::Index> cand;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (lam(i).imag() >= 0) cand.push_back(i);
  }
  std::stable_sort(cand.begin(), cand.end(), [&](Eigen::Index a, Eigen::Index b) {
    const double ma = std::abs(lam(a)), mb = std::abs(lam(b));
    if (ma != mb) return ma < mb;
    return lam(a).imag() < lam(b).imag();
  });

  // Group (nearly) equal eigenvalues into clusters.
  std::vector<Mode> modes;
  const double anorm = A.norm();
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
      // Invariant subspace of the cluster from the null space of A - lambda I.
      cdouble lmean = 0;
      for (std::size_t q = i; q < j; ++q) lmean += lam(cand[q]);
      lmean /= static_cast<double>(k);
      if (li_real) lmean = lmean.real();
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
        if (li_real) {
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
    i = j;
  }

  // Assemble T.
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
  // Column scaling to unit norm before inversion (conditioning).
  for (Eigen::Index c = 0; c < n; ++c) {
    const double nc = T.col(c).norm();
    if (nc == 0) throw NumericError("modal_form: zero eigenvector");
  }
  Eigen::PartialPivLU<Mat> lu(T);
  const double rc = lu.rcond();
  if (!(rc > 1e-13)) {
    throw NumericError("modal_form: eigenvector matrix is singular (A defective or nearly so)");
  }
  Mat Tinv = lu.inverse();

  // Normalisation of each block (see modal.hpp).
  const Mat B0 = Tinv * Bsc;
  const Mat C0 = Csc * T;
  const auto nb = static_cast<Eigen::Index>(out.block_size.size());
  for (Eigen::Index b = 0; b < nb; ++b) {
    const auto s0 = out.block_start[static_cast<std::size_t>(b)];
    const auto sz = out.block_size[static_cast<std::size_t>(b)];
    const Mat Bi = B0.middleRows(s0, sz);
    const Mat Ci = C0.middleCols(s0, sz);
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
    T.middleCols(s0, sz) = T.middleCols(s0, sz) * S;
    Tinv.middleRows(s0, sz) = S.inverse() * Tinv.middleRows(s0, sz);
  }

  // Modal matrices. Off-block entries of Tinv A T are rounding (checked) and
  // are set to zero so that the realization is exactly block diagonal.
  const Mat Am_full = Tinv * A * T;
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
  const double off = (Am_full - Am).norm();
  if (off > 1e-6 * std::max(anorm, 1e-300)) {
    throw NumericError("modal_form: transformed A is not block diagonal (relative off-block " +
                       std::to_string(off / anorm) + "): A is defective or nearly so");
  }
  out.sys.A = Am;
  out.sys.B = Tinv * Bsc;
  out.sys.C = Csc * T;
  out.sys.D = sys.D;
  out.sys.input_names = sys.input_names;
  out.sys.output_names = sys.output_names;
  out.T = ds.asDiagonal() * T;          // x = Ds xs = Ds T xi
  out.Tinv = Tinv * dsi.asDiagonal();
  out.cond_T = 1.0 / Eigen::PartialPivLU<Mat>(out.T).rcond();
  return out;
}

}  // namespace amb::design
