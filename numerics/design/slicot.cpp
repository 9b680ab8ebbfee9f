// SLICOT wrappers: copy inputs, size workspaces from the documented minima,
// call, translate INFO. See slicot.hpp for the why.
#include "numerics/design/slicot.hpp"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "rt/core/error.hpp"

namespace amb::design::slicot {
namespace {

constexpr std::size_t k1 = 1;  // hidden CHARACTER*1 length

char dico_of(Time t) { return t == Time::kContinuous ? 'C' : 'D'; }

int as_int(Eigen::Index v) {
  if (v > std::numeric_limits<int>::max() / 64) throw NumericError("SLICOT: dimension too large");
  return static_cast<int>(v);
}

[[noreturn]] void fail(const std::string& routine, int info, const std::string& meaning) {
  throw NumericError(routine + " failed (INFO = " + std::to_string(info) + "): " + meaning);
}

void check_illegal(const std::string& routine, int info) {
  if (info < 0) {
    fail(routine, info,
         "argument " + std::to_string(-info) +
             " had an illegal value (a wrapper bug: dimensions or workspace)");
  }
}

}  // namespace

Sb02odResult sb02od(Time time, const Mat& A, const Mat& B, const Mat& Q, const Mat& R,
                    const Mat& L) {
  const int n = as_int(A.rows());
  const int m = as_int(B.cols());
  const int p = 0;
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m ||
      R.cols() != m || (L.size() != 0 && (L.rows() != n || L.cols() != m))) {
    throw NumericError("SB02OD: inconsistent dimensions");
  }
  Sb02odResult out;
  if (n == 0) return out;
  Mat a = A, b = B, q = Q, r = R;
  Mat l = L.size() != 0 ? L : Mat::Zero(n, std::max(m, 1));
  const char jobl = L.size() != 0 ? 'N' : 'Z';
  const int lda = n, ldb = n, ldq = n, ldr = std::max(1, m), ldl = n, ldx = n;
  const int lds = 2 * n + m, ldt = 2 * n + m, ldu = 2 * n;
  Mat x(n, n);
  Vec alfar(2 * n), alfai(2 * n), beta(2 * n);
  Mat s(lds, 2 * n + m), t(ldt, 2 * n), u(ldu, 2 * n);
  const double tol = 0.0;  // default EPS-based singularity test
  std::vector<int> iwork(static_cast<std::size_t>(std::max({1, m, 2 * n})));
  const int ldwork =
      std::max({7 * (2 * n + 1) + 16, 16 * n, 2 * n + m, 3 * m}) + 64 * (2 * n + m);
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<int> bwork(static_cast<std::size_t>(2 * n));
  double rcond = 0.0;
  int info = 0;
  const char dico = dico_of(time), jobb = 'B', fact = 'N', uplo = 'U', sort = 'S';
  sb02od_(&dico, &jobb, &fact, &uplo, &jobl, &sort, &n, &m, &p, a.data(), &lda, b.data(), &ldb,
          q.data(), &ldq, r.data(), &ldr, l.data(), &ldl, &rcond, x.data(), &ldx, alfar.data(),
          alfai.data(), beta.data(), s.data(), &lds, t.data(), &ldt, u.data(), &ldu, &tol,
          iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, k1, k1, k1, k1, k1, k1);
  check_illegal("SB02OD", info);
  switch (info) {
    case 0: break;
    case 1: fail("SB02OD", info, "the extended matrix pencil is singular (possibly rounding)");
    case 2: fail("SB02OD", info, "the QZ (or QR) algorithm failed");
    case 3: fail("SB02OD", info, "reordering of the generalized eigenvalues failed");
    case 4:
      fail("SB02OD", info,
           "after reordering, rounding changed complex eigenvalues so that the leading ones "
           "no longer satisfy the stability condition (possibly due to scaling)");
    case 5:
      fail("SB02OD", info,
           "the computed dimension of the solution does not equal N: eigenvalues on the "
           "stability boundary, (A,B) not stabilisable or (Q,A) not detectable");
    case 6: fail("SB02OD", info, "a singular matrix was met computing X (U11 singular)");
    default: fail("SB02OD", info, "unknown INFO");
  }
  out.X = 0.5 * (x + x.transpose());
  out.rcond = rcond;
  out.closed_loop_poles.resize(n);
  for (int i = 0; i < n; ++i) {
    out.closed_loop_poles(i) = cdouble(alfar(i), alfai(i)) / beta(i);
  }
  return out;
}

Sb02odResult sb02md(const Mat& A, const Mat& G, const Mat& Q) {
  const int n = as_int(A.rows());
  if (A.cols() != n || G.rows() != n || G.cols() != n || Q.rows() != n || Q.cols() != n)
    throw NumericError("SB02MD: inconsistent dimensions");
  Sb02odResult out;
  if (n == 0) return out;
  Mat a = A, g = G, q = Q, s(2 * n, 2 * n), u(2 * n, 2 * n);
  Vec wr(2 * n), wi(2 * n);
  const int lda = n, lds = 2 * n;
  const int ldwork = std::max(2, 6 * n) + 64 * 2 * n;
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<int> iwork(static_cast<std::size_t>(2 * n)), bwork(static_cast<std::size_t>(2 * n));
  double rcond = 0.0;
  int info = 0;
  const char dico = 'C', hinv = 'D', uplo = 'U', scal = 'G', sort = 'S';
  sb02md_(&dico, &hinv, &uplo, &scal, &sort, &n, a.data(), &lda, g.data(), &lda, q.data(), &lda, &rcond, wr.data(),
          wi.data(), s.data(), &lds, u.data(), &lds, iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, k1, k1,
          k1, k1, k1);
  check_illegal("SB02MD", info);
  switch (info) {
    case 0: break;
    case 1: fail("SB02MD", info, "the Hamiltonian is singular (discrete only)");
    case 2: fail("SB02MD", info, "the QR algorithm failed to compute the Schur form of the Hamiltonian");
    case 3: fail("SB02MD", info, "reordering the Schur form failed");
    case 4:
      fail("SB02MD", info,
           "the Hamiltonian has less than n stable eigenvalues: eigenvalues on the imaginary axis, (A, B) not "
           "stabilisable or (Q, A) not detectable");
    case 5: fail("SB02MD", info, "U11 is singular: the solution cannot be formed");
    default: fail("SB02MD", info, "unknown INFO");
  }
  out.X = 0.5 * (q + q.transpose());
  out.rcond = rcond;
  out.closed_loop_poles.resize(n);
  for (int i = 0; i < n; ++i) out.closed_loop_poles(i) = cdouble(wr(i), wi(i));
  return out;
}

Mat sb03md(Time time, const Mat& A, const Mat& C, bool transpose_a) {
  const int n = as_int(A.rows());
  if (A.cols() != n || C.rows() != n || C.cols() != n) {
    throw NumericError("SB03MD: inconsistent dimensions");
  }
  if (n == 0) return Mat(0, 0);
  Mat a = A, c = C, u(n, n);
  Vec wr(n), wi(n);
  const int ld = n;
  const int ldwork = std::max({n * n, 3 * n, 2 * n * n + 2 * n}) + 64 * n;
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<int> iwork(static_cast<std::size_t>(std::max(1, n * n)));
  double scale = 1.0, sep = 0.0, ferr = 0.0;
  int info = 0;
  const char dico = dico_of(time), job = 'X', fact = 'N', trana = transpose_a ? 'T' : 'N';
  sb03md_(&dico, &job, &fact, &trana, &n, a.data(), &ld, u.data(), &ld, c.data(), &ld, &scale,
          &sep, &ferr, wr.data(), wi.data(), iwork.data(), dwork.data(), &ldwork, &info, k1, k1,
          k1, k1);
  check_illegal("SB03MD", info);
  if (info >= 1 && info <= n) {
    fail("SB03MD", info, "the QR algorithm failed to compute all eigenvalues of A (DGEES)");
  }
  if (info == n + 1) {
    fail("SB03MD", info,
         time == Time::kContinuous
             ? "A and -A' have common or very close eigenvalues (singular Lyapunov equation)"
             : "A has almost reciprocal eigenvalues (singular Stein equation)");
  }
  if (info != 0) fail("SB03MD", info, "unknown INFO");
  if (!(scale > 0.0)) fail("SB03MD", info, "scale factor is zero (solution overflow)");
  Mat x = c / scale;
  return 0.5 * (x + x.transpose());
}

Mat sb03od(Time time, const Mat& A, const Mat& B, bool transpose) {
  const int n = as_int(A.rows());
  const int m = as_int(transpose ? B.cols() : B.rows());
  if (A.cols() != n || (transpose ? B.rows() : B.cols()) != n) {
    throw NumericError("SB03OD: inconsistent dimensions");
  }
  if (n == 0) return Mat(0, 0);
  if (m == 0) return Mat::Zero(n, n);
  const int mx = std::max(n, m);
  Mat a = A, q(n, n);
  // B array: (LDB, N) if TRANS = 'N' with LDB >= max(N, M); (LDB, max(M, N)) if 'T'.
  Mat b = Mat::Zero(mx, mx);
  if (transpose) {
    b.topLeftCorner(n, m) = B;
  } else {
    b.topLeftCorner(m, n) = B;
  }
  const int lda = n, ldq = n, ldb = mx;
  Vec wr(n), wi(n);
  const int ldwork = std::max(1, 4 * n + std::min(m, n)) + 64 * mx + n * mx;
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  double scale = 1.0;
  int info = 0;
  const char dico = dico_of(time), fact = 'N', trans = transpose ? 'T' : 'N';
  sb03od_(&dico, &fact, &trans, &n, &m, a.data(), &lda, q.data(), &ldq, b.data(), &ldb, &scale,
          wr.data(), wi.data(), dwork.data(), &ldwork, &info, k1, k1, k1);
  check_illegal("SB03OD", info);
  switch (info) {
    case 0: break;
    case 1:
      fail("SB03OD", info,
           "the Lyapunov equation is nearly singular: A is only just stable (convergent)");
    case 2:
      fail("SB03OD", info,
           time == Time::kContinuous ? "A is not stable (an eigenvalue has Re >= 0)"
                                    : "A is not convergent (an eigenvalue has |z| >= 1)");
    case 6: fail("SB03OD", info, "DGEES failed to converge");
    default: fail("SB03OD", info, "unexpected INFO");
  }
  if (!(scale > 0.0)) fail("SB03OD", info, "scale factor is zero (solution overflow)");
  Mat U = b.topLeftCorner(n, n).triangularView<Eigen::Upper>();
  return U / scale;
}

namespace {

// The common part of the AB09 reductions: dimensions checked, the matrices
// copied (and padded where SLICOT wants at least one row or column), the
// leading dimensions, and the workspace: the documented minimum
// N(2N + max(N,M,P) + 5) + N(N+1)/2, with headroom for blocking.
struct ReductionWork {
  int n = 0, m = 0, p = 0, lda = 1, ldb = 1, ldc = 1, ldd = 1, ldwork = 1;
  Mat a, b, c, d;
  Vec hsv;
  std::vector<double> dwork;
  std::vector<int> iwork;
};

ReductionWork reduction_work(const char* routine, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                             int order) {
  ReductionWork w;
  const int n = w.n = as_int(A.rows());
  const int m = w.m = as_int(B.cols());
  const int p = w.p = as_int(C.rows());
  if (A.cols() != n || B.rows() != n || C.cols() != n || D.rows() != p || D.cols() != m) {
    throw NumericError(std::string(routine) + ": inconsistent dimensions");
  }
  if (order < 0 || order > n) throw NumericError(std::string(routine) + ": order out of range");
  w.a = A;
  w.b = B.size() == 0 ? Mat(Mat::Zero(std::max(n, 1), 1)) : B;
  w.c = C.size() == 0 ? Mat(Mat::Zero(1, std::max(n, 1))) : C;
  w.d = D.size() == 0 ? Mat(Mat::Zero(std::max(p, 1), std::max(m, 1))) : D;
  w.lda = std::max(1, n);
  w.ldb = std::max(1, n);
  w.ldc = std::max(1, p);
  w.ldd = std::max(1, p);
  w.hsv = Vec::Zero(std::max(n, 1));
  w.ldwork = std::max(1, n * (2 * n + std::max({n, m, p}) + 5) + (n * (n + 1)) / 2) + 64 * n + 64;
  w.dwork.assign(static_cast<std::size_t>(w.ldwork), 0.0);
  w.iwork.assign(static_cast<std::size_t>(std::max(1, 2 * n)), 0);
  return w;
}

ReductionOutput reduce_impl(const char* routine, bool spa, Time time, const Mat& A, const Mat& B,
                            const Mat& C, const Mat& D, int order, bool equilibrate) {
  ReductionWork w = reduction_work(routine, A, B, C, D, order);
  const int n = w.n, m = w.m, p = w.p;
  int nr = order, iwarn = 0, info = 0;
  const double tol1 = 0.0, tol2 = 0.0;
  const char dico = dico_of(time), job = 'B', equil = equilibrate ? 'S' : 'N', ordsel = 'F';
  if (spa) {
    ab09bd_(&dico, &job, &equil, &ordsel, &n, &m, &p, &nr, w.a.data(), &w.lda, w.b.data(), &w.ldb,
            w.c.data(), &w.ldc, w.d.data(), &w.ldd, w.hsv.data(), &tol1, &tol2, w.iwork.data(), w.dwork.data(),
            &w.ldwork, &iwarn, &info, k1, k1, k1, k1);
  } else {
    ab09ad_(&dico, &job, &equil, &ordsel, &n, &m, &p, &nr, w.a.data(), &w.lda, w.b.data(), &w.ldb,
            w.c.data(), &w.ldc, w.hsv.data(), &tol1, w.iwork.data(), w.dwork.data(), &w.ldwork, &iwarn, &info,
            k1, k1, k1, k1);
  }
  check_illegal(routine, info);
  switch (info) {
    case 0: break;
    case 1: fail(routine, info, "the reduction of A to the real Schur form failed");
    case 2:
      fail(routine, info,
           time == Time::kContinuous ? "the state matrix A is not stable"
                                    : "the state matrix A is not convergent");
    case 3: fail(routine, info, "the computation of the Hankel singular values failed");
    default: fail(routine, info, "unknown INFO");
  }
  ReductionOutput out;
  out.order = nr;
  out.order_limited = iwarn == 1;
  out.A = w.a.topLeftCorner(nr, nr);
  out.B = w.b.topLeftCorner(nr, m);
  out.C = w.c.topLeftCorner(p, nr);
  out.D = spa ? Mat(w.d.topLeftCorner(p, m)) : D;
  out.hsv = w.hsv.head(n);
  return out;
}

// AB09ND (SPA) / AB09MD (truncation) on the ALPHA-stable part, ALPHA = 0.
ReductionOutput reduce_additive_impl(const char* routine, bool spa, Time time, const Mat& A,
                                     const Mat& B, const Mat& C, const Mat& D, int order,
                                     bool equilibrate) {
  ReductionWork w = reduction_work(routine, A, B, C, D, order);
  const int n = w.n, m = w.m, p = w.p;
  int nr = order, ns = 0, iwarn = 0, info = 0;
  const double alpha = 0.0, tol1 = 0.0, tol2 = 0.0;
  const char dico = dico_of(time), job = 'B', equil = equilibrate ? 'S' : 'N', ordsel = 'F';
  if (spa) {
    ab09nd_(&dico, &job, &equil, &ordsel, &n, &m, &p, &nr, &alpha, w.a.data(), &w.lda, w.b.data(),
            &w.ldb, w.c.data(), &w.ldc, w.d.data(), &w.ldd, &ns, w.hsv.data(), &tol1, &tol2, w.iwork.data(),
            w.dwork.data(), &w.ldwork, &iwarn, &info, k1, k1, k1, k1);
  } else {
    ab09md_(&dico, &job, &equil, &ordsel, &n, &m, &p, &nr, &alpha, w.a.data(), &w.lda, w.b.data(),
            &w.ldb, w.c.data(), &w.ldc, &ns, w.hsv.data(), &tol1, w.iwork.data(), w.dwork.data(), &w.ldwork,
            &iwarn, &info, k1, k1, k1, k1);
  }
  check_illegal(routine, info);
  switch (info) {
    case 0: break;
    case 1: fail(routine, info, "the computation of the ordered real Schur form of A failed");
    case 2:
      fail(routine, info,
           "the separation of the stable and unstable diagonal blocks failed (eigenvalues too "
           "close to each other across the stability boundary)");
    case 3: fail(routine, info, "the computation of the Hankel singular values failed");
    default: fail(routine, info, "unknown INFO");
  }
  ReductionOutput out;
  out.order = nr;
  out.order_limited = iwarn == 1;
  out.order_raised = iwarn == 2;
  out.stable_order = ns;
  out.unstable_order = n - ns;
  out.A = w.a.topLeftCorner(nr, nr);
  out.B = w.b.topLeftCorner(nr, m);
  out.C = w.c.topLeftCorner(p, nr);
  out.D = spa ? Mat(w.d.topLeftCorner(p, m)) : D;
  out.hsv = w.hsv.head(ns);
  return out;
}

}  // namespace

ReductionOutput ab09ad(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate) {
  return reduce_impl("AB09AD", false, time, A, B, C, D, order, equilibrate);
}

ReductionOutput ab09bd(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate) {
  return reduce_impl("AB09BD", true, time, A, B, C, D, order, equilibrate);
}

ReductionOutput ab09nd(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate) {
  return reduce_additive_impl("AB09ND", true, time, A, B, C, D, order, equilibrate);
}

ReductionOutput ab09md(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate) {
  return reduce_additive_impl("AB09MD", false, time, A, B, C, D, order, equilibrate);
}

NormOutput ab13dd(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                  double tol) {
  const int n = as_int(A.rows());
  const int m = as_int(B.cols());
  const int p = as_int(C.rows());
  if (A.cols() != n || B.rows() != n || C.cols() != n || D.rows() != p || D.cols() != m) {
    throw NumericError("AB13DD: inconsistent dimensions");
  }
  NormOutput out;
  if (m == 0 || p == 0) return out;
  Mat a = A.size() ? A : Mat::Zero(1, 1), b = B.size() ? B : Mat::Zero(1, m),
      c = C.size() ? C : Mat::Zero(p, 1), d = D, e = Mat::Zero(1, 1);
  const int lda = std::max(1, n), ldb = std::max(1, n), ldc = std::max(1, p), ldd = p, lde = 1;
  const int minpm = std::min(p, m), maxpm = std::max(p, m);
  const int ldwork = std::max(1, 15 * n * n + p * p + m * m + (6 * n + 3) * (p + m) + 4 * p * m +
                                     n * m + 22 * n + 7 * minpm) +
                     (2 * n + p + m) * (2 * n + p + m) + 2 * (8 * n * n + 16 * n) + 64 * (n + 1);
  const int lcwork = std::max(1, (n + m) * (n + p) + 2 * minpm + maxpm) + 64 * (n + 1);
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<cdouble> cwork(static_cast<std::size_t>(lcwork));
  std::vector<int> iwork(static_cast<std::size_t>(std::max(1, n)));
  double fpeak[2] = {0.0, 1.0};
  double gpeak[2] = {0.0, 1.0};
  int info = 0;
  // JOBD = 'Z' when D = 0 lets AB13DD use the structured Hamiltonian
  // eigensolver instead of the (slower) generalized pencil.
  const char dico = dico_of(time), jobe = 'I', equil = 'S', jobd = D.isZero(0.0) ? 'Z' : 'D';
  ab13dd_(&dico, &jobe, &equil, &jobd, &n, &m, &p, fpeak, a.data(), &lda, e.data(), &lde,
          b.data(), &ldb, c.data(), &ldc, d.data(), &ldd, gpeak, &tol, iwork.data(), dwork.data(),
          &ldwork, cwork.data(), &lcwork, &info, k1, k1, k1, k1);
  check_illegal("AB13DD", info);
  switch (info) {
    case 0: break;
    case 1: fail("AB13DD", info, "the matrix E is numerically singular");
    case 2: fail("AB13DD", info, "the (periodic) QR or QZ algorithm did not converge");
    case 3: fail("AB13DD", info, "the SVD algorithm did not converge");
    case 4: fail("AB13DD", info, "the tolerance is too small and the algorithm did not converge");
    default: fail("AB13DD", info, "unknown INFO");
  }
  out.norm = gpeak[1] == 0.0 ? std::numeric_limits<double>::infinity() : gpeak[0];
  out.peak_at_infinity = fpeak[1] == 0.0;
  out.peak_freq_rad = out.peak_at_infinity ? std::numeric_limits<double>::infinity() : fpeak[0];
  return out;
}

Vec tb01id(const Mat& A, const Mat& B, const Mat& C) {
  const int n = as_int(A.rows());
  const int m = as_int(B.cols());
  const int p = as_int(C.rows());
  if (A.cols() != n || B.rows() != n || C.cols() != n) {
    throw NumericError("TB01ID: inconsistent dimensions");
  }
  if (n == 0) return Vec(0);
  Mat a = A;
  Mat b = m > 0 ? B : Mat::Zero(n, 1);
  Mat c = p > 0 ? C : Mat::Zero(1, n);
  const int lda = n, ldb = n, ldc = std::max(1, p);
  double maxred = 0.0;  // SLICOT default (10)
  Vec scale(n);
  int info = 0;
  const char job = 'A';
  tb01id_(&job, &n, &m, &p, &maxred, a.data(), &lda, b.data(), &ldb, c.data(), &ldc,
          scale.data(), &info, k1);
  check_illegal("TB01ID", info);
  return scale;
}

}  // namespace amb::design::slicot
