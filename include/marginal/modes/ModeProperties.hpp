// Per-mode observables shared by the dense and the iterative paths (SPEC 5).
//
// For unit-norm modes v_n (columns of V [n, k]) of a ModeProblem:
//  - couplings Lambda_n,a = v_n . K_pe[:, a] for the three strain columns (simple shear,
//    pure shear, volumetric): the projection on v_n of the force field that a unit affine
//    strain exerts (up to sign, which is arbitrary for an eigenvector anyway);
//  - participation ratio P_n = (sum_i |v_n,i|^2)^2 / (N_active sum_i |v_n,i|^4), i over
//    nodes: 1 for a mode spread evenly over all nodes, ~1/N_active for one localized on
//    a single node;
//  - normal fraction f_n = sum_c (n_c . dv_c)^2 / sum_c |dv_c|^2, dv_c = v_n,j - v_n,i the
//    relative motion of the two ends of contact c and n_c its unit vector: the share of
//    relative motion that compresses or stretches contacts; 1 - f_n is the transverse
//    (sliding) share, which dominates the soft modes near isostaticity (thesis 4.2.2);
//  - residuals |K v_n - lambda_n v_n| and the orthonormality defect max |V^T V - 1|.
// And the sum rule (SPEC 5, first form): the Schur complement of strain column a is
//   S_a = K_ee[a, a] - sum_n Lambda_n,a^2 / lambda_n,
// the affine (Born) term minus the non-affine relaxation, mode by mode.
#pragma once

#include "marginal/modes/ModeProblem.hpp"

namespace marginal {

/// [k, 3] couplings of the modes V [n, k] to the strain columns of the problem.
template <int D>
MatX modeCouplings(const ModeProblem<D>& p, const MatX& V);

/// [k] participation ratios of the modes V [n, k].
template <int D>
VecX participationRatios(const MatX& V);

/// [k] fraction of relative contact motion along the contact normals.
template <int D>
VecX contactNormalFractions(const ModeProblem<D>& p, const MatX& V);

/// max_n |K v_n - lambda_n v_n| (absolute, in units of K).
template <int D>
double maxResidual(const ModeProblem<D>& p, const MatX& V, const VecX& lambda);

/// max |V^T V - 1|.
double orthonormalityDefect(const MatX& V);

/// K_ee[a, a] - sum_n Lambda_n,a^2 / lambda_n over the given modes (the Schur complement
/// of column a when the modes are all the non-zero modes).
double schurFromModes(double born, const VecX& lambdaCoupling, const VecX& eigenvalues);

}  // namespace marginal
