// Linear response of a mechanical equilibrium to small loads (SPEC 4; thesis 2.4,
// 2.19-2.23): one assembly of the extended Hessian and one factorization of K_pp, reused
// for every load.
//
//  - Body forces (thesis 2.4): K_pp u = F on the active DOFs (rattlers removed, one node
//    pinned). A periodic system responds to a force field only if its net force is zero;
//    the net force is therefore removed first (the mean force of the active nodes is
//    subtracted, and reported), and the displacements are returned with zero mean over
//    the active nodes (pinning only fixes the arbitrary rigid translation). Rattlers get
//    zero displacement and feel no force.
//  - Affine strain a (thesis 2.19): the particles relax by the non-affine field
//    u_a = -K_pp^-1 K_pe[:, a], returned in the same [D, N] layout (zero mean over the
//    active nodes, zero for rattlers), per unit strain.
//
// Fields are [D, N] (column i = node i), in units of d per unit force (k = 1) or per
// unit strain.
#pragma once

#include <memory>

#include "marginal/linear/Assemble.hpp"
#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

/// The fractional coordinates of the active nodes in the order of their DOF blocks (for
/// the geometric ordering); empty when the terms carry no positions.
template <int D>
NodeCoordinates nodeCoordinates(const InteractionTerms<D>& terms, const DofMap& map);

template <int D>
class LinearResponse {
public:
    /// Assemble (strain columns `strains`) and factor K_pp. Check rigid() before solving.
    /// With deferFactor the factorization waits for factorize() (a caller that may not need
    /// it: the split Schur complement of elasticity()).
    LinearResponse(const InteractionTerms<D>& terms, const StrainColumns<D>& strains,
                   const AssembleOptions& opt = {},
                   SparseCholesky::Ordering ordering = SparseCholesky::Ordering::Best,
                   double rcondFloppy = 1e-12, bool deferFactor = false);

    /// Factor K_pp now (after a deferred construction; does nothing if already factored).
    void factorize();
    bool factored() const { return m_factored; }
    /// The node coordinates the orderings use (empty when the terms carry no positions).
    const NodeCoordinates& coordinates() const { return m_coords; }

    /// K_pp positive definite (factored, rcond above the threshold; false before factorize()).
    bool rigid() const { return m_rigid; }
    const ReducedHessian<D>& hessian() const { return m_hessian; }
    ReducedHessian<D>& hessian() { return m_hessian; }
    const SparseCholesky& factor() const { return *m_chol; }
    const StrainColumns<D>& strains() const { return m_strains; }
    Index nodes() const { return static_cast<Index>(m_hessian.map.dof.size()); }

    /// Reduced solve K_pp X = B ([n, k], n = active DOFs).
    MatX solveReduced(const MatX& B) const;
    /// K_pp^-1 K_pe [n, m] (computed on first use, then cached).
    const MatX& strainSolution() const;
    /// K_pe^T K_pp^-1 K_pe [m, m]: from the cached strain solution if there is one, else
    /// from the forward half of the solve alone (Y^T Y, Y = L^-1 P K_pe; half the work).
    MatX strainQuadraticForm() const;

    /// Displacement field [D, N] answering the body forces [D, N]; `netForce` (if given)
    /// receives the mean force that was removed.
    Points<D> displacement(const Points<D>& force, Vec<D>* netForce = nullptr) const;
    /// Non-affine displacement field [D, N] per unit strain of column a.
    Points<D> nonAffine(Index a) const;

    /// Reduced vector [n] -> field [D, N] (rattlers zero, mean over active nodes removed).
    Points<D> expand(const VecX& reduced) const;
    /// Field [D, N] -> reduced vector [n] (rattler and pinned entries dropped).
    VecX reduce(const Points<D>& field) const;

private:
    ReducedHessian<D> m_hessian;
    StrainColumns<D> m_strains;
    std::unique_ptr<SparseCholesky> m_chol;
    NodeCoordinates m_coords;
    SparseCholesky::Ordering m_ordering;
    double m_rcondFloppy;
    bool m_factored = false;
    bool m_rigid = false;
    mutable MatX m_strainSolution;
    mutable bool m_haveStrainSolution = false;
};

}  // namespace marginal
