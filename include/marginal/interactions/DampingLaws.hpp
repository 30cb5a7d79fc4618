// Viscous force laws as small evaluators (SPEC 6; thesis 6.2.2), the dissipative
// counterparts of the elastic evaluators in this folder.
//
// Each law is written through its Rayleigh dissipation function R(Qdot), a quadratic
// form in the generalized velocities whose negative gradient is the viscous force
// (thesis 2.31); the damping matrix is B = d^2 R / dQdot^2 (2.32, 6.11). An evaluator
// gives, for one dissipative element (a contact or a particle), the 2 x 2 friction
// tensor P [k tau1] that acts on the element's relative velocity w:
//     R_element = (1/2) w^T P w .
// The element velocity w is linear in the generalized velocities; the map (a small
// Jacobian) is built by rheology/DampedSystem from the kinematics below.
//
// Kinematics of a contact i -> j (2D; r = r_ij from i to j, n = r / |r|, tangent
// t = n x z = (n_y, -n_x), angles theta counterclockwise, radii R_i as lever arms as in
// the thesis's (6.5)). The material points of the two disks at the contact move with
//     V_i + Omega_i z x (R_i n)   and   V_j + Omega_j z x (-R_j n),
// so their relative velocity is
//     w = (V_j - V_i) + (R_i thetadot_i + R_j thetadot_j) t .
// In the non-affine coordinates of the Hessian (positions F (X + u), F = 1 + gamma M,
// M = e_x e_y^T) the particle velocities are V = udot + gammadot M X, hence
//     w = (udot_j - udot_i) + gammadot M r + (R_i thetadot_i + R_j thetadot_j) t .
// Linear contact damping (6.5, 6.6) damps the normal part with k tau1 and the tangential
// (sliding) part with beta k tau1: P = k tau1 (n n^T + beta t t^T).
//
// Stokes / mean-field drag (6.7, 6.8) damps each particle's velocity relative to the
// affine flow v_aff = gammadot y e_x, which is exactly udot_i in non-affine coordinates:
// P = k tau1 1, plus the fluid term (1/2) eta_F gammadot^2 V on the strain rate alone.
//
// Nonlinear drag (6.9), f = -k tau1 (|w| tau1 / rho0)^(alpha - 1) w, is linearized by the
// method of equivalent damping (6.23-6.25): an element that oscillates with complex
// velocity amplitude W (w(t) = Re W e^{i omega t}) gets the linear coefficient that
// dissipates the same energy per cycle,
//     k tau_alpha = k tau1 (tau1 / rho0)^(alpha - 1) <|w|^(alpha + 1)> / <|w|^2>,
// the averages over one period. For a linearly polarized motion |w| = |W| |sin| and this
// is exactly (6.25); for an elliptical one it is its natural generalization.
#pragma once

#include <cmath>

#include "marginal/core/Types.hpp"

namespace marginal {

/// Linear contact damping (thesis 6.5): normal coefficient ktau, sliding coefficient
/// beta * ktau (beta = 1 "balanced", beta = 0 normal only).
struct ContactDamping {
    double ktau = 1.0;  ///< k tau1 [k tau1]
    double beta = 1.0;  ///< ratio of sliding to normal damping (>= 0)

    /// Friction tensor P = ktau (n n^T + beta t t^T) for the contact vector r.
    Mat<2> tensor(const Vec<2>& r) const {
        const Vec<2> n = r.normalized();
        const Vec<2> t(n.y(), -n.x());
        return ktau * (n * n.transpose() + beta * t * t.transpose());
    }

    /// Unit tangent t = n x z along which rotations move the contact point.
    static Vec<2> tangent(const Vec<2>& r) {
        const Vec<2> n = r.normalized();
        return Vec<2>(n.y(), -n.x());
    }

    /// Rayleigh dissipation of one contact from the physical velocities (lab frame):
    /// centre velocities Vi, Vj [d / tau1], angular velocities Oi, Oj [1 / tau1], lever
    /// arms Ri, Rj [d]. Independent of the matrix route (used to check B).
    double dissipation(const Vec<2>& r, const Vec<2>& Vi, const Vec<2>& Vj, double Oi, double Oj, double Ri,
                       double Rj) const {
        const Vec<2> n = r.normalized();
        // z x a = (-a_y, a_x): velocity of a material point at lever a on a disk spinning at Omega
        auto spin = [](double omega, const Vec<2>& a) { return Vec<2>(-omega * a.y(), omega * a.x()); };
        const Vec<2> pi = Vi + spin(Oi, Ri * n);
        const Vec<2> pj = Vj + spin(Oj, -Rj * n);
        const Vec<2> w = pj - pi;
        const double wn = w.dot(n);
        const Vec<2> wt = w - wn * n;
        return 0.5 * ktau * (wn * wn + beta * wt.squaredNorm());
    }
};

/// Stokes / mean-field drag (thesis 6.7, 6.8): ktau on each particle's velocity relative
/// to the affine flow, and the fluid viscosity etaF on the strain rate.
struct StokesDrag {
    double ktau = 1.0;  ///< k tau1 [k tau1]
    double etaF = 1.0;  ///< fluid viscosity eta_F [k tau1 / d^2 in 2D]

    Mat<2> tensor() const { return ktau * Mat<2>::Identity(); }

    /// Rayleigh dissipation from lab-frame particle velocities V [D, N], positions
    /// X [D, N] and strain rate gammadot in a cell of volume `volume` (6.8).
    double dissipation(const Points<2>& V, const Points<2>& X, double gammadot, double volume) const {
        double r = 0.0;
        for (Index i = 0; i < V.cols(); ++i) {
            const Vec<2> rel(V(0, i) - gammadot * X(1, i), V(1, i));
            r += 0.5 * ktau * rel.squaredNorm();
        }
        return r + 0.5 * etaF * gammadot * gammadot * volume;
    }
};

/// Method of equivalent damping (thesis 6.23-6.25): the factor tau_alpha / tau1 for an
/// element whose velocity oscillates as w(t) = Re(W e^{i omega t}), W = a + i b (a, b
/// real 2-vectors), for the drag law (6.9) with exponent alpha > 0 and rho0 = tau1 = 1.
///   |w(t)|^2 = m + c cos(2 omega t + phi),  m = (|a|^2 + |b|^2)/2,
///   c = sqrt(((|a|^2 - |b|^2)/2)^2 + (a.b)^2),
/// and the factor is <|w|^(alpha + 1)> / <|w|^2> = <(m + c cos s)^((alpha + 1)/2)> / m.
/// The period average is a smooth integral for elliptical motion; for linear
/// polarization (c = m) it reduces to the closed form 2 Gamma(1 + alpha/2) /
/// (sqrt(pi) Gamma(3/2 + alpha/2)) |W|^(alpha - 1) of (6.25), which the quadrature
/// reproduces to ~1e-9 (tested).
double equivalentDampingFactor(double alpha, const Vec<2>& a, const Vec<2>& b);

/// Closed form (6.25) for linear polarization with speed amplitude `amplitude`.
inline double equivalentDampingFactorLinear(double alpha, double amplitude) {
    return 2.0 / std::sqrt(M_PI) * std::pow(amplitude, alpha - 1.0) * std::tgamma(1.0 + 0.5 * alpha) /
           std::tgamma(1.5 + 0.5 * alpha);
}

}  // namespace marginal
