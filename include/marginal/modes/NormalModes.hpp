// Normal-mode analysis of one system (SPEC 5): the spectrum, the coupling of each mode to
// shear, the spectral measures behind D(omega) and D Lambda^2, the sum rules and
// Grueneisen parameters, by one of two routes.
//
// Dense (up to a few thousand particles): all eigenpairs of K by LAPACK; the D lowest
// (rigid translations, |lambda| ~ 1e-16) are dropped and reported. Both sum rules are
// evaluated exactly:
//   (1) G = (1/V) [K_gg - sum_n Lambda_n^2 / omega_n^2]  over the modes of K;
//   (2) 1/G = V sum_m psi_m,g^2 / lambda_m              over the modes of the extended
//       Hessian [[K, K_pg], [K_gp, K_gg]] on (u, gamma) (thesis 4.6, 5.8),
// and compared with the Schur complement of linear/Elasticity (G_direct, pinned CHOLMOD).
// Both forms are the same identity: the Schur complement of a block matrix, written in the
// eigenbasis of one block (1) or of the whole matrix (2).
//
// Lanczos (large systems): the k lowest modes by shift-invert Lanczos, the D Lambda^2
// measure by m Lanczos steps from K_pg (Gauss quadrature; its inverse moment brackets the
// non-affine modulus between the Gauss and Gauss-Radau rules), and the DOS by stochastic
// Lanczos quadrature. Both measures are also run on K^+ (the same factorization as the
// shift-invert) for the low-frequency bins (StochasticDos.hpp). Sum rule (1) is then given
// as the bracket; (2) is dense only.
//
// Zero modes: eigenvalues with |lambda| <= zeroTol * lambda_max. Besides the D translations
// any zero (floppy) or negative mode makes the system "floppy": the modes above zero are
// still listed, no modulus is given.
#pragma once

#include <string>

#include "marginal/modes/DenseEigen.hpp"
#include "marginal/modes/Lanczos.hpp"
#include "marginal/modes/ModeProblem.hpp"
#include "marginal/modes/ShiftInvert.hpp"
#include "marginal/modes/StochasticDos.hpp"

namespace marginal {

enum class ModesMethod { Auto, Dense, Lanczos };

struct ModesOptions {
    bool prestress = true;
    ModesMethod method = ModesMethod::Auto;
    Index denseMaxDofs = 8192;          ///< Auto: dense up to this many DOFs
    DenseDriver driver = DenseDriver::Syevd;
    bool extended = true;               ///< dense: sum rule (2) from the extended Hessian
    bool gruneisen = true;              ///< Grueneisen parameters (pair systems)
    bool keepVectors = false;
    double zeroTol = 1e-10;
    // Lanczos route
    LowestModesOptions lowest;          ///< k lowest modes
    Index measureSteps = 400;           ///< Lanczos steps from K_pg
    Index inverseSteps = 60;            ///< Lanczos steps on K^+ from K_pg (0: none)
    Index slqInverseSteps = 60;         ///< SLQ steps on K^+ per random vector (0: none)
    int measureReorth = -1;             ///< runs from K_pg and SLQ runs on K^+: -1 auto (full if n * steps
                                        ///< <= 1e7, and n * steps * vectors <= 5e7 for SLQ), 0 none, 1 full
    SlqOptions slq;
};

/// One modulus by three routes: Born term, modes (sum rule 1), and the direct Schur complement.
struct ModulusRoutes {
    double affine = 0.0;
    double fromModes = 0.0;
    double fromModesLower = 0.0, fromModesUpper = 0.0;  ///< Lanczos bracket (dense: = fromModes)
    double fromExtendedModes = 0.0;                     ///< sum rule (2) (dense, simple shear only)
    double direct = 0.0;
};

template <int D>
struct ModesAnalysis {
    std::string method;                 ///< "dense" or "lanczos"
    bool prestress = true;
    Index nNodes = 0, nActive = 0, nRattlers = 0, nContacts = 0, nDofs = 0;
    Index nModes = 0;                   ///< non-zero modes of the system, M = D (N_active - 1) if rigid
    Index nTranslations = D;
    Index nZeroModes = 0;               ///< zero modes besides the translations
    Index nNegative = 0;                ///< negative eigenvalues (unstable)
    bool floppy = false;
    VecX droppedEigenvalues;            ///< the eigenvalues set aside as translations / zero modes
    double volume = 0.0;

    // the listed modes: all (dense) or the k lowest (Lanczos)
    VecX eigenvalues, omega;
    MatX couplings;                     ///< [k, 3]: simple shear, pure shear, volumetric
    VecX participation, normalFraction;
    VecX gruneisen, gruneisenAffine;    ///< empty unless computed
    MatX vectors;                       ///< [n, k] if keepVectors
    std::vector<Index> activeNodes;     ///< node of each DOF block
    double maxResidual = 0.0, orthonormality = 0.0;

    // spectral measures on the eigenvalue axis (binned by spectralCurves)
    bool exactMeasures = true;
    Quadrature dosExact, dlambda2Exact;     ///< dense: nodes lambda_n, weights 1/M and Lambda_n^2/M
    std::vector<LanczosResult> dosRuns;     ///< Lanczos: SLQ runs (weights / M when binned)
    LanczosResult dlambda2Run;              ///< Lanczos: the run from K_pg (weights / M when binned)
    std::vector<LanczosResult> dosInverseRuns;  ///< Lanczos: SLQ runs on K^+ (same random vectors)
    LanczosResult dlambda2InverseRun;       ///< Lanczos: run on K^+ from K_pg (steps() == 0: none)
    double omegaMin = 0.0, omegaMax = 0.0;  ///< spectral range (lowest mode, largest (Ritz) value)

    ModulusRoutes G, Gpure, K;          ///< simple shear, pure shear ((C11 + C22 - 2 C12)/4), bulk
    // costs
    double seconds = 0.0, eigenSeconds = 0.0, extendedSeconds = 0.0;
    double lowestSeconds = 0.0, measureSeconds = 0.0, dosSeconds = 0.0, directSeconds = 0.0;
    double measureInverseSeconds = 0.0, dosInverseSeconds = 0.0;
    double denseBytes = 0.0;            ///< dense matrices + LAPACK workspace
    double lanczosBytes = 0.0;          ///< Lanczos bases (reorthogonalization)
    std::string driver;
    Index measureStepsDone = 0;
    bool measureReorthogonalized = false;
    Index slqMatvecs = 0, slqSolves = 0;
    LowestModes lowest;                 ///< Lanczos route details (restarts, residual)
};

template <int D>
ModesAnalysis<D> analyzeModes(const InteractionTerms<D>& terms, const ModesOptions& opt);

/// D(omega) and D Lambda^2(omega) on the given frequency bins, with error estimates
/// (zero for the exact dense measures).
struct SpectralCurves {
    BinnedEstimate dos, dlambda2;
};
template <int D>
SpectralCurves spectralCurves(const ModesAnalysis<D>& a, const VecX& edges);

}  // namespace marginal
