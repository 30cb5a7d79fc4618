// The eigenproblem of normal-mode analysis (SPEC 5; thesis 2.2, 4.2.2, 5.3).
//
// Unit masses, so the modes are the eigenpairs K v_n = omega_n^2 v_n of the Hessian K_pp
// of the non-rattlers. Unlike a forced (elasticity) problem no particle is pinned here:
// pinning a node removes the D rigid translations from a linear solve harmlessly, but it
// changes the spectrum. The D translations stay in K as exact zero modes and are dropped
// by the solvers (dense: the D lowest eigenvalues; iterative: by projection).
//
// Three strain columns are assembled with K_pp (each one the force field -K_pe[:, a]
// that a unit affine strain exerts on the particles, and its Born term K_ee[a, a]):
//   kSimpleShear  F = 1 + gamma e_x e_y^T                 (the reference coupling Lambda_n)
//   kPureShear    F = diag(1 + g, 1/(1 + g)) -> M = diag(1, -1, 0)   (first order in g)
//   kVolumetric   F = (1 + eps) 1 -> M = 1                 (Grueneisen parameters, K)
// The coupling of mode n to strain a is Lambda_n = v_n . K_pe[:, a] (SPEC 5).
//
// The active pairs (both ends non-rattlers) are kept with their DOF offsets, because
// per-contact quantities (relative normal / transverse motion, the third derivative of
// the pair energy for Grueneisen parameters) are sums over contacts.
#pragma once

#include <vector>

#include "marginal/linear/Assemble.hpp"

namespace marginal {

/// One pair interaction between active nodes: DOFs di.. and dj.. (dj - di is the
/// relative displacement), r = X_j - X_i at the reference, U = (k/2)(|r| - l0)^2.
template <int D>
struct ModePair {
    Index i = 0, j = 0;
    Index di = 0, dj = 0;
    Vec<D> r = Vec<D>::Zero();
    double stiffness = 1.0;
    double restLength = 0.0;
};

template <int D>
struct ModeProblem {
    enum Column : int { kSimpleShear = 0, kPureShear = 1, kVolumetric = 2 };

    ReducedHessian<D> hessian;       ///< unpinned; blocks.Kpe has the three columns above
    SparseMat K;                     ///< [n, n] full symmetric K_pp (both triangles)
    std::vector<ModePair<D>> pairs;  ///< active pair terms
    bool prestress = true;
    bool hasAngles = false;          ///< three-body terms present (no Grueneisen parameters)
    Index nNodes = 0;                ///< all nodes, rattlers included
    Index nActive = 0;               ///< non-rattlers
    double volume = 0.0;

    Index dofs() const { return K.rows(); }
    /// Number of eigenpairs that are not rigid translations: D (N_active - 1).
    Index modeCount() const { return dofs() > D ? dofs() - D : 0; }
    /// K_pe[:, a], the force field (up to sign) of a unit affine strain a.
    VecX coupling(int column) const { return hessian.blocks.Kpe.col(column); }
    double bornTerm(int column) const { return hessian.blocks.Kee(column, column); }
    /// Active node of each DOF block: node nodeOfBlock[b] owns DOFs D b .. D b + D - 1.
    std::vector<Index> activeNodes() const;
};

/// The strain columns of the mode problem (simple shear, pure shear, volumetric).
template <int D>
StrainColumns<D> modeStrainColumns();

/// Assemble the unpinned Hessian with rattlers removed (SPEC 1, 5).
template <int D>
ModeProblem<D> buildModeProblem(const InteractionTerms<D>& terms, bool prestress);

/// Remove the rigid-translation component of a DOF vector: subtract the mean of each
/// Cartesian component (the translations are orthogonal to every non-zero mode).
template <int D>
void removeTranslations(VecX& x);

}  // namespace marginal
