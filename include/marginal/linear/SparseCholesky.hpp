// Sparse symmetric factorizations through CHOLMOD (SuiteSparse), with the optimized
// BLAS/LAPACK (OpenBLAS, linked by name in CMakeLists.txt) doing the dense supernode work.
//
// Two kinds:
//  - Kind::Cholesky: supernodal LL^T, for symmetric positive definite matrices (a stable
//    K_pp). A matrix that is not positive definite makes factorize() return false.
//  - Kind::LDLT: simplicial LDL^T without pivoting, for symmetric indefinite matrices whose
//    leading blocks are safe to eliminate in the chosen order (the extended Hessian of an
//    unstable but rigid system: K_pp positive definite, strains ordered last). Sylvester's
//    law of inertia turns the signs of D into the number of negative eigenvalues.
//
// NOTE: CHOLMOD's default ordering strategy (nmethods = 0) tries AMD and skips METIS
// whenever AMD's ordering looks "good enough" (fl/lnz < 500 or lnz/anz < 5), which is
// the usual case for 2D packings. Ordering::Best therefore asks for both AMD and METIS
// explicitly (nmethods = 2); CHOLMOD keeps the one with the smaller nnz(L) (CHOLMOD 3.0,
// cholmod_analyze), and we report the flop count of each so the choice can be checked.
// For a Hessian the orderings are cheaper on the node graph (blockSize = D): METIS on the
// DOF graph of an N = 67712 packing took 1.4 s, longer than the factorization.
//
// NOTE: Debian's CHOLMOD 3.0 is built with OpenMP and runs the copy and scatter loops of
// its supernodal factorization with num_threads(4) (CHOLMOD_OMP_NUM_THREADS), whatever
// OMP_NUM_THREADS says. With fewer OpenMP threads allowed than that (the default on this
// project's 2-core machine, and OMP_NUM_THREADS=1), factorize() runs those regions
// serially (CholmodThreads::Auto): refactorizations 1.3-1.5x faster measured here (AMD
// order; 1.75x METIS-ordered; docs/bench-elasticity.md). The dense supernode work keeps
// OpenBLAS's threads.
//
// A failed factorization (matrix not positive definite) or a tiny reciprocal pivot
// ratio (rcond) is reported through `ok()` / `rcond()`, never hidden: callers turn it
// into a "floppy" report.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "marginal/linear/HessianAssembly.hpp"

namespace marginal {

struct CholeskyStats {
    double flopsAmd = 0.0;     ///< flop count of the AMD ordering (simplicial LL^T)
    double flopsMetis = 0.0;   ///< flop count of the METIS ordering (0 if not tried)
    double flopsGeometric = 0.0;  ///< flop count of the geometric nested dissection (0 if not tried)
    double lnzAmd = 0.0;       ///< nnz(L) of the AMD ordering (0 if not tried)
    double lnzMetis = 0.0;     ///< nnz(L) of the METIS ordering (0 if not tried)
    double lnzGeometric = 0.0;    ///< nnz(L) of the geometric nested dissection (0 if not tried)
    double flops = 0.0;        ///< flop count of the ordering used
    double nnzL = 0.0;         ///< nonzeros of L
    std::string ordering;      ///< "amd", "metis", "geometric" or "given"
    int blockSize = 1;         ///< ordering computed on the graph of blockSize x blockSize blocks
    std::string method;        ///< "supernodal LL^T" or "simplicial LDL^T"
    double analyzeSeconds = 0.0;
    double factorSeconds = 0.0;
};

/// Eigenvalue signs of a factored symmetric matrix (Sylvester's law of inertia).
struct Inertia {
    Index positive = 0, negative = 0, zero = 0;
};

/// Positions of the nodes (blocks) of a matrix, for the geometric nested dissection
/// (GeometricDissection.hpp): fractional coordinates in [0, 1) of the periodic cell
/// [D, number of blocks], and the cell's widths along its lattice directions [D].
struct NodeCoordinates {
    MatX fractional;
    VecX widths;
};

/// The pattern of the blockSize x blockSize blocks of an upper-triangle matrix (the node
/// graph of a Hessian with blockSize DOFs per node): upper-triangle CSC with the diagonal,
/// rows sorted, into (start, index).
void blockPattern(const SparseMat& upper, int blockSize, std::vector<int>& start, std::vector<int>& index);

/// A fill-reducing order (new -> old) of such a pattern that eliminates constraint set 0
/// first, then set 1, ... (CHOLMOD's constrained minimum degree, CAMD), postordered along
/// the elimination tree (larger supernodes), and with the nodes of the last set (the
/// largest constraint) moved behind all others, in their order (a postorder restricted to
/// the other nodes is still one: the last set's rows only give their roots parents).
/// Postorder the expanded DOF order no further (analyze(..., postorder = false)) if the
/// last set must stay last.
std::vector<int> constrainedNodeOrder(const std::vector<int>& start, const std::vector<int>& index,
                                      const std::vector<int>& constraint);

class SparseCholesky {
public:
    /// Best: on the DOF graph, AMD and METIS, the smaller nnz(L) kept (CHOLMOD's choice);
    /// on the node graph (blockSize > 1), AMD, and only if its factor needs more than 1e10
    /// flops also a nested dissection (the geometric one when node coordinates are given,
    /// else METIS), the one with fewer flops kept: the ordering that minimizes the total
    /// time on the measured machine (SparseCholesky.cpp, kNestedDissectionFlops).
    enum class Ordering { Best, Amd, Metis, Geometric };
    enum class Kind { Cholesky, LDLT };
    /// CHOLMOD's own OpenMP regions during factorize(): Auto = serial when fewer OpenMP
    /// threads are allowed (omp_get_max_threads) than CHOLMOD's fixed 4, else as built;
    /// Serial and AsBuilt force one or the other (the benchmark compares them).
    enum class CholmodThreads { Auto, Serial, AsBuilt };

    explicit SparseCholesky(Kind kind = Kind::Cholesky);
    ~SparseCholesky();
    SparseCholesky(const SparseCholesky&) = delete;
    SparseCholesky& operator=(const SparseCholesky&) = delete;

    /// Symbolic analysis of the upper-triangle matrix A (see HessianBlocks::Kpp).
    void analyze(const SparseMat& upper, Ordering ordering = Ordering::Best);
    /// Symbolic analysis with the fill-reducing ordering computed on the graph of the
    /// blockSize x blockSize blocks (the nodes of a Hessian with D DOFs per node, which
    /// must be contiguous), expanded to the DOFs. The same orderings as above at a
    /// fraction of the cost (blockSize^2 fewer graph edges); Ordering::Best as described
    /// at Ordering.
    void analyze(const SparseMat& upper, Ordering ordering, int blockSize);
    /// The same with node coordinates (one column per block; may be null), which make the
    /// geometric nested dissection available (Ordering::Geometric, and Best instead of
    /// METIS): at N = 65536 it takes a fraction of METIS's time for a similar factor.
    void analyze(const SparseMat& upper, Ordering ordering, int blockSize, const NodeCoordinates* coords);
    /// Symbolic analysis with a given fill-reducing permutation (new index -> old index),
    /// e.g. K_pp's own ordering followed by the strain DOFs. With postorder (the default)
    /// CHOLMOD may reorder the columns along the elimination tree (same fill, larger
    /// supernodes); without, the permutation is kept as given (permutation() returns it),
    /// which a caller needing some columns last (SplitSchur.hpp) must ask for.
    void analyze(const SparseMat& upper, const std::vector<int>& permutation, bool postorder = true);
    /// Numeric factorization of A + shift * I (pattern from analyze). Returns ok().
    bool factorize(const SparseMat& upper, double shift = 0.0);
    /// analyze + factorize.
    bool compute(const SparseMat& upper, Ordering ordering = Ordering::Best) {
        analyze(upper, ordering);
        return factorize(upper);
    }

    void setCholmodThreads(CholmodThreads t) { m_cholmodThreads = t; }
    /// Whether factorize() runs CHOLMOD's regions serially under setting t (Auto: fewer
    /// OpenMP threads allowed now than CHOLMOD's fixed count).
    static bool cholmodRegionsSerial(CholmodThreads t);

    Kind kind() const { return m_kind; }
    bool ok() const { return m_ok; }
    /// Reciprocal condition estimate from the pivots: (min / max diag L)^2 for LL^T,
    /// min / max |D| for LDL^T (cholmod_rcond).
    double rcond() const { return m_rcond; }
    const CholeskyStats& stats() const { return m_stats; }
    Index rows() const { return m_n; }
    /// The fill-reducing permutation of the last analysis (new index -> old index).
    std::vector<int> permutation() const;
    /// Signs of the pivots (LDL^T: of D; LL^T: all positive when ok()). A pivot with
    /// |d| <= zeroTol * max |d| counts as zero.
    Inertia inertia(double zeroTol = 0.0) const;

    /// Solve A X = B for all columns of B at once.
    MatX solve(const MatX& B) const;
    VecX solve(const VecX& b) const;
    /// The forward half of the solve, LL^T only: Y = L^-1 P B, so that
    /// B^T A^-1 B = Y^T Y (P A P^T = L L^T). Half the work of solve() when only the quadratic
    /// form is wanted (a Schur complement), and symmetric by construction.
    MatX solveForward(const MatX& B) const;

    /// Supernodal LL^T only: the dense lower-triangular block of L on its last m columns
    /// (rows and columns in the permuted order, [m, m]). When those columns are the
    /// permuted positions of an index set S, L_SS L_SS^T is the Schur complement of the rest
    /// of A in A (the S block after the others are eliminated).
    MatX trailingFactor(Index m) const;
    /// Smallest and largest diagonal entry of L over the permuted columns [k0, k1)
    /// (LL^T: pivots' square roots; the rcond of that part is (min / max)^2).
    std::pair<double, double> diagonalRange(Index k0, Index k1) const;

private:
    void finishAnalysis(double t0);

    struct Impl;
    std::unique_ptr<Impl> m_impl;
    Kind m_kind;
    CholmodThreads m_cholmodThreads = CholmodThreads::Auto;
    bool m_ok = false;
    double m_rcond = 0.0;
    Index m_n = 0;
    CholeskyStats m_stats;
};

}  // namespace marginal
