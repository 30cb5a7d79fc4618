// The lowest k normal modes of a large system by shift-invert Lanczos (Spectra's
// implicitly restarted Lanczos, SymEigsShiftSolver) over a CHOLMOD factorization.
//
// The operator is (K - sigma 1)^+ restricted to the complement of the D rigid
// translations, P (K - sigma 1)^-1 P with P the projector that removes them:
//  - sigma = 0 (default): K is singular, so the pinned factorization of PseudoInverse
//    supplies K^+ exactly (see PseudoInverse.hpp); no shift, no loss of accuracy;
//  - sigma < 0: K - sigma 1 is positive definite and factored whole; the translations,
//    its eigenvectors with the largest operator eigenvalue 1 / |sigma|, are projected out.
// Either way the translations are invisible to the iteration (operator eigenvalue 0, i.e.
// lambda = infinity), and the k largest operator eigenvalues 1 / (lambda_n - sigma) are the
// k lowest non-zero modes. Convergence is checked by Spectra (relative tolerance on the Ritz
// values) and by the true residuals |K v - lambda v|, which are reported.
#pragma once

#include "marginal/linear/SparseCholesky.hpp"
#include "marginal/modes/PseudoInverse.hpp"

namespace marginal {

struct LowestModesOptions {
    Index k = 20;            ///< number of modes
    Index ncv = 0;           ///< Krylov dimension (0: max(2 k + 1, k + 20))
    double sigma = 0.0;      ///< shift (<= 0)
    double tol = 1e-12;      ///< Spectra's relative tolerance on the Ritz values
    Index maxRestarts = 1000;
};

struct LowestModes {
    VecX eigenvalues;        ///< [k] ascending, omega^2
    MatX vectors;            ///< [n, k] unit norm
    Index restarts = 0, operations = 0;
    double maxResidual = 0.0;///< max |K v - lambda v|
    CholeskyStats cholesky;
    double factorSeconds = 0.0, seconds = 0.0;
};

/// Throws ConvergenceError if Spectra does not converge, marginal::Error if K is floppy.
/// `pinv`: an existing factorization to reuse for sigma = 0 (else one is made).
template <int D>
LowestModes lowestModes(const ModeProblem<D>& p, const LowestModesOptions& opt,
                        const PseudoInverse<D>* pinv = nullptr);

}  // namespace marginal
