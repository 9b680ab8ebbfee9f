// Thin, typed C++ wrappers around the SLICOT routines the design library uses.
//
// Why it is built this way: SLICOT is the reference implementation behind
// MATLAB's and python-control's robust routines, so we call it instead of
// re-deriving Riccati, Lyapunov, reduction and H-infinity algorithms. It is
// Fortran 77, which fixes the calling convention: symbols carry a trailing
// underscore, every argument is passed by pointer, matrices are column-major
// (Eigen's default, so an Eigen::MatrixXd's data() can be passed with its
// leading dimension), and gfortran appends one hidden `size_t` length per
// CHARACTER argument at the end of the argument list. Forgetting the hidden
// lengths "works" until gfortran >= 8 decides to read them, hence they are in
// every prototype below.
//
// Each routine is wrapped exactly once. The wrapper copies its inputs (SLICOT
// overwrites many of them), sizes the workspace from the routine's documented
// minimum (generously: a too-small LDWORK is an INFO < 0 error, a wrong array
// size a crash), checks INFO and throws amb::NumericError carrying the
// routine's documented meaning of that INFO value. No exception ever crosses
// the Fortran boundary: Fortran is called, returns, and only then do we throw.
//
// These wrappers do no scaling and compute no residuals; the typed functions
// in riccati.hpp, lyapunov.hpp and balance.hpp do that on top.
#pragma once

#include <cstddef>

#include "rt/core/types.hpp"

// SLICOT 5.0 (libslicot.so) Fortran entry points. INTEGER and LOGICAL are
// 4-byte (gfortran default), CHARACTER*1 arguments have hidden lengths.
extern "C" {
void sb02md_(const char* dico, const char* hinv, const char* uplo, const char* scal, const char* sort,
             const int* n, double* a, const int* lda, double* g, const int* ldg, double* q, const int* ldq,
             double* rcond, double* wr, double* wi, double* s, const int* lds, double* u, const int* ldu,
             int* iwork, double* dwork, const int* ldwork, int* bwork, int* info, std::size_t, std::size_t,
             std::size_t, std::size_t, std::size_t);
void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo,
             const char* jobl, const char* sort, const int* n, const int* m, const int* p,
             double* a, const int* lda, double* b, const int* ldb, double* q, const int* ldq,
             double* r, const int* ldr, double* l, const int* ldl, double* rcond, double* x,
             const int* ldx, double* alfar, double* alfai, double* beta, double* s,
             const int* lds, double* t, const int* ldt, double* u, const int* ldu,
             const double* tol, int* iwork, double* dwork, const int* ldwork, int* bwork,
             int* info, std::size_t, std::size_t, std::size_t, std::size_t, std::size_t,
             std::size_t);

void sb03md_(const char* dico, const char* job, const char* fact, const char* trana,
             const int* n, double* a, const int* lda, double* u, const int* ldu, double* c,
             const int* ldc, double* scale, double* sep, double* ferr, double* wr, double* wi,
             int* iwork, double* dwork, const int* ldwork, int* info, std::size_t, std::size_t,
             std::size_t, std::size_t);

void sb03od_(const char* dico, const char* fact, const char* trans, const int* n, const int* m,
             double* a, const int* lda, double* q, const int* ldq, double* b, const int* ldb,
             double* scale, double* wr, double* wi, double* dwork, const int* ldwork, int* info,
             std::size_t, std::size_t, std::size_t);

void ab09ad_(const char* dico, const char* job, const char* equil, const char* ordsel,
             const int* n, const int* m, const int* p, int* nr, double* a, const int* lda,
             double* b, const int* ldb, double* c, const int* ldc, double* hsv, const double* tol,
             int* iwork, double* dwork, const int* ldwork, int* iwarn, int* info, std::size_t,
             std::size_t, std::size_t, std::size_t);

void ab09bd_(const char* dico, const char* job, const char* equil, const char* ordsel,
             const int* n, const int* m, const int* p, int* nr, double* a, const int* lda,
             double* b, const int* ldb, double* c, const int* ldc, double* d, const int* ldd,
             double* hsv, const double* tol1, const double* tol2, int* iwork, double* dwork,
             const int* ldwork, int* iwarn, int* info, std::size_t, std::size_t, std::size_t,
             std::size_t);

void ab09md_(const char* dico, const char* job, const char* equil, const char* ordsel,
             const int* n, const int* m, const int* p, int* nr, const double* alpha, double* a,
             const int* lda, double* b, const int* ldb, double* c, const int* ldc, int* ns,
             double* hsv, const double* tol, int* iwork, double* dwork, const int* ldwork,
             int* iwarn, int* info, std::size_t, std::size_t, std::size_t, std::size_t);

void ab09nd_(const char* dico, const char* job, const char* equil, const char* ordsel,
             const int* n, const int* m, const int* p, int* nr, const double* alpha, double* a,
             const int* lda, double* b, const int* ldb, double* c, const int* ldc, double* d,
             const int* ldd, int* ns, double* hsv, const double* tol1, const double* tol2,
             int* iwork, double* dwork, const int* ldwork, int* iwarn, int* info, std::size_t,
             std::size_t, std::size_t, std::size_t);

void ab13dd_(const char* dico, const char* jobe, const char* equil, const char* jobd,
             const int* n, const int* m, const int* p, double* fpeak, double* a, const int* lda,
             double* e, const int* lde, double* b, const int* ldb, double* c, const int* ldc,
             double* d, const int* ldd, double* gpeak, const double* tol, int* iwork,
             double* dwork, const int* ldwork, amb::cdouble* cwork, const int* lcwork, int* info,
             std::size_t, std::size_t, std::size_t, std::size_t);

void tb01id_(const char* job, const int* n, const int* m, const int* p, double* maxred,
             double* a, const int* lda, double* b, const int* ldb, double* c, const int* ldc,
             double* scale, int* info, std::size_t);
}

namespace amb::design::slicot {

/// Continuous or discrete time, SLICOT's DICO argument.
enum class Time { kContinuous, kDiscrete };

/// SB02OD result: the stabilising Riccati solution and the closed-loop spectrum.
struct Sb02odResult {
  Mat X;                 ///< n x n symmetric stabilising solution
  CVec closed_loop_poles;  ///< n stable generalised eigenvalues (eig(A - B F))
  double rcond = 0.0;    ///< reciprocal condition estimate of the final linear solve
};

/// SB02OD, method of deflating subspaces (B and R given, Q and R not factored).
///   Continuous: Q + A'X + XA - (L + XB) R^-1 (L + XB)' = 0
///   Discrete:   X = A'XA - (L + A'XB)(R + B'XB)^-1 (L + A'XB)' + Q
/// A n x n, B n x m, Q n x n symmetric, R m x m symmetric, L n x m (empty = zero).
/// Throws NumericError with the INFO meaning (singular pencil, QZ failure,
/// reordering failure, stability lost to rounding, wrong solution dimension
/// -- usually "not stabilisable/detectable" --, singular U11).
Sb02odResult sb02od(Time time, const Mat& A, const Mat& B, const Mat& Q, const Mat& R,
                    const Mat& L = Mat());

/// SB02MD, the Schur method on the 2n x 2n Hamiltonian (continuous only):
///   Q + A'X + XA - X G X = 0,  G = B R^-1 B' (symmetric, formed by the caller).
/// The real Schur form by the multishift QR algorithm is much cheaper than
/// SB02OD's QZ on the 2n + m pencil, and as accurate when R is well
/// conditioned (riccati.cpp chooses). closed_loop_poles: the n stable
/// eigenvalues of the Hamiltonian (eig(A - G X)). Throws NumericError with the
/// INFO meaning.
Sb02odResult sb02md(const Mat& A, const Mat& G, const Mat& Q);

/// SB03MD with JOB = 'X', FACT = 'N': solves for symmetric X
///   Continuous: op(A)' X + X op(A) = scale * C
///   Discrete:   op(A)' X op(A) - X = scale * C
/// op(A) = A' when `transpose_a` (so A X + X A' = scale C), else A.
/// Returns X already divided by scale. Throws NumericError when the QR
/// algorithm fails (INFO in 1..n); INFO = n+1 (A and -A' have (nearly) common
/// eigenvalues, i.e. a (nearly) singular equation) also throws, because the
/// perturbed solution SLICOT returns is not a solution of the stated problem.
Mat sb03md(Time time, const Mat& A, const Mat& C, bool transpose_a);

/// SB03OD, FACT = 'N': Cholesky factor of a stable non-negative Lyapunov solution.
///   transpose = false:  A' X + X A = -B' B  (B is m x n), X = U' U, U upper triangular
///   transpose = true:   A X + X A' = -B B'  (B is n x m), X = U U', U upper triangular
/// (discrete: A' X A - X = -B' B, resp. A X A' - X = -B B').
/// Returns U (n x n) with the SLICOT scale already removed.
/// Throws NumericError if A is not stable/convergent (INFO = 2), if DGEES fails
/// (INFO = 6) or if the equation is nearly singular (INFO = 1, A only just
/// stable: the computed factor belongs to a perturbed A).
Mat sb03od(Time time, const Mat& A, const Mat& B, bool transpose);

/// AB09AD / AB09BD / AB09MD / AB09ND result: the reduced system and the
/// Hankel singular values of the original one (of its stable part for
/// AB09MD/ND), decreasing.
struct ReductionOutput {
  Mat A, B, C, D;
  Vec hsv;            ///< AB09AD/BD: n values; AB09MD/ND: stable_order values
  int order = 0;      ///< order actually obtained (may be < requested if the
                      ///< system is not minimal, see `order_limited`)
  bool order_limited = false;  ///< IWARN = 1: requested order > minimal order
  int unstable_order = 0;      ///< AB09MD/ND: poles with Re >= alpha, kept unreduced in the
                               ///< leading unstable_order x unstable_order block of A (upper
                               ///< real Schur form); the rest of A is the reduced stable part
  int stable_order = 0;        ///< AB09MD/ND: NS, states of the stable part before reduction
  bool order_raised = false;   ///< AB09MD/ND IWARN = 2: order < unstable_order, raised to it
};

/// AB09AD, square-root balance & truncate (JOB = 'B'), fixed order. A must be
/// stable (continuous) or convergent (discrete). D is passed through.
/// Throws NumericError: Schur reduction failed (1), A not stable (2), HSV
/// computation failed (3).
ReductionOutput ab09ad(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate);

/// AB09BD, square-root singular perturbation approximation (JOB = 'B'), fixed
/// order: matches the DC gain (continuous) of the original exactly.
/// Same failure modes as ab09ad.
ReductionOutput ab09bd(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate);

/// AB09ND, square-root singular perturbation approximation of the stable
/// part (JOB = 'B', fixed order, ALPHA = 0: Re lambda < -sqrt(eps) is
/// stable): G = G_s + G_u additively, G_s reduced by SPA (its DC gain kept, so
/// G(0) = Gr(0)), G_u kept exactly; Gr = G_sr + G_u. Bounds on the stable part:
///   hsv(r_s) <= ||G - Gr||_inf <= 2 sum_{i > r_s} hsv(i),  r_s = order - unstable_order.
/// Throws NumericError: ordered Schur form failed (1), stable/unstable blocks
/// not separable, eigenvalues too close (2), HSV computation failed (3).
ReductionOutput ab09nd(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate);

/// AB09MD, square-root balanced truncation of the stable part, the unstable
/// part kept (same decomposition and bounds as ab09nd; D passed through).
ReductionOutput ab09md(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                       int order, bool equilibrate);

/// AB13DD result: the L-infinity norm and where it is attained.
struct NormOutput {
  double norm = 0.0;            ///< peak of sigma_max(G) (inf if a pole is on the boundary)
  double peak_freq_rad = 0.0;   ///< rad/s (continuous) or rad/sample (discrete)
  bool peak_at_infinity = false;
};

/// AB13DD, JOBE = 'I' (standard system): L-infinity norm of
/// G(lambda) = C (lambda I - A)^-1 B + D, equal to the H-infinity norm when A
/// is stable. `tol` in [0, 1) is the relative accuracy of the bisection.
/// Throws NumericError: QR/QZ failed (2), SVD failed (3), no convergence (4).
NormOutput ab13dd(Time time, const Mat& A, const Mat& B, const Mat& C, const Mat& D,
                  double tol = 1e-10);

/// TB01ID, JOB = 'A': diagonal scaling d (n) such that diag(d)^-1 A diag(d),
/// diag(d)^-1 B and C diag(d) have rows and columns of comparable 1-norm.
/// Only the factors are returned; the caller applies them. Never fails for
/// valid dimensions.
Vec tb01id(const Mat& A, const Mat& B, const Mat& C);

}  // namespace amb::design::slicot
