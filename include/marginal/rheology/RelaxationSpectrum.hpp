// Relaxation spectrum and step-stress creep (SPEC 6; thesis 2.35-2.39), for small
// systems (dense generalized eigenproblem, LAPACK dsygvd).
//
// The relaxation modes solve K s = s B s (2.38). Because B may be singular (Stokes drag
// without fluid viscosity) and K is singular on the DOFs it does not see (rotations,
// Stokes translations), we solve the equivalent definite problem
//     B x = mu (K + c B) x,   x^T (K + c B) x = 1,   c = trace K / trace B,
// whose eigenvalues mu lie in [0, 1/c]. A mode with mu > 0 has the rate
// s = x^T K x / x^T B x (the Rayleigh quotient, accurate also for slow modes) and, in
// the compliance, the weight a = V x_gamma^2 / mu; a mode with mu = 0 (B-null) responds
// instantaneously and adds V x_gamma^2 to J(0+). Modes with s = 0 are null modes of K
// (rotations, translations): they carry no gamma component and are dropped (counted).
// Then (2.39) becomes
//     J*(omega) = 1/G*(omega) = J_inst + sum_n a_n / (s_n + i omega),
//     J(t) = gamma(t) / dsigma = J_inst + sum_n (a_n / s_n) (1 - exp(-s_n t))
// for a stress step dsigma at t = 0 from rest; J(infinity) = 1/G_static.
#pragma once

#include "marginal/rheology/DampedSystem.hpp"
#include "marginal/rheology/Transfer.hpp"

namespace marginal {

struct RelaxationSpectrum {
    VecX rates;      ///< [M] s_n > 0, ascending [1 / tau1]
    VecX weights;    ///< [M] a_n [1 / (k tau1)]: J*(omega) = J_inst + sum a_n / (s_n + i omega)
    double instantaneous = 0.0;  ///< J_inst [1 / k]
    Index nullModes = 0;         ///< modes with s = 0 (rotations, translations), dropped
    Index nInfinite = 0;         ///< B-null modes (infinitely fast)
    double maxNullWeight = 0.0;  ///< largest V x_gamma^2 among the dropped modes (should be ~0)
    double seconds = 0.0;

    /// Creep compliance J(t) [1/k] at the given times [tau1].
    VecX creep(const VecX& times) const;
    /// Complex compliance J*(omega) = 1 / G*(omega).
    VecXcd compliance(const VecX& omega) const;
    /// Static compliance J(infinity) = 1 / G_static.
    double staticCompliance() const;
};

/// Dense route; refuses systems with more than maxDofs generalized coordinates.
RelaxationSpectrum relaxationSpectrum(const DampedSystem<2>& system, Index maxDofs = 6000);

}  // namespace marginal
