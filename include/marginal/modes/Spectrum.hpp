// Spectral densities on a frequency axis: binning of discrete spectral measures.
//
// Every density here is the binned form of a discrete measure mu = sum_k w_k delta(omega
// - omega_k): exact eigenvalues (dense path, w_k = 1 / M for the DOS, Lambda_k^2 / M for
// D Lambda^2) or Gauss-quadrature nodes and weights (Lanczos path). A bin [a, b) gets
// density mu([a, b)) / (b - a), per unit omega, so the DOS integrates to 1 over the
// frequency axis whatever the bin scale (log bins are equal in ln omega, linear bins equal
// in omega; the last bin is closed, as numpy.histogram does).
//
// D Lambda^2 normalization (SPEC 5; thesis 4.6, 5.8): D(omega) Lambda^2(omega) with D
// normalized to one over the M = D (N_active - 1) non-zero modes and Lambda^2(omega) the
// mean of Lambda_n^2 = (v_n . K_p,gamma)^2 in the bin, i.e. the binned
// (1/M) sum_n Lambda_n^2 delta(omega - omega_n). The non-affine part of the shear modulus is
// then G_affine - G = (M/V) int D Lambda^2 / omega^2 d omega, up to the binning.
//
// Quadrature measures carry a rigorous bin error from the Chebyshev-Markov-Stieltjes
// inequalities: the distribution function F(x) of the true measure differs from the
// quadrature's step function by at most max(w_k, w_k+1) for theta_k <= x < theta_k+1,
// so a bin's mass is off by at most the sum of that bound at its two edges.
#pragma once

#include <vector>

#include "marginal/core/Types.hpp"

namespace marginal {

enum class BinScale { Log, Linear };

/// bins + 1 edges from lo to hi (lo > 0 for log bins).
VecX binEdges(double lo, double hi, Index bins, BinScale scale);

/// A discrete measure on the frequency axis: mass weight[k] at omega[k].
struct PointMeasure {
    VecX omega;
    VecX weight;
};

/// Mass of each bin (points outside [edges.front(), edges.back()] are left out).
VecX binMass(const PointMeasure& m, const VecX& edges);
/// Mass per unit omega in each bin.
VecX binDensity(const PointMeasure& m, const VecX& edges);

/// Chebyshev-Markov-Stieltjes bound on the mass of each bin for a Gauss quadrature with
/// nodes `lambda` (eigenvalue axis, ascending) and weights `weight`; bins given on the
/// frequency axis (lambda = omega^2). Same units as the weights.
VecX quadratureBinBound(const VecX& lambda, const VecX& weight, const VecX& edges);

/// Mean and standard error of the mean over samples (each a VecX of the same length).
struct SampleMean {
    VecX mean;
    VecX stderr_;  ///< std / sqrt(n) (0 for a single sample)
};
SampleMean sampleMean(const std::vector<VecX>& samples);

/// Divide each entry by the bin width (mass -> density).
VecX perUnitOmega(const VecX& mass, const VecX& edges);

}  // namespace marginal
