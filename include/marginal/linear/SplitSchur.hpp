// The quadratic form B^T A^-1 B of a sparse symmetric positive definite A (a Hessian K_pp
// with a few dense right-hand sides B = K_pe: the Schur complement of the elasticity tensor)
// by a two-way split of the node graph, the two halves factored at the same time on two
// threads. Exact (the same number as one factorization of A, to rounding), not an
// approximation.
//
// Why: CHOLMOD 3.0 factors the elimination tree one supernode after the other, and the
// small fronts of a 2D contact network are too small for the BLAS to use a second core
// (docs/bench-elasticity.md). Splitting the tree at its root gives each core a subtree.
//
// The split. The nodes of the periodic cell are cut at s_a = 0 and s_a = 1/2 along the
// lattice direction a of the larger width (fractional coordinates, so a tilted cell is cut
// along its own lattice lines). The separator S is a minimum vertex cover of the edges
// between the two sides (König's theorem, from a maximum bipartite matching): the fewest
// nodes that touch every such edge. At N = 65536 it has 385 nodes where one end of every
// edge, taken from a fixed side, gave 438 (2.5e9 flops in all instead of 2.9e9). Halves A
// and B (the two sides less S) have no edge between them. With A ordered first:
//     A = [[K_AA, 0, K_AS], [0, K_BB, K_BS], [K_SA, K_SB, K_SS]],
//     B^T A^-1 B = F_A^T K_AA^-1 F_A + F_B^T K_BB^-1 F_B + G^T Sigma^-1 G,
//     Sigma = K_SS - K_SA K_AA^-1 K_AS - K_SB K_BB^-1 K_BS,
//     G     = F_S  - K_SA K_AA^-1 F_A  - K_SB K_BB^-1 F_B.
// Half h is the matrix M_h = [[K_hh, K_hS], [K_Sh, c I]] on its nodes and S, S ordered
// last; its supernodal Cholesky factor ends in the dense block L_T with
// L_T L_T^T = c I - K_Sh K_hh^-1 K_hS. The shift c is 1.1 times the Gershgorin bound of
// K_SS: K_Sh K_hh^-1 K_hS < K_SS <= c I whenever A is positive definite, so M_h is then
// positive definite too. The forward solve y = L^-1 P [F_h; 0] gives y_h = L_hh^-1 F_h
// (F_h^T K_hh^-1 F_h = y_h^T y_h) and, in its S rows, L_T y_S = -K_Sh K_hh^-1 F_h.
// Sigma (|S| D x |S| D, dense) is factored by LAPACK.
//
// A positive definite <=> K_AA, K_BB and Sigma positive definite, so a failed half or a
// failed Sigma means A is not (the caller then takes the one-factor route, which reports
// the system floppy with its zero modes). rcond is (min / max diag L)^2 over the pivots of
// the combined factor (the halves' own columns and Sigma's), as for one factorization.
//
// Each half's own nodes are ordered by the geometric nested dissection
// (GeometricDissection.hpp; its sets by constrained minimum degree, CAMD), S after them,
// postordered on the node graph, and expanded to the DOFs (blocks of blockSize). At
// N = 65536 that needed 2.9e9 flops in all against 3.5e9 with CAMD alone (with the earlier,
// larger separator); at N = 10^6 it is what keeps the halves' fill near that of one nested
// dissection.
#pragma once

#include <string>

#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

struct SplitSchurResult {
    bool done = false;           ///< false: not split (see note), or not positive definite
    MatX quadratic;              ///< B^T A^-1 B [m, m] (when done)
    double rcond = 0.0;          ///< (min / max diag L)^2 of the combined factor
    Index separatorNodes = 0;     ///< nodes of S (the halves' sizes are in the note)
    CholeskyStats stats;         ///< flops and nnz(L) summed over the halves (+ Sigma), wall times
    std::string note;            ///< why not split, or what failed
};

/// Largest separator (DOFs) split: its dense blocks (about eight ms x ms matrices at the
/// peak: K_SS, each half's L_T and T, Sigma and its factor) stay below ~2.3 GB. A 2D
/// packing of N = 1.6e6 has ms ~ 4400; a 3D one of N = 1e5 already ~13000.
inline constexpr Index kMaxSeparatorDofs = 6000;

/// B^T A^-1 B by the two-way split (see above). A: upper triangle, blockSize DOFs per node
/// (contiguous), coords: the nodes' fractional coordinates and cell widths. Splits only
/// when each half keeps at least a quarter of the nodes, S has at most a tenth of them and
/// at most kMaxSeparatorDofs DOFs (else done = false with a note). Runs the halves on two
/// OpenMP threads if two are allowed, else one after the other (the same numbers). Sets
/// OpenBLAS (the pthreads build this project links) to one thread while the halves run.
/// Throws on a failure other than a matrix that is not positive definite (out of memory,
/// CHOLMOD errors); elasticity() then takes the one factorization.
SplitSchurResult splitQuadraticForm(const SparseMat& upper, const MatX& B, int blockSize,
                                    const NodeCoordinates& coords);

}  // namespace marginal
