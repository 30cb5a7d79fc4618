// K^+ b for the unpinned Hessian of a mode problem, from one sparse Cholesky factor.
//
// K (unpinned, rattlers removed) is singular: its null space is the D rigid translations.
// For b orthogonal to them (zero net force), the pinned system is exact: with node 0's
// DOFs removed, solve K' y' = b' and set y = (0, y'). Every row of K y = b except node 0's
// holds by construction, and node 0's rows hold too, because the rows of K sum to zero
// block-wise (translation invariance) and so do the entries of b. Projecting the
// translations out of y then gives the minimum-norm solution K^+ b. This is how the modes
// code inverts K (shift-invert Lanczos at sigma = 0, non-affine fields) without pinning
// the spectrum itself.
#pragma once

#include "marginal/linear/SparseCholesky.hpp"
#include "marginal/modes/ModeProblem.hpp"

namespace marginal {

template <int D>
class PseudoInverse {
public:
    /// Factor the pinned Hessian (first active node removed).
    explicit PseudoInverse(const ModeProblem<D>& p, double rcondFloppy = 1e-12);

    /// False if K without the translations is singular or indefinite (floppy/unstable).
    bool ok() const { return m_ok; }
    double rcond() const { return m_chol.rcond(); }
    const CholeskyStats& stats() const { return m_chol.stats(); }

    /// K^+ b (b projected onto the complement of the translations first).
    VecX solve(const VecX& b) const;
    MatX solve(const MatX& B) const;

private:
    Index m_n = 0;
    SparseCholesky m_chol;
    bool m_ok = false;
};

}  // namespace marginal
