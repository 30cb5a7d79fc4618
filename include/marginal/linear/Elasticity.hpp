// Exact linear elasticity from the extended Hessian (SPEC 1, 4; thesis 2.19-2.23).
//
// Strain control: factor K_pp once (CHOLMOD supernodal LL^T) and solve K_pp X = K_pe for
// all strain columns at once; the elasticity tensor is the Schur complement
//     C = (K_ee - K_pe^T K_pp^-1 K_pe) / V,
// and -X[:, a] is the non-affine displacement per unit strain a. The strain columns are
// the Voigt strains plus simple shear, so one factorization gives C (Voigt, 3 x 3 in 2D),
// G_simple_shear = d sigma_xy / d gamma, and the Born (affine) tensor C_affine = K_ee / V.
//
// Stress control (thesis 2.21): the extended matrix [[K_pp, K_pe], [K_ep, K_ee]] on
// (u, e_voigt) is factored on its own, with K_pp's fill-reducing ordering and the strains
// last, and solved with right-hand sides (0, V dsigma); the strain part is the compliance
// S. ||S C - 1|| checks the two routes against each other. A stable system (C positive
// definite) uses supernodal LL^T; an unstable one (C indefinite, possible with
// pre-stress) uses simplicial LDL^T, which is exact for this ordering because K_pp,
// eliminated first, is positive definite. A singular C (a strain direction costing no
// energy, e.g. an isostatic packing without pre-stress) has no compliance: S is not
// computed and complianceNote says why.
//
// With two threads and a large K_pp, K_pe^T K_pp^-1 K_pe comes from a two-way split of
// the node graph whose halves are factored at the same time (linear/SplitSchur.hpp): the
// same number to rounding, ~1.5x faster on 2 cores at N = 65536.
//
// Floppy (SPEC 4): a K_pp that is singular or indefinite (Cholesky fails, or its pivot
// ratio rcond is below rcondFloppy). Then no moduli are computed; the zero modes (and
// negative modes) of K_pp are counted (linear/ZeroModes.hpp).
#pragma once

#include <string>

#include "marginal/linear/Assemble.hpp"
#include "marginal/linear/SparseCholesky.hpp"
#include "marginal/linear/ZeroModes.hpp"

namespace marginal {

struct ElasticityOptions {
    AssembleOptions assemble;
    bool computeCompliance = true;   ///< stress-control route (second factorization)
    bool keepNonAffine = false;      ///< keep the non-affine fields [n, m] and [D, N] per strain
    double rcondFloppy = 1e-12;      ///< rcond below this: treat K_pp as singular
    double singularC = 1e-9;         ///< |eig(C)| <= singularC * max |eig(C)|: C singular
    ZeroModeOptions zeroModes;       ///< counting the zero modes of a floppy K_pp
    SparseCholesky::Ordering ordering = SparseCholesky::Ordering::Best;
    /// The Schur complement by the two-way split (SplitSchur.hpp: two halves factored at the
    /// same time): Auto = in 2D when two or three OpenMP threads are allowed (measured on 2
    /// cores; with 4 or more the one factorization keeps them all for its BLAS; 3D
    /// separators are too large to be worth it), the ordering is Best, K_pp has at least
    /// splitMinDofs DOFs and the non-affine fields are not kept;
    /// Always = whenever the fields are not kept (also on one thread); Never = one
    /// factorization of K_pp.
    /// A split that finds K_pp not positive definite (or rcond below rcondFloppy), or fails
    /// otherwise, falls back to the one factorization, which reports the system floppy. The
    /// split's rcond comes from the pivots of its own order (halves, then separator), so
    /// near rcondFloppy the two routes may judge a system differently.
    enum class Split { Auto, Always, Never };
    Split split = Split::Auto;
    Index splitMinDofs = 20000;
};

template <int D>
struct ElasticityResult {
    bool floppy = false;           ///< K_pp singular or indefinite: no moduli
    Index nZeroModes = 0;          ///< zero modes of K_pp (floppy systems; 0 otherwise)
    Index nNegativeModes = 0;      ///< negative modes of K_pp (floppy systems; 0 otherwise)
    bool zeroModesComplete = true; ///< false: nZeroModes is a lower bound
    std::string zeroModeMethod;    ///< how they were counted
    MatX C;                        ///< [V, V] Voigt elasticity tensor
    MatX C_affine;                 ///< [V, V] Born term K_ee / V
    VecX C_eigenvalues;            ///< [V] ascending
    double C_minEigenvalue = 0.0;
    bool stable = false;           ///< C positive definite (not floppy)
    bool cSingular = false;        ///< C has a zero eigenvalue (within singularC)
    bool hasCompliance = false;    ///< S computed
    std::string complianceNote;    ///< why S is missing, or how it was factored
    MatX S;                        ///< [V, V] compliance from stress control
    double complianceResidual = 0.0;  ///< ||S C - 1||_max
    Inertia complianceInertia;     ///< inertia of the extended matrix (LDL^T route)
    double K = 0.0, G = 0.0, G_simple_shear = 0.0;
    double G_simple_shear_affine = 0.0;
    Mat<D> stress = Mat<D>::Zero();   ///< Cauchy stress of the configuration, tension positive
    double pressure = 0.0;
    double z = 0.0;
    Index nRattlers = 0, nContacts = 0, nNodes = 0;
    bool prestress = true;
    double volume = 0.0;
    CholeskyStats cholesky;        ///< factorization of K_pp (split: the halves' sums)
    std::string schurRoute;        ///< "one factorization of K_pp", or the split's note
    Index splitSeparatorNodes = 0; ///< nodes of the split's separator (0: not split)
    CholeskyStats complianceCholesky;  ///< factorization of the extended matrix
    double seconds = 0.0;          ///< whole computation
    double assembleSeconds = 0.0;
    double factorSeconds = 0.0;    ///< numeric factorization of K_pp
    double solveSeconds = 0.0;     ///< solves + Schur complement
    double complianceSeconds = 0.0;
    MatX nonAffine;                ///< [D N_active, m] per unit strain (keepNonAffine), reduced
    std::vector<Points<D>> nonAffineFields;  ///< [m] x [D, N] per unit strain (keepNonAffine)
    std::vector<std::string> strainNames;    ///< names of the strain columns (m)
    ReducedHessian<D> hessian;     ///< the reduced problem that was solved
};

template <int D>
ElasticityResult<D> elasticity(const InteractionTerms<D>& terms, const ElasticityOptions& opt = {});

/// Number of (near-)zero eigenvalues of a symmetric matrix (dense path, small systems):
/// eigenvalues below tol * max |eigenvalue|.
Index countZeroModesDense(const SparseMat& upper, double tol = 1e-10);

}  // namespace marginal
