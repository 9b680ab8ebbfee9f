// Real modal form by a bi-orthonormal (right/left eigenvector) transformation.
//
// Why it is built this way: the paper weights the LQ cost mode by mode
// (Q_mod = blkdiag(q_1, q_2, ...)), so the design needs coordinates in which
// each mode is one decoupled block, ordered so that "q_1" means "the lowest
// mode". With right eigenvectors V and left eigenvectors W normalised so
// that W^H V = I, the transformation x = T xi with, for each complex pair
// lambda = sigma + j w (w > 0) and eigenvector v = vr + j vi, the columns
// [vr, vi], gives the real block [sigma w; -w sigma]; a real pole gives a
// 1x1 block. Blocks are ordered by |lambda| (the natural frequency), ties by
// the imaginary part.
//
// A 2x2 modal block is only defined up to a scaled rotation (a I + b J
// commutes with it), so a modal weight like [150 150; 150 150] means nothing
// until that freedom is fixed. The NORMALISATION CONVENTION used here is:
//   1. scale: each block is scaled so that ||B_i||_F = ||C_i||_F (its input
//      and output couplings are equal -- for a lightly damped stable mode
//      this makes the block's own controllability and observability
//      Gramians nearly equal, i.e. the mode is individually balanced and its
//      states are measured in the same "energy" units for every mode);
//   2. rotation: within each complex block, xi_1 is the coordinate the
//      sensors see most (the block's C_i has its dominant right singular
//      vector along e1, so for a single-sensor-shape mode C_i e2 ~ 0 and xi_1
//      is the sensed displacement-like coordinate, xi_2 its quadrature);
//      the sign makes the largest entry of C_i's first column positive;
//   3. when a block has C_i = 0 (unobservable) the rules use B_i' instead;
//      when both vanish the block is left as the eigenvectors give it.
// Real 1x1 blocks follow rule 1 and the sign rule.
//
// Repeated or nearly repeated eigenvalues (two bearing planes with almost
// equal modes) are handled: eigenvalues that agree to a relative 1e-8 are
// treated as one cluster whose invariant subspace basis is taken from the
// null space of (A - lambda I) (SVD), which is well defined when A is
// diagonalisable, rather than from the nearly collinear Schur-based
// eigenvectors. Defective (non-diagonalisable) A is reported as NumericError.
#pragma once

#include <vector>

#include "rt/core/types.hpp"

namespace amb::design {

/// Real modal form x = T xi, xi' = Am xi + Bm u, y = Cm xi + D u.
struct ModalResult {
  StateSpace sys;            ///< modal realization (Am block diagonal)
  Mat T, Tinv;               ///< x = T xi, xi = Tinv x
  CVec poles;                ///< one entry per block: sigma + j w (w >= 0), block order
  Vec omega_n_rad_s;         ///< |lambda| per block [rad/s]
  Vec zeta;                  ///< -sigma / |lambda| per block (1 for |lambda| = 0)
  std::vector<Eigen::Index> block_start;  ///< first state index of each block
  std::vector<Eigen::Index> block_size;   ///< 1 (real pole) or 2 (complex pair)
  double cond_T = 0;         ///< 2-norm condition number estimate of T
  [[nodiscard]] Eigen::Index n_blocks() const {
    return static_cast<Eigen::Index>(block_size.size());
  }
};

/// Modal form of a continuous system (any stability). A n x n real.
/// Throws ConfigError("/A"...) for bad dimensions, NumericError if the
/// eigen-decomposition fails or A is (numerically) defective.
ModalResult modal_form(const StateSpace& sys);

}  // namespace amb::design
