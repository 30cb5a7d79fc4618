// The linear viscoelastic problem of a packing or network (SPEC 6; thesis 2.6, 6.2.3):
// the stiffness K and the damping matrix B on the generalized coordinates
//     Q = (u [D per active node], theta [one per active node, contact damping with
//          rotations only], gamma [simple-shear strain of the cell]),
// so that the equations of motion read K Q + B Qdot = F (6.10) and a stress oscillation
// dsigma e^{i omega t} gives (K + i omega B) Q* = V dsigma e_gamma (6.12), hence
//     G*(omega) = 1 / (V b^T (K + i omega B)^-1 b),   b = e_gamma .
//
// K is the extended Hessian of linear/Assemble.hpp for the simple-shear column (with or
// without pre-stress); rotations have no stiffness. B = d^2 R / dQdot^2 is assembled from
// the dissipative elements of interactions/DampingLaws.hpp:
//  - contact damping: one element per contact (or bond) with relative velocity
//    w = udot_j - udot_i + gammadot M r + (R_i thetadot_i + R_j thetadot_j) t;
//    rotations enter only for beta > 0 and only for packings (networks have no radii, so
//    their bonds damp the relative node velocity);
//  - Stokes drag: one element per active node, w = udot_i, plus eta_F V on gamma.
// Degrees of freedom that do not move are removed: rattlers (iteratively, fewer than
// D + 1 contacts), and for contact damping one pinned node (translations are null modes
// of both K and B there). Stokes drag damps translations, so nothing is pinned (SPEC 6).
//
// K and B are stored as upper triangles on one common pattern (explicit zeros allowed,
// every diagonal entry present), so that K + s B is a plain sum of value arrays and one
// symbolic factorization serves every shift and frequency.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "marginal/interactions/DampingLaws.hpp"
#include "marginal/linear/Assemble.hpp"

namespace marginal {

enum class DampingLawKind { Contact, Stokes };

struct DampingOptions {
    DampingLawKind law = DampingLawKind::Contact;
    double beta = 1.0;       ///< contact damping: sliding / normal ratio (>= 0)
    double etaF = 1.0;       ///< Stokes drag: fluid viscosity eta_F
    double tau1 = 1.0;       ///< microscopic time (damping coefficient k tau1, k = 1)
    bool rotations = true;   ///< contact damping with beta > 0: include particle rotations
    bool prestress = true;   ///< K with the full second derivatives (else springs at rest)
    bool removeRattlers = true;
};

/// One dissipative element: R_e = (1/2) weight w^T P w, w = J Qdot_local.
struct Damper {
    static constexpr int kMaxDofs = 7;        ///< u_i (2), u_j (2), theta_i, theta_j, gamma
    std::array<Index, kMaxDofs> dofs{};       ///< global DOF of each local column
    int size = 0;                             ///< number of local DOFs used
    Eigen::Matrix<double, 2, kMaxDofs> J = Eigen::Matrix<double, 2, kMaxDofs>::Zero();
    Mat<2> P = Mat<2>::Zero();                ///< friction tensor [k tau1]
    Index i = -1, j = -1;                     ///< nodes (j = -1 for a particle element)
    Vec<2> r = Vec<2>::Zero();                ///< contact vector (contacts)
};

template <int D>
struct DampedSystem {
    SparseMat K, B;            ///< [n, n] upper triangles on a common pattern
    Index nDofs = 0;
    Index gammaDof = -1;       ///< index of gamma (the last DOF)
    Index nU = 0, nTheta = 0;  ///< number of translational / rotational DOFs
    std::vector<Index> uDof;   ///< [N] first translational DOF of each node (-1: none)
    std::vector<Index> thetaDof;  ///< [N] rotational DOF (-1: none)
    std::vector<bool> rattler;    ///< [N]
    Index nRattlers = 0, nContacts = 0, nNodes = 0, pinned = -1;
    double volume = 0.0;
    DampingOptions options;
    std::vector<Damper> dampers;
    double fluidCoefficient = 0.0;  ///< B_gamma,gamma contribution eta_F V (Stokes)
    Points<D> positions;            ///< [D, N] node positions (for correlations)
    Mat<D> cell = Mat<D>::Zero();   ///< cell matrix h (columns = lattice vectors)
    std::vector<PairContact<D>> pairs;  ///< contacts / bonds between non-rattlers
    VecX radii;                     ///< [N] lever arms of the rotations (packings), else empty

    /// B with each element's tensor scaled by weights[e] (nonlinear drag), same pattern.
    SparseMat dampingMatrix(const VecX& weights) const;
    /// Description of the law for reports ("contact", "stokes").
    std::string lawName() const { return options.law == DampingLawKind::Contact ? "contact" : "stokes"; }

    /// Storage for the weighted rebuild: value slot of each (element, local entry) pair.
    std::vector<int> slots;  ///< [dampers.size() * kMaxDofs^2], -1 for lower/unused
    Index fluidSlot = -1;
};

/// Assemble K and B for a packing or network reduced to its interaction terms.
template <int D>
DampedSystem<D> buildDampedSystem(const InteractionTerms<D>& terms, const Points<D>& positions,
                                  const DampingOptions& options);

/// Full symmetric matrix from an upper triangle.
SparseMat symmetricFromUpper(const SparseMat& upper);

}  // namespace marginal
