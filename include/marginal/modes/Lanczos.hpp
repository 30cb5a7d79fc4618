// Lanczos tridiagonalization and Gauss quadrature of spectral measures
// (Golub & Meurant, "Matrices, Moments and Quadrature with Applications", 2010).
//
// For a symmetric K and a start vector b, the spectral measure of b is
//     mu_b(lambda) = sum_n (v_n . b)^2 delta(lambda - lambda_n),
// and m Lanczos steps give the Jacobi matrix T_m (alpha on the diagonal, beta off it).
// The eigenvalues theta_k of T_m are the Gauss nodes and |b|^2 (first component of its
// k-th eigenvector)^2 the weights; the rule integrates polynomials of degree <= 2m - 1
// exactly, so its moments sum_k w_k theta_k^j equal b^T K^j b for j < 2m.
// With b = K_p,gamma the measure is sum_n Lambda_n^2 delta(lambda - lambda_n), the
// D Lambda^2 spectral measure of SPEC 5, and sum_k w_k / theta_k is a lower bound of
// b^T K^+ b (the non-affine shear modulus times V), because 1/lambda has derivatives of
// even order that are positive. Gauss-Radau with a node fixed at a <= lambda_min
// gives the matching upper bound.
//
// Rigid translations: K has D zero modes; a start vector orthogonal to them (every
// coupling vector is, since a unit strain exerts no net force) keeps the Krylov space
// orthogonal to them in exact arithmetic, and `projectTranslations` re-imposes it on
// every Lanczos vector against rounding.
//
// Reorthogonalization: full (classical Gram-Schmidt, twice) keeps the basis orthonormal
// at the cost of storing it ([n, m] doubles) and 4 n m flops per step; without it the
// basis loses orthogonality as Ritz values converge and spurious copies appear, but the
// quadrature stays accurate for the measure (Greenbaum 1989; Knizhnerman 1996), which is
// how stochastic Lanczos quadrature is normally run on large matrices.
#pragma once

#include <functional>
#include <vector>

#include "marginal/core/Types.hpp"

namespace marginal {

/// y = K x for the operator of interest.
using LinearOperator = std::function<void(const VecX& x, VecX& y)>;

struct LanczosOptions {
    Index steps = 100;
    bool reorthogonalize = true;
    double breakdownTol = 1e-13;  ///< stop when beta_k < tol * |alpha|_max (invariant subspace)
    int projectTranslations = 0;  ///< D > 0: remove the D rigid translations from every vector
};

struct LanczosResult {
    VecX alpha;          ///< [m] diagonal of T
    VecX beta;           ///< [m] off-diagonal of T (beta[m - 1]: norm of the next residual)
    double startNorm2 = 0.0;  ///< |b|^2 (the total mass of mu_b)
    bool breakdown = false;   ///< an invariant subspace was found before `steps`
    Index steps() const { return alpha.size(); }
};

LanczosResult lanczos(const LinearOperator& K, const VecX& start, const LanczosOptions& opt);

/// Y = K X for a block of vectors (the columns of X).
using BlockOperator = std::function<void(const MatX& X, MatX& Y)>;

/// Independent Lanczos runs from the columns of `starts`, advanced in lockstep: each step
/// applies K once to the block of all current Lanczos vectors. Every run is the recurrence
/// of lanczos() on its own column (no coupling between the runs: this is not block
/// Lanczos); what changes is the cost of K: one sparse product or one multi-right-hand-side
/// triangular solve per step reads the matrix or the Cholesky factor once for all the runs
/// instead of once per run. A run that breaks down stops; the others go on.
/// With reorthogonalization every run keeps its own basis ([n, m] doubles per run).
std::vector<LanczosResult> lanczosLockstep(const BlockOperator& K, const MatX& starts, const LanczosOptions& opt);

/// The first `steps` steps of a run (the Jacobi matrix of a shorter run from the same start).
LanczosResult truncated(const LanczosResult& l, Index steps);

/// Gauss quadrature of mu_b: nodes (ascending) and weights (summing to |b|^2).
struct Quadrature {
    VecX nodes;
    VecX weights;
};
Quadrature gaussQuadrature(const LanczosResult& l);

/// Gauss-Radau estimate of integral f(lambda) d mu_b with one node fixed at `a`
/// (the rule's other nodes and weights come with it).
Quadrature gaussRadauQuadrature(const LanczosResult& l, double a);

/// Bracket of b^T K^+ b = integral d mu_b / lambda: Gauss (lower) and Gauss-Radau with a
/// node at a (upper; a > 0 must not exceed the lowest eigenvalue in the support of mu_b).
struct InverseBounds {
    double lower = 0.0, upper = 0.0;
};
InverseBounds inverseMomentBounds(const LanczosResult& l, double a);

}  // namespace marginal
