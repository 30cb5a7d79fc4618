// A family of sparse Cholesky factorizations (linear/SparseCholesky.hpp, CHOLMOD
// supernodal) that share one fill-reducing ordering: the real shifted matrices
// K + sigma_k B of a frequency sweep (rheology/Transfer.hpp) all have the same pattern,
// so the ordering (the better of AMD and METIS) is computed once and each shift costs a
// symbolic pass with the given permutation plus the numeric factorization. Every factor
// is kept, so that later solves (more Krylov vectors, error estimates) can use any shift
// without refactoring.
//
// A matrix that is not positive definite is reported (factor() returns false), never
// hidden: the caller falls back to a method that does not need definiteness.
#pragma once

#include <memory>
#include <string>

#include "marginal/linear/HessianAssembly.hpp"

namespace marginal {

class CholeskyFamily {
public:
    CholeskyFamily();
    ~CholeskyFamily();
    CholeskyFamily(const CholeskyFamily&) = delete;
    CholeskyFamily& operator=(const CholeskyFamily&) = delete;

    /// Choose the ordering for the pattern of an upper-triangle matrix.
    void analyze(const SparseMat& upper);
    /// Numeric factorization of `upper` (same pattern as analyzed) as member k = size();
    /// returns false (and adds nothing) if it is not positive definite.
    bool factor(const SparseMat& upper);
    Index size() const;
    Index rows() const { return m_n; }

    /// Solve A_k X = B for all columns at once.
    MatX solve(Index k, const MatX& B) const;

    double nnzL() const { return m_nnzL; }
    double flops() const { return m_flops; }
    const std::string& ordering() const { return m_ordering; }
    double analyzeSeconds() const { return m_analyzeSeconds; }
    double factorSeconds() const { return m_factorSeconds; }  ///< total over members
    double solveSeconds() const { return m_solveSeconds; }    ///< total over calls

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
    Index m_n = 0;
    double m_nnzL = 0.0, m_flops = 0.0;
    std::string m_ordering;
    double m_analyzeSeconds = 0.0, m_factorSeconds = 0.0;
    mutable double m_solveSeconds = 0.0;
};

}  // namespace marginal
