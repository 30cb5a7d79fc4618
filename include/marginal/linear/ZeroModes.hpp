// Counting the zero modes (and negative modes) of a symmetric sparse matrix, e.g. a
// K_pp that failed its Cholesky factorization (SPEC 4: a floppy system is reported with
// the number of zero modes found).
//
// An eigenvalue lambda counts as zero when |lambda| <= tol * lambda_max and as negative
// when lambda < -tol * lambda_max. Two routes:
//  - dense (n <= denseLimit): all eigenvalues (LAPACK-free Eigen SelfAdjointEigenSolver),
//    exact to rounding;
//  - large n: shift-invert Lanczos (Spectra SymEigsShiftSolver) for the eigenvalues
//    nearest sigma = -shift * scale, with (K - sigma I) factored by CHOLMOD (LL^T when it
//    is positive definite, else LDL^T); scale is the Gershgorin bound on lambda_max.
//    Negative eigenvalues below sigma are counted exactly by the inertia of the LDL^T
//    factor (Sylvester's law), those between sigma and zero by the Lanczos step.
//    The number of requested eigenvalues grows (16, 64, 256, 1024) until one of them is
//    clearly non-zero, so every zero mode is found unless there are more than the cap
//    (then `complete` is false and the count is a lower bound).
#pragma once

#include <string>

#include "marginal/linear/HessianAssembly.hpp"

namespace marginal {

struct ZeroModeOptions {
    double tol = 1e-10;       ///< |lambda| <= tol * lambda_max counts as zero
    Index denseLimit = 1000;  ///< dense eigenvalues up to this size (Eigen, O(n^3))
    Index maxModes = 1024;    ///< Lanczos: most eigenvalues requested
    double shift = 1e-8;      ///< Lanczos: sigma = -shift * scale
};

struct ZeroModeCount {
    Index zero = 0;          ///< eigenvalues with |lambda| <= tol * lambda_max
    Index negative = 0;      ///< eigenvalues below -tol * lambda_max
    bool complete = true;    ///< false: more modes than requested (counts are lower bounds)
    double scale = 0.0;      ///< lambda_max (dense) or its Gershgorin bound (Lanczos)
    VecX lowest;             ///< the eigenvalues found nearest zero, ascending
    std::string method;      ///< "dense eigenvalues" or "shift-invert Lanczos (Spectra), nev = ..."
};

/// Zero and negative modes of the symmetric matrix whose upper triangle is given.
ZeroModeCount countZeroModes(const SparseMat& upper, const ZeroModeOptions& opt = {});

}  // namespace marginal
