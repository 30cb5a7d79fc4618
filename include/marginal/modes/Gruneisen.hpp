// Grueneisen parameters Gamma_n = -(1/omega_n) d omega_n / d eps for a volumetric strain
// F = (1 + eps) 1 (SPEC 5; thesis 5.2), from the exact first-order change of the Hessian.
//
// First-order perturbation theory for a non-degenerate mode: d lambda_n / d eps =
// v_n^T (dK/d eps) v_n, so Gamma_n = -v_n^T (dK/d eps) v_n / (2 omega_n^2).
// K is the Hessian in Cartesian positions (the one whose eigenvalues are omega^2 for unit
// masses). Under the strain every contact vector moves by
//     dr_c / d eps = r_c + (u_j - u_i),      u = -K^+ K_p,eps,
// the affine part plus the non-affine relaxation that keeps the particles in equilibrium
// ("relaxed", the physical Grueneisen parameter, as measured after re-minimizing), or the
// affine part alone ("affine"). dK/d eps = sum_c A_c^T H'_c[dr_c] A_c, with H'_c the
// derivative of the pair Hessian along dr_c: for U = (k/2)(d - l0)^2, d = |r|, n = r/d,
// P = 1 - n n^T, s = P dr (derived in docs/theory-modes.md),
//     H'[dr] = (k l0 / d^2) [ s n^T + n s^T + (n . dr) P ].
// Without pre-stress the contacts are unstressed springs at their current length (the
// PD network of the packing), l0 = d: at eps = 0 their Hessian is k n n^T, and under the
// strain they acquire the tension that the formula accounts for. Pair terms only
// (three-body bending terms are refused).
//
// The finite-strain check applies eps = +-h to the same set of springs, re-minimizes with
// Newton steps (relaxed case), diagonalizes, follows each mode by maximal overlap
// |v_n(0) . v_m(+-h)|, and differentiates omega_n centrally.
#pragma once

#include "marginal/modes/PseudoInverse.hpp"

namespace marginal {

/// H'[dr] of one harmonic pair term (see the file comment).
template <int D>
Mat<D> pairHessianDerivative(const Vec<D>& r, double stiffness, double restLength, const Vec<D>& dr);

/// dr_c / d eps for every active pair of the problem: affine part plus, if relaxed,
/// the non-affine relaxation u = -K^+ K_p,eps. Requires a rigid problem; `pinv` is an
/// existing factorization to reuse (else one is made).
template <int D>
std::vector<Vec<D>> volumetricPairRates(const ModeProblem<D>& p, bool relaxed,
                                        const PseudoInverse<D>* pinv = nullptr);

/// d lambda_n / d eps = v_n^T (dK/d eps) v_n for the modes V [n, k].
template <int D>
VecX eigenvalueStrainDerivatives(const ModeProblem<D>& p, const MatX& V, const std::vector<Vec<D>>& rates);

/// Gamma_n = -(d lambda_n / d eps) / (2 lambda_n).
VecX gruneisenFromDerivatives(const VecX& dLambda, const VecX& lambda);

struct GruneisenCheckOptions {
    double step = 1e-6;        ///< volumetric strain step h (truncation error ~ h^2)
    bool relaxed = true;       ///< re-minimize at +-h (and polish the reference)
    double gapTol = 1e-3;      ///< well separated: both neighbours further than gapTol * lambda_n
    double overlapTol = 0.99;  ///< tracked: |overlap| with the followed mode above this
    double forceTol = 1e-13;   ///< Newton: max |force component| at the end
    int maxNewton = 30;
};

struct GruneisenCheck {
    VecX omega;               ///< [M] at the (polished) reference
    VecX exact;               ///< [M] Gamma_n from dK/d eps
    VecX finite;              ///< [M] central difference (NaN where not tracked)
    std::vector<Index> checked;  ///< well separated, tracked modes
    double maxRelError = 0.0; ///< max over `checked` of |finite - exact| / max(|exact|, 1)
    double maxForce = 0.0;    ///< largest residual force of the three configurations
    int newtonSteps = 0;
};

/// Exact vs finite volumetric strain (dense; small systems).
template <int D>
GruneisenCheck checkGruneisenFiniteStrain(const InteractionTerms<D>& terms, bool prestress,
                                          const GruneisenCheckOptions& opt = {});

}  // namespace marginal
