// Sparse Cholesky factorization through CHOLMOD (supernodal, optimized BLAS).
//
// NOTE: CHOLMOD's default ordering strategy (nmethods = 0) tries AMD and skips METIS
// whenever AMD's ordering looks "good enough" (fl/lnz < 500 or lnz/anz < 5), which is
// the usual case for 2D packings. We therefore ask for both AMD and METIS explicitly
// (nmethods = 2); CHOLMOD keeps the one with the lower fill, and we report the flop
// count of each so the choice can be checked.
//
// A failed factorization (matrix not positive definite) or a tiny reciprocal pivot
// ratio (rcond) is reported through `ok()` / `rcond()`, never hidden: callers turn it
// into a "floppy" report.
#pragma once

#include <memory>
#include <string>

#include "marginal/linear/HessianAssembly.hpp"

namespace marginal {

struct CholeskyStats {
    double flopsAmd = 0.0;     ///< flop count of the AMD ordering (simplicial LL^T)
    double flopsMetis = 0.0;   ///< flop count of the METIS ordering (0 if not tried)
    double flops = 0.0;        ///< flop count of the ordering used
    double nnzL = 0.0;         ///< nonzeros of L
    std::string ordering;      ///< "amd" or "metis"
    double analyzeSeconds = 0.0;
    double factorSeconds = 0.0;
};

class SparseCholesky {
public:
    enum class Ordering { Best, Amd, Metis };

    SparseCholesky();
    ~SparseCholesky();
    SparseCholesky(const SparseCholesky&) = delete;
    SparseCholesky& operator=(const SparseCholesky&) = delete;

    /// Symbolic analysis of the upper-triangle matrix A (see HessianBlocks::Kpp).
    void analyze(const SparseMat& upper, Ordering ordering = Ordering::Best);
    /// Numeric factorization of A + shift * I (pattern from analyze). Returns ok().
    bool factorize(const SparseMat& upper, double shift = 0.0);
    /// analyze + factorize.
    bool compute(const SparseMat& upper, Ordering ordering = Ordering::Best) {
        analyze(upper, ordering);
        return factorize(upper);
    }

    bool ok() const { return m_ok; }
    /// min(diag L) / max(diag L) squared-ish estimate (cholmod_rcond).
    double rcond() const { return m_rcond; }
    const CholeskyStats& stats() const { return m_stats; }
    Index rows() const { return m_n; }

    /// Solve A X = B for all columns of B at once.
    MatX solve(const MatX& B) const;
    VecX solve(const VecX& b) const;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
    bool m_ok = false;
    double m_rcond = 0.0;
    Index m_n = 0;
    CholeskyStats m_stats;
};

}  // namespace marginal
