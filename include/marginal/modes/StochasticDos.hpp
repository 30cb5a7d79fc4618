// Density of states of large systems by stochastic Lanczos quadrature (SLQ; Ubaru, Chen &
// Saad, SIAM J. Matrix Anal. Appl. 38, 1075 (2017)).
//
// The DOS in eigenvalue space is (1/M) sum_n delta(lambda - lambda_n) = (1/M) tr delta(lambda - K)
// restricted to the M non-translation modes. For a random vector z with independent +-1
// entries, projected to P z (P removes the translations), E[(v_n . P z)^2] = 1 for every
// mode, so mu_z / M with mu_z the spectral measure of P z is an unbiased estimate of the
// DOS measure. Each mu_z is replaced by its m-point Gauss quadrature from m Lanczos steps,
// and the nodes are mapped to frequencies omega = sqrt(lambda) and binned.
//
// Error estimate, per bin, reported in parts:
//  - stochastic: the standard error of the mean over the n_v random vectors. The spread
//    between vectors contains both the Hutchinson noise and the scatter of where each
//    vector's Gauss nodes fall relative to the bin edges;
//  - convergence: the change of the binned estimate between m/2 and m Lanczos steps (both
//    from the same runs: the first m/2 steps are a prefix), the usual a-posteriori
//    estimate of the remaining systematic quadrature error;
//  - quadrature bound (resolution): the Chebyshev-Markov-Stieltjes bound of each vector's
//    quadrature on the bin's mass (Spectrum.hpp), averaged over the vectors. It is rigorous
//    for each vector's own measure but pessimistic (~ the weight of single nodes, ~1/m of
//    the total): a bin holding much less than 1/m of the modes is not guaranteed to be
//    resolved.
// The stated error is error = 2 x stochastic + convergence; the bound is given alongside.
// Resolution: m Gauss nodes distribute like the equilibrium measure of [0, lambda_max],
// density ~ 1/sqrt(lambda (lambda_max - lambda)), which on the frequency axis is nearly
// uniform at low omega with spacing delta omega = (pi/2) omega_max / m. A bin that holds
// less than one Gauss node per run on average is flagged as not resolved (the nodes have
// not converged onto the modes there); the error estimate is meant for resolved bins.
//
// Low frequencies by the pseudo-inverse: Lanczos on K^+ (one sparse triangular solve pair
// per step, PseudoInverse.hpp) from the same start vector gives the Gauss rule of the same
// measure in the variable mu = 1/lambda, whose nodes converge first onto the lowest modes.
// The binned estimate then takes, bin by bin, whichever of the two rules (K or K^+) has the
// smaller CMS bound there: K^+ at low frequencies, K at high ones. Mass and CMS bounds are
// invariant under the monotone map lambda = 1/mu, so the same error budget applies.
// Why SLQ and not the kernel polynomial method: the quadrature is a positive measure
// (no Gibbs oscillations, no negative densities on a log axis), its nodes cluster at the
// spectral edges where the low-frequency physics is, and it comes with the rigorous CMS
// bound above.
#pragma once

#include <cstdint>
#include <vector>

#include "marginal/modes/Lanczos.hpp"

namespace marginal {

struct SlqOptions {
    Index vectors = 10;          ///< number of random vectors n_v
    Index steps = 300;           ///< Lanczos steps m per vector
    std::uint64_t seed = 1;
    bool reorthogonalize = false;
};

struct SlqResult {
    std::vector<LanczosResult> runs;      ///< one per random vector (start P z)
    Index nModes = 0;
    double lambdaMax = 0.0;               ///< largest Ritz value seen
    double lambdaMin = 0.0;               ///< smallest Ritz value seen
    Index matvecs = 0;
    double seconds = 0.0;
};

/// n: operator size; dim: D (translations to project); nModes: M = n - D.
SlqResult stochasticLanczosQuadrature(const LinearOperator& K, Index n, int dim, const SlqOptions& opt);

/// The same estimate (same random vectors) with the runs advanced in lockstep
/// (lanczosLockstep): K is applied to all n_v vectors at once, one sparse product or one
/// multi-right-hand-side solve per step. Reorthogonalization keeps n_v bases at once.
SlqResult stochasticLanczosQuadrature(const BlockOperator& K, Index n, int dim, const SlqOptions& opt);

/// A binned estimate with its error budget (all per unit omega).
struct BinnedEstimate {
    VecX density;
    VecX stochasticError;   ///< standard error over the runs (0 for a single run)
    VecX convergenceError;  ///< |estimate(m) - estimate(m/2)|
    VecX quadratureBound;   ///< CMS bound
    VecX error;             ///< 2 x stochastic + convergence
    VecX nodesPerBin;            ///< Gauss nodes per run in the bin (empty for exact measures)
    double resolution = 0.0;     ///< delta omega = (pi/2) omega_max / m of the K rule (0: exact)
    std::vector<bool> resolved;  ///< at least one node per run in the bin
    std::vector<int> source;     ///< per bin: 0 = rule of K, 1 = rule of K^+ (combined estimates)
};

/// Binned density on the frequency axis of the Gauss quadratures of Lanczos runs (their
/// mean), with weights scaled by weightScale (1/M for per-mode densities). `inverse`: the
/// runs are on K^+, their nodes are mu = 1/lambda.
BinnedEstimate binLanczosMeasures(const std::vector<LanczosResult>& runs, double weightScale, const VecX& edges,
                                  bool inverse = false);

/// Bin by bin, the estimate with the smaller quadrature bound (ties: `onK`).
BinnedEstimate combineEstimates(const BinnedEstimate& onK, const BinnedEstimate& onInverse);

/// An exact discrete measure (nodes lambda, weights) binned, with zero error.
BinnedEstimate binExactMeasure(const Quadrature& q, const VecX& edges);

}  // namespace marginal
