// Frequency sweeps of the transfer function of a symmetric pencil (SPEC 6):
//     H(omega) = b^T (K + i omega B)^-1 b ,   K, B symmetric positive semidefinite,
// with K + s B positive definite for s > 0 (what rheology/DampedSystem produces after
// removing rattlers and the pinned node). For the complex shear modulus b = e_gamma and
// G*(omega) = 1 / (V H(omega)).
//
// Direct method: one complex sparse LU (UMFPACK) per frequency, symbolic analysis shared
// by the whole sweep (rheology/ComplexLU.hpp).
//
// Fast method: Galerkin projection onto a rational Krylov space built with a few real
// shifts sigma_k > 0 (Pade-Lanczos / moment matching for the symmetric pencil; each shift
// is one real CHOLMOD factorization of K + sigma_k B, rheology/CholeskyFamily.hpp):
//     V = orth{ (K + sigma_k B)^-1 b, ((K + sigma_k B)^-1 B)^m (K + sigma_k B)^-1 b, ... },
//     H_r(omega) = b_r^T (K_r + i omega B_r)^-1 b_r,  K_r = V^T K V, B_r = V^T B V, b_r = V^T b.
// Because the projection is symmetric (same space left and right) the error is
// quadratic in the residual r(omega) = b - (K + i omega B) V y(omega):
//     H - H_r = r^T (K + i omega B)^-1 r        (Galerkin orthogonality V^T r = 0),
// and simultaneous diagonalization of (K, B) with 1/|kappa + i omega beta| <=
// sqrt(2) / (kappa + omega beta) gives the bound used as the error estimate
//     |H - H_r| <= sqrt(2) r^H (K + sigma B)^-1 r   for any shift sigma <= omega,
// evaluated with the largest shift below each frequency (docs/theory-rheology.md). It
// needs no complex factorization: one real solve per frequency with a factor we already
// have. Shifts are added greedily: the gaps between consecutive shifts (in log omega)
// are ranked by the bound at their geometric midpoints, the worst gap is split by a new
// shift, and when every midpoint is below the tolerance the bound is evaluated at every
// requested frequency; any frequency still above the tolerance becomes a shift. The
// result is finally checked against direct complex solves at a few control frequencies.
#pragma once

#include <string>
#include <vector>

#include "marginal/rheology/ComplexLU.hpp"

namespace marginal {

struct TransferSweep {
    VecX omega;                  ///< [m] angular frequencies [1 / tau1]
    VecXcd H;                    ///< [m] b^T (K + i omega B)^-1 b
    VecX estimate;               ///< [m] estimated relative error of H (0 for direct)
    std::string method;          ///< "fast" or "direct"
    std::vector<double> shifts;  ///< real shifts used (fast)
    Index basis = 0;             ///< dimension of the Krylov space (fast)
    Index factorizations = 0;    ///< real (fast) or complex (direct) factorizations
    // control check of the fast method against direct complex solves
    std::vector<double> controlOmega;
    std::vector<double> controlError;  ///< |H_fast - H_direct| / |H_direct|
    double maxEstimate = 0.0, maxControlError = 0.0;
    bool converged = true;       ///< fast: estimate <= tolerance at every frequency
    bool indefinite = false;     ///< fast: K + sigma B not positive definite (no result)
    double seconds = 0.0;
    double factorSeconds = 0.0, solveSeconds = 0.0;
    double nnzFactor = 0.0;      ///< nonzeros of one factor (L for Cholesky, L + U for LU)
    std::string ordering;
};

struct RationalKrylovOptions {
    double tol = 1e-8;     ///< requested relative accuracy of H at every frequency
    int moments = 2;       ///< Krylov vectors per new shift (moments matched: twice that)
    double splitRatio = 10.0;  ///< gaps wider than this get a new shift, narrower ones longer chains
    int maxShifts = 60;    ///< give up (error) beyond this many shifts
    int controls = 3;      ///< direct complex solves to check the result (0: none)
};

/// Full symmetric pattern of an upper triangle with, for each full entry, the index of
/// its value in the upper triangle's value array (so values move without re-assembly).
struct FullPattern {
    SparseMat full;
    std::vector<int> fromUpper;
    static FullPattern of(const SparseMat& upper);
    VecX gather(const SparseMat& upper) const;  ///< full values from upper values
};

/// Direct method. With `solutions`, also returns x(omega) = A^-1 b as columns.
TransferSweep directTransfer(const SparseMat& K, const SparseMat& B, const VecX& b, const VecX& omega,
                             MatXcd* solutions = nullptr);

/// Fast method (see the file comment). If K + sigma B is not positive definite at the
/// lowest frequency the sweep returns with indefinite = true and no values.
TransferSweep rationalKrylovTransfer(const SparseMat& K, const SparseMat& B, const VecX& b, const VecX& omega,
                                     const RationalKrylovOptions& options = {});

/// omega_k, k = 0..count-1, log-spaced from lo to hi (count = 1: lo).
VecX logSpaced(double lo, double hi, Index count);

}  // namespace marginal
