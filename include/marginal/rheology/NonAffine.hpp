// Spatial structure of the oscillatory motion (SPEC 6; thesis 6.3.3, 6.4.1).
//
// Input: the complex motion per unit strain Q = Q*(omega) / gamma*(omega) (or the
// quasistatic Q0 of rheology/ComplexModulus.hpp for omega -> 0). The non-affine
// displacement of node i is u_i (the Hessian's coordinates are non-affine), taken in
// the centre-of-mass frame (the mean over the non-rattlers is removed: a uniform
// translation is a null mode with contact damping and carries no physics).
//
//  - Two-point correlation along lanes (6.4.1): for simple shear along x, pairs of
//    nodes in the same horizontal lane (fractional y within one lane of width w) at
//    distance delta = |x_i - x_j| (minimum image along x) give
//        C(delta) = <u_y,i u_y,j>_pairs(delta) / <u_y^2>,
//    with u_y the real (in phase with the strain) or the imaginary part of the
//    y-displacement; delta is binned up to L_x / 2. Its first zero crossing l (linear
//    interpolation between bins) is the length that grows for Stokes drag.
//  - Contact and node statistics (6.3.3): per contact, the relative displacement
//    du = u_j - u_i + M r (affine part included), its normal |du . n| and transverse
//    |du . t| components, and with rotations the sliding at the contact point
//    |du . t + R_i theta_i + R_j theta_j|; per node the non-affine amplitude |u_i|.
//    Amplitudes of complex vectors are their Hermitian norms. Medians are reported
//    (the thesis's figure 6.5), all per unit strain.
#pragma once

#include "marginal/rheology/DampedSystem.hpp"
#include "marginal/rheology/Transfer.hpp"

namespace marginal {

struct LaneCorrelation {
    VecX delta;                 ///< [bins] bin centres [d]
    VecX C;                     ///< [bins] correlation (NaN for an empty bin)
    VecX pairs;                 ///< [bins] pairs per bin
    double zeroCrossing = -1.0; ///< first delta with C = 0 [d]; -1 if none
};

struct MotionStatistics {
    double medianParallel = 0.0;       ///< median |du . n| per unit strain [d]
    double medianPerpendicular = 0.0;  ///< median |du . t| [d]
    double medianSliding = 0.0;        ///< median sliding at the contact point (rotations) [d]
    double medianNonAffine = 0.0;      ///< median |u_i| [d]
    Index nContacts = 0, nNodes = 0;
};

struct NonAffineOptions {
    double laneWidth = 1.0;  ///< lane width w [d]
    double binWidth = 0.5;   ///< delta bin width [d]
};

struct NonAffineAnalysis {
    LaneCorrelation real, imag;
    MotionStatistics stats;
};

/// Q: [n] complex motion per unit strain (Q_gamma = 1).
NonAffineAnalysis nonAffineAnalysis(const DampedSystem<2>& system, const VecXcd& Q,
                                    const NonAffineOptions& options = {});

/// Median of a list of values (average of the middle two for an even count; 0 if empty).
double median(std::vector<double> values);

}  // namespace marginal
