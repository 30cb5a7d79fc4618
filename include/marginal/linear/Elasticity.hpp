// Exact linear elasticity from the extended Hessian (SPEC 1, 4; thesis 2.19-2.23).
//
// Strain control: factor K_pp once (CHOLMOD) and solve K_pp U = K_pe for all strain
// columns at once; the elasticity tensor is the Schur complement
//     C = (K_ee - K_pe^T K_pp^-1 K_pe) / V,
// and U[:, a] = -K_pp^-1 K_pe[:, a] is the non-affine displacement per unit strain a.
// The strain columns are the Voigt strains plus simple shear, so one factorization gives
// C (Voigt, 3 x 3 in 2D), G_simple_shear = d sigma_xy / d gamma, and the Born (affine)
// tensor C_affine = K_ee / V.
//
// Stress control (thesis 2.21): the extended matrix [[K_pp, K_pe], [K_ep, K_ee]] is
// factored separately and solved with right-hand sides (0, V dsigma); the strain part is
// the compliance S. ||S C - 1|| checks the two routes against each other.
//
// A K_pp that is singular (floppy modes) or indefinite is reported as floppy with the
// number of zero modes, and no moduli.
#pragma once

#include "marginal/linear/Assemble.hpp"
#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

struct ElasticityOptions {
    AssembleOptions assemble;
    bool computeCompliance = true;   ///< stress-control route (second factorization)
    bool keepNonAffine = false;      ///< keep the non-affine fields [n, m]
    double rcondFloppy = 1e-12;      ///< rcond below this: treat K_pp as singular
};

template <int D>
struct ElasticityResult {
    bool floppy = false;
    Index nZeroModes = 0;          ///< zero modes of K_pp found (floppy systems)
    MatX C;                        ///< [V, V] Voigt elasticity tensor
    MatX C_affine;                 ///< [V, V] Born term K_ee / V
    MatX S;                        ///< [V, V] compliance from stress control
    double complianceResidual = 0.0;  ///< ||S C - 1||_max
    double K = 0.0, G = 0.0, G_simple_shear = 0.0;
    double G_simple_shear_affine = 0.0;
    Mat<D> stress = Mat<D>::Zero();   ///< (1/V) dU/de, tension positive
    double pressure = 0.0;
    double z = 0.0;
    Index nRattlers = 0, nContacts = 0, nNodes = 0;
    bool prestress = true;
    double volume = 0.0;
    CholeskyStats cholesky;
    double seconds = 0.0, factorSeconds = 0.0;
    MatX nonAffine;                ///< [D N_active, m] per unit strain (keepNonAffine)
    ReducedHessian<D> hessian;     ///< the reduced problem that was solved
};

template <int D>
ElasticityResult<D> elasticity(const InteractionTerms<D>& terms, const ElasticityOptions& opt = {});

/// Number of (near-)zero eigenvalues of a symmetric matrix (dense path, small systems):
/// eigenvalues below tol * max |eigenvalue|.
Index countZeroModesDense(const SparseMat& upper, double tol = 1e-10);

}  // namespace marginal
