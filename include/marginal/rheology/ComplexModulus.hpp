// The complex shear modulus G*(omega) = G' + i G'' of a damped packing or network
// (SPEC 6; thesis 2.34, 6.12, 6.13) and its limits.
//
// For a stress oscillation dsigma e^{i omega t} on the simple-shear coordinate,
// (K + i omega B) Q* = V dsigma e_gamma and G* = dsigma / gamma* = 1 / (V H(omega)) with
// the transfer function H of rheology/Transfer.hpp; the phase angle is atan2(G'', G').
//
// Limits, each from real sparse solves only (an independent route to the sweep's ends):
//  - omega -> 0 (quasistatic): the static response Q0 = (u0, theta0, 1) per unit strain
//    minimizes the energy over u (G_static = d sigma_xy / d gamma, the Schur complement
//    of K for gamma) and, at leading order in omega, the dissipation over the DOFs
//    that K does not see (rotations: B_tt theta0 = -B_t(u, gamma) Q0; Stokes
//    translations: zero mean displacement). The dynamic viscosity is the dissipation
//    of that motion, eta0 = lim G''/omega = Q0^T B Q0 / V (thesis 6.3.3).
//  - omega -> infinity: the motion minimizes the dissipation alone (Schur complement
//    of B for gamma): eta_inf = lim G''/omega, G_inf = lim G' = Qinf^T K Qinf / V.
//    eta_affine = B_gamma,gamma / V is the viscosity of strictly affine motion (equal to
//    eta_inf for Stokes drag, where B does not couple gamma to the particles).
//
// Nonlinear drag (alpha != 1) uses the method of equivalent damping (thesis 6.5): per
// frequency, each element's coefficient is iterated to self-consistency with the
// element's velocity amplitude at the stress amplitude dsigma (direct solves; the
// symbolic analysis is shared by all frequencies and iterations).
#pragma once

#include <string>
#include <vector>

#include "marginal/rheology/DampedSystem.hpp"
#include "marginal/rheology/Transfer.hpp"

namespace marginal {

/// Static (omega -> 0) and instantaneous (omega -> infinity) limits.
struct ModulusLimits {
    double G_static = 0.0;    ///< static simple-shear modulus [k]
    double eta0 = 0.0;        ///< lim_{omega->0} G''/omega [k tau1]
    double G_inf = 0.0;       ///< lim_{omega->inf} G' [k]
    double eta_inf = 0.0;     ///< lim_{omega->inf} G''/omega [k tau1]
    double eta_affine = 0.0;  ///< B_gamma,gamma / V [k tau1]
    bool stable = true;       ///< G_static > 0
    /// K on the translations (rattlers removed, one node pinned for contact damping) is
    /// positive definite. If not, the system is floppy or unstable, G*(omega) is
    /// undefined and nothing else is computed (every other member keeps its default).
    bool rigid = true;
    VecX Q0;                  ///< [n] quasistatic motion per unit strain (gamma = 1)
};

ModulusLimits modulusLimits(const DampedSystem<2>& system);

struct ModulusOptions {
    enum class Method { Fast, Direct };
    Method method = Method::Fast;
    RationalKrylovOptions fast;
    double alpha = 1.0;             ///< drag exponent of (6.9); 1 = linear
    double stressAmplitude = 1e-6;  ///< dsigma for alpha != 1 [k / d]
    double alphaTol = 1e-10;        ///< self-consistency: max relative change of a coefficient
    int alphaMaxIterations = 500;
};

struct ComplexModulusResult {
    VecX omega, Gp, Gpp, phase;  ///< [m] each; phase in radians
    VecX estimate;               ///< [m] estimated relative error of G* (fast), else 0
    TransferSweep sweep;         ///< method details (shifts, controls, timings)
    std::string method;          ///< "fast" or "direct"
    std::string warning;         ///< empty, or why the requested method was not used
    std::vector<int> iterations; ///< nonlinear drag: self-consistency iterations per omega
    double seconds = 0.0;
};

/// G*(omega) at the given frequencies (> 0).
ComplexModulusResult complexModulus(const DampedSystem<2>& system, const VecX& omega,
                                    const ModulusOptions& options = {});

/// Complex motion per unit strain, Q*(omega) / gamma*(omega) [n, m], by direct solves
/// (linear drag), for the spatial analysis of rheology/NonAffine.hpp.
MatXcd responseFields(const DampedSystem<2>& system, const VecX& omega);

}  // namespace marginal
